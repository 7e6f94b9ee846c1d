"""The speckle's C kernel: its tensor arithmetic bit for bit, the logit tables' draws to float32 rounding."""

import threading

import numpy as np
import pytest
import torch

from tests.conftest import put_by_a_forked_child, refuse_fallback, run_at_once
from wakeml import native
from wakeml.physics import speckle, speckle_native
from wakeml.physics.binade_quantile import quantile_by_binades
from wakeml.physics.speckle import Inversion, QuantileLaw, QuantileTable, speckled_intensity

if native.compiler() is None or not native.enabled():
    pytest.skip(
        "no C compiler here (or WAKEML_NATIVE=0): the tensor operations run instead", allow_module_level=True
    )

K_ONE_LOOK = speckle.KSpeckle(looks=1.0).inversions  # the presets' speckle: one draw
TEXTURE_AND_SPECKLE = speckle.KSpeckle(looks=1.64).inversions  # two draws
THERMAL = speckle.thermal_inversions(1.0)
MODELS = {"one draw": K_ONE_LOOK, "two draws": TEXTURE_AND_SPECKLE}


@pytest.fixture
def c_only(monkeypatch):
    """The C kernel must draw: its fallback to the tensor operations fails the test."""
    refuse_fallback(monkeypatch, speckle_native, "speckled_intensity")


def _inputs(shape=(2, 40, 30), draws=1, seed=0):
    generator = torch.Generator().manual_seed(seed)
    intensity = torch.rand(shape, generator=generator, dtype=torch.float32) * 3.0
    uniforms = torch.rand((shape[0], draws, *shape[1:]), generator=generator, dtype=torch.float64)
    noise_uniforms = torch.rand((shape[0], 1, *shape[1:]), generator=generator, dtype=torch.float64)
    mean = torch.rand((shape[0], 1, 1), generator=generator, dtype=torch.float32) * 0.1
    return intensity, uniforms, mean, noise_uniforms


def _by_binades_in_tensors(intensity, uniforms, inversions, mean=None, noise_uniforms=None, noise=()):
    """The kernel's arithmetic as tensor operations (``quantile_by_binades``)."""
    tables = speckle_native.tables_of(speckle_native.laws_of(inversions))
    factor = quantile_by_binades(tables[0], uniforms[:, 0])
    for j in range(1, len(inversions)):
        factor = factor * quantile_by_binades(tables[j], uniforms[:, j])
    noisy = intensity * factor.to(torch.float32)
    if mean is not None:
        noise_table = speckle_native.tables_of(speckle_native.laws_of(noise))[0]
        noisy = noisy + mean * quantile_by_binades(noise_table, noise_uniforms[:, 0]).to(torch.float32)
    return noisy


def test_the_kernel_builds_and_applies_to_float32_cpu_images_of_known_laws():
    image = torch.zeros(1, 4, 4)
    assert speckle_native.kernel_available()
    assert speckle_native.applies(image, K_ONE_LOOK, THERMAL)
    assert speckle_native.applies(image, TEXTURE_AND_SPECKLE)
    assert not speckle_native.applies(image.double(), K_ONE_LOOK)  # float64 keeps the logit tables
    assert not speckle_native.applies(image, ())
    assert not speckle_native.applies(image, K_ONE_LOOK * 3)
    assert not speckle_native.applies(image, K_ONE_LOOK, THERMAL * 2)
    handmade = Inversion(QuantileTable(0.0, 1.0, torch.zeros(4, 2)))  # a table of no known law
    assert not speckle_native.applies(image, (handmade,))


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("with_noise", [False, True])
def test_the_kernel_is_its_tensor_arithmetic_bit_for_bit(c_only, model, with_noise):
    inversions = MODELS[model]
    intensity, uniforms, mean, noise_uniforms = _inputs(draws=len(inversions), seed=1)
    noise = (mean, noise_uniforms, THERMAL) if with_noise else (None, None, ())
    got = speckle_native.speckled_intensity_by_binades(intensity, uniforms, inversions, *noise)
    assert torch.equal(got, _by_binades_in_tensors(intensity, uniforms, inversions, *noise))


