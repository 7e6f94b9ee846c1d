"""Golden layers: a few scenes' every layer, recorded once and compared bit for bit.

The recording (``tests/golden/layers.json``) holds a SHA-256 of each layer's bytes and its
summary statistics. On the machine and torch build that recorded it (the CPU model, the
torch version and one thread are part of the record) the layers must be bitwise equal: a
restructuring that claims to preserve behaviour is held to that. Elsewhere floating-point
kernels may round differently, so the statistics are compared to float32 precision instead.

The record is of the tensor operations (``sim.native=false``): by default velocity bunching's C
kernel (``wakeml.physics.bunching_native``) adds its deposits in another order, the speckle's
(``wakeml.physics.speckle_native``) reads its draws from other tables and the facet table's
(``wakeml.physics.facet_table_native``) takes its own exponential (and the resize's,
``wakeml.physics.resize_native``, adds the sparse products' terms in its own build), so the default's layers are
held to the record's statistics at float32 precision on every machine.

Record again (only after a change that is meant to alter the numbers) with::

    WAKEML_RECORD_GOLDEN=1 .venv/bin/python -m pytest tests/simulator/test_golden.py
"""

import hashlib
import json
import os
import platform
from pathlib import Path

import numpy as np
import pytest
import torch

from wakeml import LAYERS, Scene, SimConfig, native
from wakeml.physics import bunching_native, facet_table_native, resize_native, speckle_native, uniforms_native
from wakeml.simulator import SarSimulator

RECORD = Path(__file__).parent / "golden" / "layers.json"
SCENES = [
    Scene(
        ship="passenger_i",
        ship_speed=8.0,
        heading=45.0,
        wind_speed=6.0,
        wind_dir=30.0,
        incidence=32.5,
        seed=7,
    ),
    Scene(wind_speed=4.0, wind_dir=200.0, incidence=25.0, seed=11),
]
"""One scene with the seed's Figure 1 ship and one open sea, simulated as one batch."""
PRESETS = ("fast", "standard")
EXTRA_KEYS = ("reference_nrcs", "range_to_velocity_s", "grid_spacing_m", "pixel_spacing_m")


def _environment() -> dict[str, str]:
    model = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return {"cpu": model, "torch": torch.__version__, "numpy": np.__version__, "threads": "1"}


def _summary(array: np.ndarray) -> dict[str, object]:
    values = array.astype(np.float64)
    return {
        "sha256": hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest(),
        "shape": list(array.shape),
        "dtype": str(array.dtype),
        "mean": float(values.mean()),
        "std": float(values.std()),
        "max": float(values.max()),
    }


def _layers(native: bool) -> dict[str, dict[str, dict[str, object]]]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # reductions split across threads may round differently
    try:
        out: dict[str, dict[str, dict[str, object]]] = {}
        for preset in PRESETS:
            simulator = SarSimulator(SimConfig(fidelity=preset, native=native))
            result = simulator.simulate(SCENES, outputs=LAYERS)
            out[preset] = {
                key: _summary(result[key].numpy()) for key in (*LAYERS, *EXTRA_KEYS) if key in result
            }
        return out
    finally:
        torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def layers() -> dict[str, dict[str, dict[str, object]]]:
    return _layers(native=False)


def test_golden_layers_are_unchanged(layers):
    if os.environ.get("WAKEML_RECORD_GOLDEN"):
        RECORD.parent.mkdir(exist_ok=True)
        RECORD.write_text(json.dumps({"environment": _environment(), "layers": layers}, indent=1) + "\n")
    recorded = json.loads(RECORD.read_text())
    _compare(layers, recorded, bitwise=recorded["environment"] == _environment())


def test_the_default_c_kernel_gives_the_golden_layers_to_float32_precision():
    built = native.compiler() is not None and native.enabled()
    kernels = (bunching_native, speckle_native, facet_table_native, resize_native, uniforms_native)
    assert all(kernel.kernel_available() == built for kernel in kernels)
    _compare(_layers(native=True), json.loads(RECORD.read_text()), bitwise=False)


def _compare(layers: dict[str, dict[str, dict[str, object]]], recorded: dict, bitwise: bool) -> None:
    assert set(layers) == set(recorded["layers"])
    for preset, expected_layers in recorded["layers"].items():
        assert set(layers[preset]) == set(expected_layers), preset
        for key, expected in expected_layers.items():
            got = layers[preset][key]
            assert got["shape"] == expected["shape"] and got["dtype"] == expected["dtype"], (preset, key)
            if bitwise:
                assert got["sha256"] == expected["sha256"], f"{preset} {key} is no longer bitwise equal"
            else:
                for stat in ("mean", "std", "max"):
                    assert got[stat] == pytest.approx(expected[stat], rel=1e-4, abs=1e-7), (preset, key, stat)


def test_every_layer_is_recorded_for_both_kinds_of_scene():
    recorded = json.loads(RECORD.read_text())["layers"]
    for preset in PRESETS:
        assert set(LAYERS) <= set(recorded[preset])
        # The batch holds a ship and an open sea: the wake layer is not all zeros.
        assert recorded[preset]["wake_elevation"]["max"] > 0.0
