import math

import numpy as np
import pytest
import torch

from tests.conftest import put_by_a_forked_child, refuse_fallback, run_at_once
from wakeml import native
from wakeml.physics import bunching_native
from wakeml.physics.bunching import azimuth_displacement, velocity_bunching

if native.compiler() is None or not native.enabled():
    pytest.skip(
        "no C compiler here (or WAKEML_NATIVE=0): the tensor operations run instead", allow_module_level=True
    )

SPACING = 1.875


@pytest.fixture
def c_only(monkeypatch):
    """The C kernel must bunch: its fallback to the tensor operations fails the test."""
    refuse_fallback(monkeypatch, bunching_native, "velocity_bunching")


def _grid(shape, dtype, shift_m, seed=0):
    generator = torch.Generator().manual_seed(seed)
    sigma = torch.rand(shape, generator=generator, dtype=torch.float64).to(dtype)
    shift = (shift_m * torch.randn(shape, generator=generator, dtype=torch.float64)).to(dtype)
    return sigma, shift


def _distance(got: torch.Tensor, expected: torch.Tensor) -> float:
    """Largest difference, relative to the mean return."""
    return float((got.double() - expected.double()).abs().max() / expected.double().abs().mean())


def test_the_kernel_builds_where_a_compiler_is_found():
    sigma = torch.zeros(1, 4, 4)
    assert bunching_native.kernel_available()
    assert bunching_native.applies(sigma, sigma)
    assert bunching_native.applies(sigma.double(), sigma)
    assert bunching_native.applies(sigma.requires_grad_(), torch.zeros(1, 4, 4))
    assert not bunching_native.applies(sigma.half(), sigma)
    assert not bunching_native.applies(sigma.int(), sigma)
    assert not bunching_native.applies(torch.zeros(1, 1, bunching_native.MAX_COLUMNS + 1), sigma)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize(
    "shape, shift_m",
    [
        ((1, 64, 48), 0.5),  # shifts within a cell: hardly a fold
        ((1, 64, 48), 20.0),  # ten cells: folds everywhere
        ((2, 37, 29), 200.0),  # past the period: every deposit wraps
        ((3, 1, 5), 3.0),  # one row: every edge wraps onto it
        ((1, 50, 1), 8.0),  # one range line
        ((1, 400, 320), 12.0),  # the fast preset's margin-extended grid
    ],
)
def test_the_kernel_gives_the_tensor_version_to_float_rounding(c_only, dtype, shape, shift_m):
    sigma, shift = _grid(shape, dtype, shift_m)
    got = bunching_native.native_velocity_bunching(sigma, shift, SPACING)
    expected = velocity_bunching(sigma.double(), shift.double(), SPACING)
    assert got.dtype == dtype and got.shape == sigma.shape
    if dtype == torch.float64:
        assert _distance(got, expected) < 1e-12
    else:  # float rounding: no further from float64 than the tensor version in float32
        assert (
            _distance(got, expected)
            < 2 * _distance(velocity_bunching(sigma, shift, SPACING), expected) + 1e-6
        )


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_each_range_line_keeps_its_total_return(c_only, dtype):
    sigma, shift = _grid((2, 90, 40), dtype, 30.0, seed=4)
    out = bunching_native.native_velocity_bunching(sigma, shift, SPACING)
    rtol = 1e-5 if dtype == torch.float32 else 1e-12
    assert torch.allclose(out.sum(dim=1).double(), sigma.sum(dim=1).double(), rtol=rtol)


def test_a_uniform_shift_of_whole_cells_is_a_roll(c_only):
    sigma, _ = _grid((1, 32, 6), torch.float64, 0.0)
    out = bunching_native.native_velocity_bunching(sigma, torch.full_like(sigma, -3 * SPACING), SPACING)
    assert torch.allclose(out, torch.roll(sigma, shifts=-3, dims=1), atol=1e-13)


def test_strided_inputs_and_a_shift_of_another_precision_are_taken_as_the_tensor_version_takes_them(c_only):
    sigma, shift = _grid((1, 40, 60), torch.float32, 6.0, seed=2)
    wide_shift = shift.double()
    transposed = sigma.transpose(1, 2).contiguous().transpose(1, 2)  # same values, other strides
    got = bunching_native.native_velocity_bunching(transposed, wide_shift, SPACING)
    assert torch.equal(got, bunching_native.native_velocity_bunching(sigma, shift, SPACING))
    assert got.is_contiguous()


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("row", [0, 7, 15])  # edge 0 wraps to the last cell; the last cell's end to edge 0
def test_a_shift_that_is_not_finite_is_refused_as_by_the_tensor_version(c_only, dtype, value, row):
    sigma, shift = _grid((1, 16, 8), dtype, 2.0)
    shift[0, row, 5] = value
    with pytest.raises(ValueError, match="an azimuth shift is not finite"):
        bunching_native.native_velocity_bunching(sigma, shift, SPACING)