@pytest.mark.parametrize("model", MODELS)
def test_the_kernel_gives_the_logit_tables_draws_to_float32_rounding(c_only, model):
    inversions = MODELS[model]
    intensity, uniforms, mean, noise_uniforms = _inputs((1, 294, 294), draws=len(inversions), seed=2)
    got = speckle_native.speckled_intensity_by_binades(
        intensity, uniforms, inversions, mean, noise_uniforms, THERMAL
    )
    expected = speckled_intensity(intensity, uniforms, inversions, mean, noise_uniforms, THERMAL)
    relative = ((got.double() - expected.double()).abs() / expected.double()).max()
    assert float(relative) < 2.5e-7  # a factor rounded to its float32 neighbour, at most
    assert float((got != expected).double().mean()) < 0.05


def test_uniforms_at_the_ends_of_their_range_read_the_tables_ends(c_only):
    ends = torch.tensor([0.0, 2.0**-53, 0.5, 1.0 - 2.0**-53], dtype=torch.float64)
    uniforms = ends.reshape(1, 1, 1, 4)
    intensity = torch.ones(1, 1, 4)
    got = speckle_native.speckled_intensity_by_binades(intensity, uniforms, speckle.GammaSpeckle().inversions)
    np.testing.assert_allclose(
        got.numpy().ravel(), [2.0**-53, 2.0**-53, np.log(2.0), 53 * np.log(2.0)], rtol=1e-6
    )


def test_each_image_of_a_batch_is_drawn_as_it_would_be_alone(c_only):
    intensity, uniforms, mean, noise_uniforms = _inputs((3, 17, 23), draws=2, seed=4)
    batch = speckle_native.speckled_intensity_by_binades(
        intensity, uniforms, TEXTURE_AND_SPECKLE, mean, noise_uniforms, THERMAL
    )
    for b in range(3):
        alone = speckle_native.speckled_intensity_by_binades(
            intensity[b : b + 1],
            uniforms[b : b + 1],
            TEXTURE_AND_SPECKLE,
            mean[b : b + 1],
            noise_uniforms[b : b + 1],
            THERMAL,
        )
        assert torch.equal(batch[b : b + 1], alone)


def test_non_finite_intensities_pass_through_as_products_do(c_only):
    intensity, uniforms, _, _ = _inputs((1, 3, 3), seed=5)
    intensity[0, 0, 0], intensity[0, 1, 1] = float("nan"), float("inf")
    got = speckle_native.speckled_intensity_by_binades(intensity, uniforms, K_ONE_LOOK)
    assert torch.isnan(got[0, 0, 0]) and torch.isinf(got[0, 1, 1])
    assert bool(torch.isfinite(got).sum() == 7)


def test_the_gradient_is_the_tensor_versions(c_only):
    intensity, uniforms, mean, noise_uniforms = _inputs((2, 9, 7), draws=2, seed=6)
    weights = torch.rand(intensity.shape, generator=torch.Generator().manual_seed(7))
    grads = []
    for draw in (speckle_native.speckled_intensity_by_binades, _by_binades_in_tensors):
        i, m = intensity.clone().requires_grad_(), mean.clone().requires_grad_()
        (draw(i, uniforms, TEXTURE_AND_SPECKLE, m, noise_uniforms, THERMAL) * weights).sum().backward()
        grads.append((i.grad, m.grad))
    (got_i, got_m), (expected_i, expected_m) = grads
    assert torch.equal(got_i, expected_i)
    torch.testing.assert_close(got_m, expected_m, rtol=1e-6, atol=0.0)


def test_compiled_callers_keep_the_kernel_in_their_graph(c_only):
    intensity, uniforms, mean, noise_uniforms = _inputs((1, 20, 20), seed=8)
    tables = speckle_native.tables_of(speckle_native.laws_of(K_ONE_LOOK))
    noise_table = speckle_native.tables_of(speckle_native.laws_of(THERMAL))[0]

    def drawn(intensity, uniforms, mean, noise_uniforms):
        return speckle_native.native_speckled_intensity(
            intensity * 2.0, uniforms, tables, mean, noise_uniforms, noise_table
        )

    compiled = torch.compile(drawn, fullgraph=True)
    assert torch.equal(
        compiled(intensity, uniforms, mean, noise_uniforms[:, 0]),
        drawn(intensity, uniforms, mean, noise_uniforms[:, 0]),
    )


def _tables():
    return speckle_native.tables_of([QuantileLaw("gamma", 1.0)])


