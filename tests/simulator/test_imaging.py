"""sim.native: velocity bunching, the speckle, the facet table's reads and the resize by their C kernels
give the tensor operations' layers to float rounding."""

import pytest
import torch

from tests.conftest import SMALL_SIM
from tests.simulator.test_golden import SCENES  # a ship scene and an open sea, one batch
from wakeml import SarSimulator, native
from wakeml.bench.metrics import relative_l2
from wakeml.bench.stability import FLOAT32_TOLERANCE
from wakeml.physics import bunching_native, facet_table_native, resize_native, speckle_native, uniforms_native

NO_BUNCHING = {**SMALL_SIM, "radar": {"velocity_bunching": False}}


@pytest.mark.parametrize("compile", [False, True], ids=["eager", "compiled"])
def test_the_c_kernels_layers_equal_the_tensor_ones_within_the_float32_tolerance(compile):
    # Where a compiler works the kernel must be built, or this compares the tensors with themselves.
    built = native.compiler() is not None and native.enabled()
    kernels = (bunching_native, speckle_native, facet_table_native, resize_native, uniforms_native)
    assert all(kernel.kernel_available() == built for kernel in kernels)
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


@pytest.mark.parametrize("native", [True, False])
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_sim_native_chooses_who_resizes(monkeypatch, native, precision):
    calls = []
    kernel = resize_native.native_resize

    def recorded(images, size):
        calls.append((images.shape, images.dtype))
        return kernel(images, size)

    monkeypatch.setattr(resize_native, "native_resize", recorded)
    layers = SarSimulator({**SMALL_SIM, "native": native, "precision": precision}).simulate(SCENES)
    expected = native and resize_native.kernel_available()
    # The three resized layers of both scenes (a batch may run a thread per scene).
    assert sum(shape[0] for shape, _ in calls) == (6 if expected else 0)
    assert all(dtype == getattr(torch, precision) for _, dtype in calls)
    assert layers["denoised_intensity"].shape == (2, 57, 57)


def test_no_bunching_no_kernel(monkeypatch):
    monkeypatch.setattr(bunching_native, "native_velocity_bunching", lambda *a: pytest.fail("bunched"))
    SarSimulator({**SMALL_SIM, "radar": {"velocity_bunching": False}}).simulate(SCENES[1])


@pytest.mark.parametrize("native", [True, False])
@pytest.mark.parametrize("compile", [False, True], ids=["eager", "compiled"])
def test_sim_native_chooses_who_draws_the_speckle(monkeypatch, native, compile):
    calls = []
    kernel = speckle_native.native_speckled_intensity

    def recorded(*args):
        calls.append(args[0].shape)
        return kernel(*args)

    monkeypatch.setattr(speckle_native, "native_speckled_intensity", recorded)
    SarSimulator({**SMALL_SIM, "native": native, "compile": compile}).simulate(SCENES)
    expected = native and speckle_native.kernel_available()
    assert calls if expected else not calls


def test_the_speckle_kernel_changes_a_noisy_pixel_by_float32_rounding_at_most(monkeypatch):
    # With bunching off, every facet evaluated (no table to read) and the resize by its sparse
    # products, the speckle's draws are all that sim.native changes.
    monkeypatch.setattr(resize_native, "applies", lambda images: False)
    settings = {**NO_BUNCHING, "facet_table": 0}
    tensors = SarSimulator({**settings, "native": False}).simulate(SCENES)
    kernel = SarSimulator({**settings, "native": True}).simulate(SCENES)
    assert torch.equal(kernel["intensity"], tensors["intensity"])
    noisy, reference = kernel["noisy_intensity"], tensors["noisy_intensity"]
    # A factor or the noise rounded to its float32 neighbour, and the sum rounded after them.
    torch.testing.assert_close(noisy, reference, rtol=5e-7, atol=0.0, equal_nan=True)


def test_a_float64_scene_keeps_the_tensor_draws(monkeypatch):
    monkeypatch.setattr(speckle_native, "native_speckled_intensity", lambda *a: pytest.fail("drawn in C"))
    SarSimulator({**NO_BUNCHING, "precision": "float64"}).simulate(SCENES[1])
