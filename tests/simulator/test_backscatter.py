"""The facet table (``sim.facet_table``): the NRCS read from it is the one evaluated at every pixel."""

import pytest
import torch

from tests.conftest import SMALL_SIM
from wakeml import SarSimulator, Scene, native
from wakeml.bench.metrics import relative_l2
from wakeml.bench.stability import FLOAT32_TOLERANCE
from wakeml.physics import facet_table_native
from wakeml.simulator.batch import SceneBatch, stack

TABLE_TOLERANCE = 2e-4
"""Relative L2 distance of the tabulated NRCS from every pixel's (measured: up to 1.4e-4 at
``standard``, where a low wind at 20 deg puts the near-specular clamp's kink inside the table)."""

SCENES = [
    Scene(wind_speed=10.0, wind_dir=30.0, incidence=32.5, seed=1),
    # Low wind, steep incidence: facets cross the minimum local incidence, a kink in the table.
    Scene(wind_speed=3.0, wind_dir=200.0, incidence=20.0, seed=2),
    # A fast ship: its wake's slopes reach 0.8, four times the sea's.
    Scene(ship="hsc_i", ship_speed=20.0, heading=45.0, wind_speed=5.0, wind_dir=30.0, incidence=45.0, seed=3),
]

FEATURES = {
    "plain": {},
    "all": {"turbulent_wake": True, "radar": {"unresolved_tilt": True}},
    "bragg_only": {"radar": {"breaking_zones": False, "hydrodynamic_modulation": False}},
}


@pytest.mark.parametrize("features", list(FEATURES), ids=list(FEATURES))
def test_the_tabulated_nrcs_is_every_pixels_within_its_tolerance(features):
    settings = {**SMALL_SIM, "facet_table": 128, **FEATURES[features]}
    tabulated = SarSimulator(settings).simulate(SCENES)
    direct = SarSimulator({**settings, "facet_table": 0}).simulate(SCENES)
    for index in range(len(SCENES)):
        distance = relative_l2(tabulated["nrcs"][index], direct["nrcs"][index])
        assert 0.0 < distance < TABLE_TOLERANCE, (index, distance)
        for name in ("intensity", "noisy_intensity", "denoised_intensity"):
            image_distance = relative_l2(tabulated[name][index], direct[name][index])
            assert image_distance < FLOAT32_TOLERANCE / 5, (index, name, image_distance)


@pytest.mark.parametrize("features", list(FEATURES), ids=list(FEATURES))
def test_the_tables_c_kernel_reads_the_tensor_versions_nrcs_to_float_rounding(features):
    settings = {**SMALL_SIM, "facet_table": 64, **FEATURES[features]}
    by_kernel = SarSimulator(settings).simulate(SCENES, ["nrcs"])["nrcs"]
    by_tensors = SarSimulator({**settings, "native": False}).simulate(SCENES, ["nrcs"])["nrcs"]
    assert facet_table_native.kernel_available() == (native.compiler() is not None and native.enabled())
    assert not torch.equal(by_kernel, by_tensors) or not facet_table_native.kernel_available()
    # Its own exponential: within a few units in the last place of torch's.
    torch.testing.assert_close(by_kernel, by_tensors, rtol=1e-6, atol=0.0)


@pytest.mark.parametrize("native_on", [True, False])
def test_the_tables_c_kernel_reads_float32_scenes_under_sim_native_only(monkeypatch, native_on):
    calls = []
    real = facet_table_native.native_nrcs_from_table
    monkeypatch.setattr(facet_table_native, "native_nrcs_from_table", lambda *a: calls.append(1) or real(*a))
    settings = {**SMALL_SIM, "facet_table": 32, "native": native_on}
    SarSimulator({**settings, "precision": "float64"}).simulate(SCENES[:2], ["nrcs"])
    assert not calls  # float64 takes the tensor version
    SarSimulator({**settings, "precision": "float32"}).simulate(SCENES[:2], ["nrcs"])
    assert bool(calls) == (native_on and native.compiler() is not None and native.enabled())


def test_a_finer_table_comes_closer():
    direct = SarSimulator({**SMALL_SIM, "facet_table": 0}).simulate(SCENES[:1], ["nrcs"])["nrcs"]
    tabulated = [
        SarSimulator({**SMALL_SIM, "facet_table": n}).simulate(SCENES[:1], ["nrcs"]) for n in (32, 64, 128)
    ]
    distances = [relative_l2(layers["nrcs"], direct) for layers in tabulated]
    # Bilinear interpolation: the error falls about fourfold per doubling.
    assert distances[0] > 2.5 * distances[1] > 6.0 * distances[2], distances


def test_a_flat_sea_reads_its_one_facet():
    tabulated_sim = SarSimulator({**SMALL_SIM, "facet_table": 64})
    every_pixel_sim = SarSimulator({**SMALL_SIM, "facet_table": 0})
    batch = SceneBatch.of([Scene(wind_speed=7.0, wind_dir=17.0, incidence=34.4)], torch.float32, "cpu")
    flat = torch.zeros(1, 12, 10)
    sea = {"slope_x": flat, "slope_y": flat}
    tabulated = tabulated_sim._backscatter(batch, sea)
    direct = every_pixel_sim._backscatter(batch, sea)
    assert torch.isfinite(tabulated).all() and (tabulated > 0).all()
    torch.testing.assert_close(tabulated, direct, rtol=1e-5, atol=0.0)


def test_a_batchs_tables_are_each_scenes_own_bitwise():
    backscatter = SarSimulator(
        {**SMALL_SIM, "facet_table": 48, "radar": {"unresolved_tilt": True}}
    )._backscatter
    scenes = SCENES
    batch = SceneBatch.of(scenes, torch.float32, "cpu")
    slopes = torch.randn(2, len(scenes), 20, 16, generator=torch.Generator().manual_seed(4)) * 0.1
    spectra = stack([backscatter._bragg_log_spectrum(s.wind_speed) for s in scenes])
    offsets = (3.0 * stack([backscatter._unresolved_slope_variances(s) for s in scenes])).sqrt()
    zones = stack([backscatter._breaking_zones(s) for s in scenes])
    args = (batch.incidence, slopes[0], slopes[1], batch.wind_speed, batch.wind_dir, spectra, offsets, zones)
    together = backscatter._facet_tables(*args)
    for i in range(len(scenes)):
        alone = backscatter._facet_tables(*(a[i : i + 1] for a in args))
        for whole, own in zip(together, alone, strict=True):
            assert torch.equal(whole[i : i + 1], own)


def test_each_scene_has_its_own_table():
    simulator = SarSimulator({**SMALL_SIM, "facet_table": 48})
    together = simulator.simulate(SCENES)["nrcs"]
    for index, scene in enumerate(SCENES):
        assert torch.equal(simulator.simulate(scene)["nrcs"][0], together[index])