@pytest.mark.parametrize(
    "args, message",
    [
        (
            (torch.zeros(4, 4), torch.zeros(1, 1, 4, 4, dtype=torch.float64), "tables"),
            r"\(B, H, W\) intensity",
        ),
        ((torch.zeros(1, 4, 4), torch.zeros(1, 2, 4, 4, dtype=torch.float64), "tables"), r"for 1 draws"),
        (
            (torch.zeros(1, 4, 4), torch.zeros(1, 1, 4, 4, dtype=torch.float64), torch.zeros(1, 4, 9)),
            "1 to 2 binade",
        ),
    ],
)
def test_bad_input_names_what_is_wrong(args, message):
    intensity, uniforms, tables = args
    tables = _tables() if isinstance(tables, str) else tables
    with pytest.raises(ValueError, match=message):
        speckle_native.native_speckled_intensity(intensity, uniforms, tables)


def test_the_noise_takes_its_mean_uniforms_and_table_together():
    intensity, uniforms = torch.zeros(1, 4, 4), torch.zeros(1, 1, 4, 4, dtype=torch.float64)
    with pytest.raises(ValueError, match="together, or none"):
        speckle_native.native_speckled_intensity(intensity, uniforms, _tables(), torch.zeros(1, 1, 1))
    with pytest.raises(ValueError, match=r"a \(B, 1, 1\) mean"):
        speckle_native.native_speckled_intensity(
            intensity,
            uniforms,
            _tables(),
            torch.zeros(2),
            torch.zeros(1, 4, 4, dtype=torch.float64),
            _tables()[0],
        )


def test_a_float64_image_is_refused_by_the_operator_and_taken_by_the_tensor_version():
    intensity, uniforms, _, _ = _inputs((1, 5, 5), seed=9)
    with pytest.raises(ValueError, match="float32 on the CPU"):
        speckle_native.native_speckled_intensity(intensity.double(), uniforms, _tables())
    got = speckle_native.speckled_intensity_by_binades(intensity.double(), uniforms, K_ONE_LOOK)
    assert torch.equal(got, speckled_intensity(intensity.double(), uniforms, K_ONE_LOOK))


def test_a_kernel_that_gives_other_values_or_refuses_is_not_used():
    real = speckle_native._kernels()[torch.float32]

    def shifted(intensity, uniforms, tables, *rest):
        return real(intensity, uniforms, tables + 8, *rest)  # each coefficient read one along

    def refusing(*args):
        return 3

    assert speckle_native._self_test({torch.float32: shifted}) == (
        "gives other values than its tensor arithmetic (1 draws, without noise)"
    )
    assert speckle_native._self_test({torch.float32: refusing}) is not None
    assert speckle_native._self_test(speckle_native._kernels()) is None


def _drawn_in_a_child(queue) -> None:
    intensity, uniforms, mean, noise_uniforms = _inputs((1, 30, 20), seed=10)
    queue.put(
        speckle_native.speckled_intensity_by_binades(
            intensity, uniforms, K_ONE_LOOK, mean, noise_uniforms, THERMAL
        ).numpy()
    )


def test_a_forked_process_runs_the_loaded_kernel(c_only):
    result = put_by_a_forked_child(_drawn_in_a_child)
    intensity, uniforms, mean, noise_uniforms = _inputs((1, 30, 20), seed=10)
    expected = speckle_native.speckled_intensity_by_binades(
        intensity, uniforms, K_ONE_LOOK, mean, noise_uniforms, THERMAL
    )
    assert np.array_equal(result, expected.numpy())


def test_threads_draw_at_once(c_only):
    inputs = [_inputs((1, 60, 50), draws=2, seed=s) for s in range(4)]

    def draw(i):
        intensity, uniforms, mean, noise_uniforms = inputs[i]
        return speckle_native.speckled_intensity_by_binades(
            intensity, uniforms, TEXTURE_AND_SPECKLE, mean, noise_uniforms, THERMAL
        )

    expected = [draw(i) for i in range(len(inputs))]
    results = [None] * len(inputs)

    def work(i):
        for _ in range(5):
            results[i] = draw(i)

    run_at_once(work, len(inputs))
    assert all(torch.equal(r, e) for r, e in zip(results, expected, strict=True))


