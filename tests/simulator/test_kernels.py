"""sim.compile: the fused kernels give the eager layers to float rounding, and fall back when they cannot compile."""

import pytest
import torch
from torch._dynamo.testing import CompileCounter

from tests.conftest import SMALL_SIM
from tests.simulator.test_golden import SCENES  # a ship scene and an open sea, one batch
from wakeml import SarSimulator
from wakeml.bench.metrics import relative_l2
from wakeml.bench.stability import FLOAT32_TOLERANCE
from wakeml.simulator import kernels

SHIP_FEATURES = {"ship_echo": True, "turbulent_wake": True, "wake": {"breaking": True}}


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra",
    [{}, {"radar": {"unresolved_tilt": True}}, SHIP_FEATURES],
    ids=["plain", "unresolved_tilt", "ship_features"],
)
def test_compiled_layers_equal_the_eager_ones_within_the_float32_tolerance(extra):
    settings = {**SMALL_SIM, **extra}
    eager = SarSimulator({**settings, "compile": False}).simulate(SCENES)
    fused = SarSimulator({**settings, "compile": True}).simulate(SCENES)
    for name, reference in eager.items():
        assert fused[name].shape == reference.shape, name
        # The ship features' per-scene figures are NaN for the scene without a ship.
        known = ~reference.isnan()
        assert torch.equal(known, ~fused[name].isnan()), name
        assert relative_l2(fused[name][known], reference[known]) < FLOAT32_TOLERANCE / 10, name


def test_a_failed_compilation_warns_once_and_runs_eagerly(monkeypatch):
    calls = []

    def broken(fn, **kwargs):
        def run(*args, **kw):
            calls.append(1)
            raise torch._dynamo.exc.BackendCompilerFailed(lambda: None, RuntimeError("no compiler"), None)

        return run

    monkeypatch.setattr(torch, "compile", broken)
    monkeypatch.setitem(kernels._FALLBACK, "eager", False)
    double = kernels.fused(lambda x: 2 * x, True)
    with pytest.warns(RuntimeWarning, match=r"sim\.compile"):
        assert double(torch.ones(2)).tolist() == [2.0, 2.0]
    assert double(torch.ones(1)).tolist() == [2.0]  # no second attempt, no second warning
    assert calls == [1]
    monkeypatch.setitem(kernels._FALLBACK, "eager", False)


@pytest.mark.slow
def test_the_compiled_median_is_the_eager_one_exactly():
    noisy = torch.rand(2, 40, 40)
    simulator = SarSimulator({**SMALL_SIM, "compile": True})
    statistics = simulator.speckle.statistics
    assert torch.equal(simulator._denoise(noisy, statistics), simulator.denoiser(noisy, statistics))


@pytest.mark.slow
def test_the_facet_table_read_is_traced_around_its_eager_grid_sample(monkeypatch):
    # Dynamo skips a whole function it cannot trace (a strided out=, say) and runs it eagerly,
    # silently: here two graphs, the read coordinates and what follows the table read.
    simulator = SarSimulator(SMALL_SIM)
    backscatter = simulator._backscatter
    assert backscatter.facet_table, "the default preset reads its facets from a table"
    calls = []
    read = backscatter._table_reads
    monkeypatch.setattr(backscatter, "_table_reads", lambda *args: calls.append(args) or read(*args))
    simulator.simulate(SCENES)
    graphs = CompileCounter()  # counts the graphs Dynamo hands its backend, without a reset
    torch.compile(backscatter._table_pixels, backend=graphs)(*calls[0])
    assert graphs.frame_count == 2  # split by the call of grid_sample, kept eager


def test_off_returns_the_function_itself():
    def fn(x):
        return x

    assert kernels.fused(fn, False) is fn


def test_scene_by_scene_slices_the_batch_and_passes_the_rest_whole():
    calls = []

    def fn(x, table, scale):
        calls.append((x.shape[0], table.shape[0]))
        return x * scale + table.sum()

    x, table = torch.arange(6.0).reshape(3, 2), torch.ones(5)
    out = kernels.scene_by_scene(fn, 3, x, table, 2.0)
    assert torch.equal(out, x * 2.0 + 5.0)
    assert calls == [(1, 5)] * 3  # one scene each; the shared table whole
    calls.clear()
    assert torch.equal(kernels.scene_by_scene(fn, 1, x[:1], table, 2.0), x[:1] * 2.0 + 5.0)
    assert calls == [(1, 5)]
