import ctypes

import numpy as np
import pytest
import torch

from tests.conftest import SMALL_SIM, put_by_a_forked_child, run_at_once
from tests.simulator.test_golden import SCENES  # a ship scene and an open sea, one batch
from wakeml import SarSimulator, native
from wakeml.physics import uniforms_native

if native.compiler() is None or not native.enabled():
    pytest.skip("no C compiler here (or WAKEML_NATIVE=0): torch draws instead", allow_module_level=True)


def _both(seed: int, counts: list[int]) -> tuple[torch.Generator, torch.Generator]:
    """Generators of ``seed`` after drawing ``counts`` doubles each time, by the kernel and by torch,
    the draws compared as they are made."""
    ours, torchs = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
    for count in counts:
        got = uniforms_native.uniform_(torch.empty(count, dtype=torch.float64), ours)
        expected = torch.empty(count, dtype=torch.float64).uniform_(0.0, 1.0, generator=torchs)
        assert torch.equal(got, expected), count
    return ours, torchs


def test_the_kernel_builds_and_applies_to_contiguous_float64_cpu_tensors():
    generator = torch.Generator()
    assert uniforms_native.kernel_available()
    assert uniforms_native.applies(torch.empty(3, 4, dtype=torch.float64), generator)
    assert not uniforms_native.applies(torch.empty(3, 4), generator)
    assert not uniforms_native.applies(torch.empty(4, 3, dtype=torch.float64).T, generator)
    assert not uniforms_native.applies(torch.empty(3, dtype=torch.float64, requires_grad=True), generator)


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63 - 1, 2**64 - 1])
def test_the_kernel_draws_torchs_numbers_and_leaves_the_generator_where_torch_does(seed):
    # Across the state's twists (312 doubles use its 624 words), within them, and the noise grid's planes.
    ours, torchs = _both(seed, [1, 5, 311, 312, 313, 624, 1000, 2 * 294 * 294, 3])
    assert torch.equal(ours.get_state(), torchs.get_state())
    # torch's own draws then go on alike, whatever their kind.
    assert torch.equal(torch.rand(100, generator=ours), torch.rand(100, generator=torchs))
    assert torch.equal(torch.randn(100, generator=ours), torch.randn(100, generator=torchs))
    assert torch.equal(
        torch.randint(0, 9, (50,), generator=ours), torch.randint(0, 9, (50,), generator=torchs)
    )


def test_draws_by_torch_and_by_the_kernel_interleave_as_one_stream():
    ours, torchs = torch.Generator().manual_seed(8), torch.Generator().manual_seed(8)
    expected = torch.rand(3000, dtype=torch.float64, generator=torchs)
    got = torch.cat(
        [
            uniforms_native.uniform_(torch.empty(700, dtype=torch.float64), ours),
            torch.rand(900, dtype=torch.float64, generator=ours),
            uniforms_native.uniform_(torch.empty(1400, dtype=torch.float64), ours),
        ]
    )
    assert torch.equal(got, expected)


def test_the_uniforms_lie_in_zero_to_one_and_use_53_bits():
    drawn = uniforms_native.uniform_(
        torch.empty(100_000, dtype=torch.float64), torch.Generator().manual_seed(3)
    )
    assert float(drawn.min()) >= 0.0 and float(drawn.max()) < 1.0
    assert torch.equal(drawn * 2.0**53, (drawn * 2.0**53).round())
    assert abs(float(drawn.mean()) - 0.5) < 0.005


def test_an_empty_tensor_draws_nothing():
    generator = torch.Generator().manual_seed(4)
    before = generator.get_state()
    assert uniforms_native.uniform_(torch.empty(0, dtype=torch.float64), generator).numel() == 0
    assert torch.equal(generator.get_state(), before)


def test_other_tensors_are_filled_by_torch():
    ours, torchs = torch.Generator().manual_seed(6), torch.Generator().manual_seed(6)
    strided = torch.empty(40, 30, dtype=torch.float64).T
    uniforms_native.uniform_(strided, ours)
    assert torch.equal(
        strided, torch.empty(40, 30, dtype=torch.float64).T.uniform_(0.0, 1.0, generator=torchs)
    )
    single = uniforms_native.uniform_(torch.empty(50), ours)
    assert torch.equal(single, torch.empty(50).uniform_(0.0, 1.0, generator=torchs))