def test_off_the_uniforms_range_the_kernel_reads_the_nodes_its_tensor_arithmetic_reads(c_only):
    specials = [-0.0, -0.5, -1e-300, 1.0, 1.5, 7.0, float("inf"), -float("inf"), float("nan"), 5e-324, 1e-300]
    odd = torch.tensor(specials, dtype=torch.float64)
    odd = torch.cat([odd, -odd.nan_to_num(nan=0.0), torch.tensor([2.0**-54, 0.5 - 2.0**-54, 0.5 + 2.0**-53])])
    negative_nan = torch.tensor([-1], dtype=torch.int64).view(torch.float64)  # all bits set: a NaN, sign set
    odd = torch.cat([odd, negative_nan])
    intensity = torch.ones(1, 1, odd.numel())
    uniforms = odd.reshape(1, 1, 1, -1)
    got = speckle_native.speckled_intensity_by_binades(intensity, uniforms, TEXTURE_AND_SPECKLE[:1])
    expected = _by_binades_in_tensors(intensity, uniforms, TEXTURE_AND_SPECKLE[:1])
    assert torch.equal(got, expected)
    assert bool(torch.isfinite(got).all())


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: {**a, "speckle_uniforms": a["speckle_uniforms"].long()}, "floating-point CPU"),
        (lambda a: {**a, "speckle_tables": a["speckle_tables"].to("meta")}, "floating-point CPU"),
        (lambda a: {**a, "intensity": torch.tensor(1.0)}, r"\(B, H, W\) intensity"),
        (lambda a: {**a, "noise_mean": torch.zeros(2)}, r"a \(B, 1, 1\) mean"),
    ],
)
def test_arguments_of_another_kind_are_refused_before_c_reads_them(change, message):
    noise_table = speckle_native.tables_of([QuantileLaw("gamma", 1.0)])[0]
    args = {
        "intensity": torch.zeros(2, 4, 4),
        "speckle_uniforms": torch.zeros(2, 1, 4, 4, dtype=torch.float64),
        "speckle_tables": _tables(),
        "noise_mean": torch.zeros(2, 1, 1),
        "noise_uniforms": torch.zeros(2, 4, 4, dtype=torch.float64),
        "noise_table": noise_table,
    }
    with pytest.raises(ValueError, match=message):
        speckle_native.native_speckled_intensity(**change(args))


def test_a_noise_table_of_another_precision_is_read_as_float64():
    intensity, uniforms, mean, noise_uniforms = _inputs((1, 6, 5), seed=12)
    tables, noise_table = _tables(), speckle_native.tables_of([QuantileLaw("gamma", 1.0)])[0]
    single = speckle_native.native_speckled_intensity(
        intensity, uniforms, tables, mean, noise_uniforms[:, 0], noise_table.float()
    )
    exact = speckle_native.native_speckled_intensity(
        intensity, uniforms, tables, mean, noise_uniforms[:, 0], noise_table.float().double()
    )
    assert torch.equal(single, exact)


def _tables_in_a_child(queue) -> None:
    # One thread, as a DataLoader worker sets: the parent's OpenMP pool does not survive a fork.
    torch.set_num_threads(1)
    queue.put(tuple(speckle_native.tables_of([QuantileLaw("gamma", 2.75)]).shape))


def test_a_child_forked_while_a_table_is_being_built_builds_its_own():
    with speckle_native._building:  # as a thread of the parent building a table holds it
        shape = put_by_a_forked_child(_tables_in_a_child)
    assert shape == (1, 4, 2 * speckle_native.PER_SIDE)


def test_threads_that_first_ask_for_a_table_at_once_build_it_once():
    law = QuantileLaw("gamma", 3.25)
    found = []
    threads = [
        threading.Thread(target=lambda: found.append(speckle_native.tables_of([law]))) for _ in range(4)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(found) == 4 and all(table is found[0] for table in found)


def test_tables_for_an_inversion_of_no_known_law_are_refused():
    handmade = Inversion(QuantileTable(0.0, 1.0, torch.zeros(4, 2)))
    with pytest.raises(ValueError, match="known laws only"):
        speckle_native.tables_for((handmade,))
    assert speckle_native.tables_for(K_ONE_LOOK) is speckle_native.tables_of(
        [QuantileLaw("k_one_look", 10.0)]
    )
