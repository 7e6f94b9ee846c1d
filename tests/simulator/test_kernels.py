"""sim.compile: the fused kernels give the eager layers to float rounding, and fall back when they cannot compile."""

import pytest
import torch
from torch._dynamo.utils import counters

from tests.conftest import SMALL_SIM
from tests.simulator.test_golden import SCENES  # a ship scene and an open sea, one batch
from wakeml import SarSimulator
from wakeml.bench.metrics import relative_l2
from wakeml.bench.stability import FLOAT32_TOLERANCE
from wakeml.physics import speckle
from wakeml.physics.denoise import Median
from wakeml.plugins.checks import CheckedImageModel
from wakeml.plugins.contracts import NoiseStatistics
from wakeml.simulator import core, kernels

SHIP_FEATURES = {"ship_echo": True, "turbulent_wake": True, "wake": {"breaking": True}}


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"radar": {"unresolved_tilt": True}},
        SHIP_FEATURES,
        {"noise_grid": "output"},  # 1.64 looks: K texture and speckle as two gamma draws, gamma thermal noise
        {"speckle": "gamma", "radar": {"thermal_noise": False}},
    ],
    ids=["plain", "unresolved_tilt", "ship_features", "two_speckle_draws", "gamma_no_thermal_noise"],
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
@pytest.mark.parametrize("native", [True, False], ids=["c-kernel", "tensors"])
def test_the_compiled_median_is_the_eager_one_exactly(native):
    noisy = torch.rand(2, 40, 40)
    simulator = SarSimulator({**SMALL_SIM, "compile": True, "components": {"median": {"native": native}}})
    statistics = simulator.speckle.statistics
    tensors = Median(native=False)(noisy, statistics)
    assert torch.equal(simulator._denoise(noisy, statistics), tensors)
    assert torch.equal(simulator.denoiser(noisy, statistics), tensors)


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra",
    [{}, SHIP_FEATURES, {"denoiser": "lee"}, {"noise_grid": "output"}],
    ids=["plain", "ship", "lee", "two_speckle_draws"],
)
def test_no_compiled_kernel_falls_back_to_eager_but_at_the_functions_kept_eager(extra):
    # Dynamo keeps what it traced per function across simulators: forget it, so this traces anew
    # (the later compiled tests then retrace too, their kernels read from inductor's disk cache).
    torch._dynamo.reset()
    counters.clear()
    SarSimulator({**SMALL_SIM, **extra, "compile": True}).simulate(SCENES)
    # Something Dynamo cannot trace skips the whole function, silently: every frame must compile,
    # and only the calls of the functions kept out of compilation (torch.compiler.disable) may
    # split a graph.
    assert counters["frames"]["total"] > 0
    assert counters["frames"]["ok"] == counters["frames"]["total"]
    assert not counters["unimplemented"], list(counters["unimplemented"])
    unexpected = [reason for reason in counters["graph_break"] if "torch.compiler.disable" not in reason]
    assert not unexpected, unexpected


@pytest.mark.slow
def test_a_process_keeps_every_kernel_compiled_across_differently_configured_simulators():
    # Dynamo keeps one entry per specialisation of a function (the speckle's draws, its dtype,
    # a static then a dynamic batch size), shared by every simulator of the process; at its
    # default limit of 8 the fourth configuration below ran the speckle eagerly, silently.
    torch._dynamo.reset()
    counters.clear()
    variants = [
        {},
        {"radar": {"thermal_noise": False}},
        {"speckle": "gamma"},
        {"noise_grid": "output"},
        {"speckle": "gamma", "radar": {"thermal_noise": False}},
        {"precision": "float64"},
    ]
    for extra in variants:
        simulator = SarSimulator({**SMALL_SIM, **extra, "compile": True})
        simulator.simulate(SCENES[1])
        simulator.simulate(SCENES)
    assert counters["frames"]["total"] > 0
    assert counters["frames"]["ok"] == counters["frames"]["total"]
    assert not counters["unimplemented"], list(counters["unimplemented"])


def test_the_kernels_keep_more_compiled_entries_than_dynamos_default(monkeypatch):
    taken = {}

    def recording(fn, **kwargs):
        taken.update(kwargs)
        return fn

    monkeypatch.setattr(torch, "compile", recording)
    kernels.fused(lambda x: x, True)
    if kernels._COMPILE_TAKES_LIMIT:
        assert taken["recompile_limit"] == kernels.RECOMPILE_LIMIT > 8
    else:
        assert torch._dynamo.config.recompile_limit >= kernels.RECOMPILE_LIMIT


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


class _ForeignSpeckle:
    """Stands for a plugin's speckle model: its module is not wakeml's."""

    statistics = NoiseStatistics(1.0, 0.0, 1.0)
    inversions = (speckle.Inversion(),)

    def __call__(self, intensity, generators):
        return intensity


def test_only_a_built_in_speckle_model_is_drawn_by_the_fused_kernel(monkeypatch):
    assert SarSimulator({**SMALL_SIM, "compile": False})._fused_inversions() is None
    builtin = SarSimulator({**SMALL_SIM, "compile": True})
    assert builtin._fused_inversions() == builtin.speckle.inversions
    builtin.speckle = speckle.GammaSpeckle(looks=3.0)  # a model replaced is followed
    assert builtin._fused_inversions() == speckle.GammaSpeckle(looks=3.0).inversions
    build = core.plugins.build

    def with_foreign_speckle(kind, name, params=None):
        if kind != "speckle":
            return build(kind, name, params)
        # As the registry hands a third-party model over: behind its checks, whose class is wakeml's.
        return CheckedImageModel(_ForeignSpeckle(), "speckle 'foreign' (tests)")

    monkeypatch.setattr(core.plugins, "build", with_foreign_speckle)
    # A plugin keeps its own __call__, whatever it holds, and runs on its caller's thread.
    foreign = SarSimulator({**SMALL_SIM, "compile": True})
    assert foreign.speckle.inversions == _ForeignSpeckle.inversions  # it does hold them
    assert foreign._fused_inversions() is None and not foreign._thread_safe