@pytest.mark.parametrize(
    ("left", "next_word"),
    [(0, 0), (625, 0), (1, 625), (624, 624), (300, 326)],
    ids=["left-0", "left-past-624", "next-past-624", "would-read-past-the-words", "left-and-next-apart"],
)
def test_a_state_torch_cannot_be_in_is_refused_and_nothing_written(left, next_word):
    kernel = uniforms_native._kernels()[torch.float64]
    state = torch.Generator().manual_seed(1).get_state()
    state[8:12] = torch.tensor(list(left.to_bytes(4, "little")), dtype=torch.uint8)
    state[16:24] = torch.tensor(list(next_word.to_bytes(8, "little")), dtype=torch.uint8)
    out = torch.full((10,), -1.0, dtype=torch.float64)
    kept = state.clone()
    assert kernel(state.data_ptr(), out.data_ptr(), 10) == 3
    assert torch.equal(out, torch.full((10,), -1.0, dtype=torch.float64)) and torch.equal(state, kept)


def test_every_place_torchs_generator_can_be_in_is_read():
    kernel = uniforms_native._kernels()[torch.float64]
    generator = torch.Generator().manual_seed(2)
    for _ in range(700):  # one word at a time (float32 draws) through a whole twist
        state = generator.get_state()
        out = torch.empty(1, dtype=torch.float64)
        assert kernel(state.data_ptr(), out.data_ptr(), 1) == 0
        torch.rand(1, generator=generator)


def test_a_kernel_that_draws_otherwise_or_leaves_the_state_is_not_used():
    real = uniforms_native._kernels()[torch.float64]

    def on_a_copy(state, out, count):  # right numbers, but the generator is not moved on
        copy = (ctypes.c_uint8 * uniforms_native.STATE_BYTES)()
        ctypes.memmove(copy, state, uniforms_native.STATE_BYTES)
        return real(ctypes.addressof(copy), out, count)

    def halved(state, out, count):
        status = real(state, out, count)
        values = (ctypes.c_double * count).from_address(out)
        for i in range(count):
            values[i] *= 0.5
        return status

    assert uniforms_native._self_test({torch.float64: halved}) == "draws other numbers than torch"
    assert uniforms_native._self_test({torch.float64: on_a_copy}) == (
        "leaves the generator elsewhere than torch does"
    )
    assert uniforms_native._self_test({torch.float64: lambda *args: 3}) == "draws other numbers than torch"
    assert uniforms_native._self_test({torch.float64: real}) is None


def _draw_in_a_child(queue) -> None:
    generator = torch.Generator().manual_seed(9)
    queue.put(uniforms_native.uniform_(torch.empty(5000, dtype=torch.float64), generator).numpy())


def test_a_forked_process_runs_the_loaded_kernel():
    assert uniforms_native.kernel_available()
    result = put_by_a_forked_child(_draw_in_a_child)
    assert np.array_equal(
        result, torch.rand(5000, dtype=torch.float64, generator=torch.Generator().manual_seed(9)).numpy()
    )


def test_threads_draw_at_once_from_their_own_generators():
    results: list[torch.Tensor | None] = [None] * 4

    def work(i):
        generator = torch.Generator().manual_seed(i)
        for _ in range(5):
            results[i] = uniforms_native.uniform_(torch.empty(20_000, dtype=torch.float64), generator)

    run_at_once(work, 4)
    for i, drawn in enumerate(results):
        generator = torch.Generator().manual_seed(i)
        for _ in range(5):
            expected = torch.rand(20_000, dtype=torch.float64, generator=generator)
        assert torch.equal(drawn, expected)


def test_a_scenes_layers_are_the_same_bit_for_bit_with_the_kernel_or_torch(monkeypatch):
    calls = []
    real = uniforms_native.uniform_
    monkeypatch.setattr(uniforms_native, "uniform_", lambda out, g: calls.append(out.shape) or real(out, g))
    with_kernel = SarSimulator(SMALL_SIM).simulate(SCENES)
    assert calls  # the speckle's and the noise's planes
    monkeypatch.setattr(uniforms_native, "applies", lambda out, generator: False)
    by_torch = SarSimulator(SMALL_SIM).simulate(SCENES)
    for name, layer in by_torch.items():
        assert torch.equal(with_kernel[name].isnan(), layer.isnan()), name
        known = ~layer.isnan()
        assert torch.equal(with_kernel[name][known], layer[known]), name
