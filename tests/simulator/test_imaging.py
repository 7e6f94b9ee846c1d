"""sim.native: velocity bunching by its C kernel gives the tensor operations' layers to float rounding."""

import pytest
import torch

from tests.conftest import SMALL_SIM
from tests.simulator.test_golden import SCENES  # a ship scene and an open sea, one batch
from wakeml import SarSimulator, native
from wakeml.bench.metrics import relative_l2
from wakeml.bench.stability import FLOAT32_TOLERANCE
from wakeml.physics import bunching_native


@pytest.mark.parametrize("compile", [False, True], ids=["eager", "compiled"])
def test_the_c_kernels_layers_equal_the_tensor_ones_within_the_float32_tolerance(compile):
    # Where a compiler works the kernel must be built, or this compares the tensors with themselves.
    assert bunching_native.kernel_available() == (native.compiler() is not None and native.enabled())
    tensors = SarSimulator({**SMALL_SIM, "compile": compile, "native": False}).simulate(SCENES)
    kernel = SarSimulator({**SMALL_SIM, "compile": compile, "native": True}).simulate(SCENES)
    for name, reference in tensors.items():
        known = ~reference.isnan()
        assert torch.equal(known, ~kernel[name].isnan()), name
        assert relative_l2(kernel[name][known], reference[known]) < FLOAT32_TOLERANCE / 10, name


@pytest.mark.parametrize("native", [True, False])
def test_sim_native_chooses_who_bunches(monkeypatch, native):
    calls = []
    kernel = bunching_native.native_velocity_bunching

    def recorded(*args):
        calls.append(args[0].shape)
        return kernel(*args)

    monkeypatch.setattr(bunching_native, "native_velocity_bunching", recorded)
    SarSimulator({**SMALL_SIM, "native": native}).simulate(SCENES)
    expected = native and bunching_native.kernel_available()
    assert calls if expected else not calls


def test_no_bunching_no_kernel(monkeypatch):
    monkeypatch.setattr(bunching_native, "native_velocity_bunching", lambda *a: pytest.fail("bunched"))
    SarSimulator({**SMALL_SIM, "radar": {"velocity_bunching": False}}).simulate(SCENES[1])
