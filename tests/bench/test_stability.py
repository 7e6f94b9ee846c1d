"""Property tests over the documented parameter ranges, in float32 and float64."""

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import SMALL_SIM
from wakeml import SarSimulator, Scene
from wakeml.bench.stability import FLOAT32_TOLERANCE, corner_scenes, stability_rows, write_stability
from wakeml.errors import ParameterError
from wakeml.scene import MIN_SHIP_SPEED, SCENE_RANGES
from wakeml.ships import SHIPS

ELEVATION_FLOOR_M = 1e-6
"""Below this RMS the resolved sea is flat (its peak is off the grid) and float32 may flush it to 0."""

_simulators: dict[tuple[str, float], SarSimulator] = {}


def _simulator(precision: str, fetch: float) -> SarSimulator:
    key = (precision, fetch)
    if key not in _simulators:
        _simulators[key] = SarSimulator(
            {**SMALL_SIM, "precision": precision, "fetch_m": fetch, "cache_size": 4}
        )
    return _simulators[key]


def _in(key: str) -> st.SearchStrategy[float]:
    low, high, _ = SCENE_RANGES[key]
    return st.floats(low, high, allow_nan=False)


scenes = st.builds(
    Scene,
    ship=st.sampled_from(["none", *SHIPS]),
    ship_speed=st.floats(MIN_SHIP_SPEED, SCENE_RANGES["ship_speed"][1]),
    heading=_in("heading"),
    wind_speed=_in("wind_speed"),
    wind_dir=_in("wind_dir"),
    incidence=_in("incidence"),
    seed=st.integers(0, 2**63 - 1),
)
fetches = st.sampled_from([1e3, 2e4, 2e5])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes, fetch=fetches)
def test_layers_are_finite_and_non_negative_and_float32_agrees_with_float64(scene, fetch):
    single = _simulator("float32", fetch).simulate(scene)
    double = _simulator("float64", fetch).simulate(scene)
    for name in ("nrcs", "intensity", "noisy_intensity", "denoised_intensity", "image", "noisy", "denoised"):
        for layers in (single, double):
            assert torch.isfinite(layers[name]).all(), name
            assert (layers[name] >= 0).all(), name
        reference = double[name]
        distance = float((single[name].double() - reference).norm() / reference.norm().clamp_min(1e-300))
        assert distance < FLOAT32_TOLERANCE, (name, distance)
    wake = double["wake_elevation"]
    assert torch.isfinite(single["wake_elevation"]).all() and torch.isfinite(wake).all()
    wake_gap = float((single["wake_elevation"].double() - wake).norm())
    assert wake_gap <= FLOAT32_TOLERANCE * float(wake.norm()) + 1e-9
    elevation = double["sea_elevation"]
    assert torch.isfinite(single["sea_elevation"]).all() and torch.isfinite(elevation).all()
    gap = float((single["sea_elevation"].double() - elevation).pow(2).mean().sqrt())
    assert gap <= FLOAT32_TOLERANCE * float(elevation.pow(2).mean().sqrt()) + ELEVATION_FLOOR_M


@pytest.mark.parametrize("key", ["wind_speed", "wind_dir", "incidence"])
def test_just_outside_the_range_fails_clearly(key):
    low, high, _unit = SCENE_RANGES[key]
    for value in (low - 1e-3, high + 1e-3):
        with pytest.raises(ParameterError, match=f"scene.{key} = .* outside its valid range"):
            Scene(**{key: value})


def test_range_corners_are_finite():
    corners = [
        Scene(wind_speed=w, wind_dir=d, incidence=i, seed=1)
        for w in SCENE_RANGES["wind_speed"][:2]
        for d in (0.0, 360.0)
        for i in SCENE_RANGES["incidence"][:2]
    ]
    for fetch in (1e3, 2e5):
        for precision in ("float32", "float64"):
            out = _simulator(precision, fetch).simulate(corners)
            for name in ("nrcs", "image", "noisy", "denoised"):
                assert torch.isfinite(out[name]).all() and (out[name] >= 0).all()


def test_every_corner_is_finite_and_float32_stays_close(tmp_path):
    rows = stability_rows(SMALL_SIM)
    assert len(rows) == 2 * len(corner_scenes()) == 64
    assert {(r["ship"], r["heading"], r["fetch_m"]) for r in rows} >= {
        ("fishing_ii", 0.0, 1e3),
        ("cargo_ii", 90.0, 2e5),
    }
    for row in rows:
        assert row["finite_and_non_negative"], row
        assert row["float32_distance"] < FLOAT32_TOLERANCE, row
    report = write_stability(rows, tmp_path, "test machine", "small")
    assert "64 of 64 finite and non-negative" in (tmp_path / "stability.md").read_text()
    assert report.text.startswith("Machine: test machine\n\nEvery corner") and "|" not in report.text
    assert (tmp_path / "stability.csv").read_text().startswith("ship,ship_speed,heading,")