def test_the_tensor_version_refuses_a_shift_that_is_not_finite_in_the_same_words():
    sigma, shift = _grid((1, 16, 8), torch.float32, 2.0)
    shift[0, 7, 5] = math.nan
    with pytest.raises(ValueError, match="an azimuth shift is not finite"):
        velocity_bunching(sigma, shift, SPACING)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_a_shift_of_2_to_the_40_cells_is_refused(c_only, dtype):
    sigma, shift = _grid((1, 16, 8), dtype, 2.0)
    shift[0, 3, 5] = -(2.0**43) * SPACING  # the edges beside it 2^42 cells away
    with pytest.raises(
        ValueError, match=r"2\^40 cells or more \(the largest is 1\.649e\+13 m, at 1\.875 m a cell\)"
    ):
        bunching_native.native_velocity_bunching(sigma, shift, SPACING)


def test_float64_returns_bunched_by_a_float32_shift_take_the_shift_in_float64(c_only):
    sigma, shift = _grid((2, 30, 12), torch.float64, 9.0, seed=6)
    narrow = shift.float()
    got = bunching_native.native_velocity_bunching(sigma, narrow, SPACING)
    assert got.dtype == torch.float64
    assert _distance(got, velocity_bunching(sigma, narrow, SPACING)) < 1e-12


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_the_gradient_is_the_tensor_versions(dtype):
    sigma, shift = _grid((1, 20, 10), dtype, 4.0, seed=8)
    weights = torch.rand(sigma.shape, generator=torch.Generator().manual_seed(9), dtype=torch.float64).to(
        dtype
    )
    grads = []
    for bunch in (bunching_native.native_velocity_bunching, velocity_bunching):
        s, u = sigma.clone().requires_grad_(), shift.clone().requires_grad_()
        (bunch(s, u, SPACING) * weights).sum().backward()
        grads.append((s.grad, u.grad))
    (sigma_grad, shift_grad), (sigma_expected, shift_expected) = grads
    assert sigma_grad.abs().sum() > 0 and shift_grad.abs().sum() > 0
    assert torch.equal(sigma_grad, sigma_expected) and torch.equal(shift_grad, shift_expected)


@pytest.mark.parametrize(
    "sigma, shift, spacing, message",
    [
        (torch.zeros(16, 8), torch.zeros(16, 8), SPACING, r"\(B, Nx, Ny\)"),
        (torch.zeros(1, 16, 8), torch.zeros(1, 16, 9), SPACING, r"\(1, 16, 8\) and \(1, 16, 9\)"),
        (torch.zeros(1, 16, 8), torch.zeros(1, 16, 8), 0.0, "spacing = 0.0 m"),
        (torch.zeros(1, 16, 8), torch.zeros(1, 16, 8), math.inf, "spacing = inf m"),
    ],
)
def test_bad_input_names_what_is_wrong(sigma, shift, spacing, message):
    with pytest.raises(ValueError, match=message):
        bunching_native.native_velocity_bunching(sigma, shift, spacing)


def test_an_empty_grid_is_returned_empty():
    sigma = torch.zeros(0, 16, 8)
    assert bunching_native.native_velocity_bunching(sigma, sigma, SPACING).shape == (0, 16, 8)


def test_compiled_callers_keep_the_kernel_in_their_graph(c_only):
    def bunched(sigma, velocity):
        shift = azimuth_displacement(torch.tensor(60.0), velocity)
        return bunching_native.native_velocity_bunching(sigma, shift, SPACING)

    sigma, velocity = _grid((1, 30, 20), torch.float32, 0.1, seed=5)
    compiled = torch.compile(bunched, fullgraph=True)
    assert torch.equal(compiled(sigma, velocity), bunched(sigma, velocity))


def test_a_kernel_that_gives_other_values_or_misses_a_far_edge_is_not_used():
    real = bunching_native._kernels()[torch.float64]

    def blind(*args):
        status = real(*args)
        return 0 if status == 2 else status

    def wrong(sigma, shift, out, images, rows, columns, half_per_spacing, min_width):
        return real(sigma, shift, out, images, rows, columns, half_per_spacing * 1.01, min_width)

    assert bunching_native._self_test({torch.float64: blind}) == "does not see an edge beyond 2^40 cells"
    assert bunching_native._self_test({torch.float64: wrong}) == (
        "gives other values than the tensor version in float64"
    )
    assert bunching_native._self_test(bunching_native._kernels()) is None


def _bunched_in_a_child(queue) -> None:
    sigma, shift = _grid((1, 60, 40), torch.float32, 9.0, seed=11)
    queue.put(bunching_native.native_velocity_bunching(sigma, shift, SPACING).numpy())


def test_a_forked_process_runs_the_loaded_kernel(c_only):
    result = put_by_a_forked_child(_bunched_in_a_child)
    sigma, shift = _grid((1, 60, 40), torch.float32, 9.0, seed=11)
    assert np.array_equal(result, bunching_native.native_velocity_bunching(sigma, shift, SPACING).numpy())


def test_threads_bunch_at_once_without_sharing_scratch(c_only):
    grids = [_grid((1, 120, 90), torch.float32, 10.0, seed=s) for s in range(4)]
    expected = [bunching_native.native_velocity_bunching(s, u, SPACING) for s, u in grids]
    results = [None] * len(grids)

    def work(i):
        for _ in range(5):
            results[i] = bunching_native.native_velocity_bunching(*grids[i], SPACING)

    run_at_once(work, len(grids))
    assert all(torch.equal(r, e) for r, e in zip(results, expected, strict=True))
