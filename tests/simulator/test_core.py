import math

import pytest
import torch

from tests.conftest import SMALL_SIM
from wakeml import LAYERS, SarSimulator, Scene, SimConfig, simulate
from wakeml.errors import ParameterError
from wakeml.physics.speckle import GammaSpeckle
from wakeml.simulator.config import FIDELITY_PRESETS
from wakeml.simulator.core import CHUNK_PLANE_BYTES


def test_every_layer_with_its_shape_and_spacings(small_sim):
    out = simulate(Scene(seed=1), sim=small_sim)
    n, m = small_sim["grid_size"], small_sim["output_size"]
    for name in ("sea_elevation", "wake_elevation", "nrcs"):
        assert out[name].shape == (1, n, n)
    for name in ("intensity", "noisy_intensity", "denoised_intensity", "image", "noisy", "denoised"):
        assert out[name].shape == (1, m, m)
    assert float(out["grid_spacing_m"]) == pytest.approx(240 / 96)
    assert float(out["pixel_spacing_m"]) == pytest.approx(240 / 57)
    assert set(LAYERS) <= set(out)


def test_default_output_grid_is_the_seeds():
    config = SimConfig()
    assert config.output_size == 227 and config.pixel_spacing_m == pytest.approx(4.229, abs=1e-3)
    assert config.grid_spacing_m < 3.3


def test_intensity_is_relative_to_the_mean_sea_return(small_sim):
    out = simulate(Scene(seed=2), outputs=["nrcs", "intensity"], sim=small_sim)
    assert float(out["intensity"].mean()) == pytest.approx(1.0, rel=1e-3)
    assert float(out["reference_nrcs"][0]) == pytest.approx(float(out["nrcs"].mean()), rel=1e-6)
    # So eq. (2) compresses the bright part logarithmically, as the seed intends.
    assert 0.1 < float((out["intensity"] > 1).float().mean()) < 0.9


def test_images_are_normalised(small_sim):
    out = simulate(Scene(seed=3), outputs=["image", "noisy", "denoised"], sim=small_sim)
    for name in ("image", "noisy", "denoised"):
        assert float(out[name].amax()) == pytest.approx(1.0) and float(out[name].amin()) >= 0.0


def _mean_nrcs(sim, **scene):
    out = simulate([Scene(seed=s, **scene) for s in range(3)], outputs=["nrcs"], sim=sim)
    return float(out["nrcs"].mean())


def test_mean_nrcs_falls_with_incidence_and_rises_with_wind(small_sim):
    levels = [_mean_nrcs(small_sim, incidence=i, wind_speed=6.0, wind_dir=90.0) for i in (20.0, 32.5, 45.0)]
    assert levels[0] > levels[1] > levels[2]
    for incidence in (20.0, 45.0):
        assert _mean_nrcs(small_sim, incidence=incidence, wind_speed=6.0, wind_dir=90.0) > _mean_nrcs(
            small_sim, incidence=incidence, wind_speed=3.0, wind_dir=90.0
        )


def test_upwind_is_brighter_than_crosswind_by_a_few_db(small_sim):
    # Wind along the look direction (+y) against wind along azimuth: short waves spread broadly,
    # so the contrast is a few dB (empirical GMFs), not the 20 dB of a narrow spreading at Bragg scales.
    along, across = _mean_nrcs(small_sim, wind_dir=90.0), _mean_nrcs(small_sim, wind_dir=0.0)
    assert 1.0 < 10 * math.log10(along / across) < 6.0
    seed_bragg = {**small_sim, "bragg_spectrum": "jonswap", "bragg_spreading": "cos2s"}
    assert _mean_nrcs(seed_bragg, wind_dir=90.0) > 10 * _mean_nrcs(seed_bragg, wind_dir=0.0)


def test_zero_range_to_velocity_gives_no_bunching(small_sim):
    scene = Scene(seed=4, wind_speed=6.0)
    zero = simulate(scene, outputs=["intensity"], sim={**small_sim, "radar": {"range_to_velocity_s": 0.0}})
    off = simulate(scene, outputs=["intensity"], sim={**small_sim, "radar": {"velocity_bunching": False}})
    on = simulate(scene, outputs=["intensity"], sim=small_sim)
    assert torch.equal(zero["intensity"], off["intensity"])
    assert not torch.allclose(on["intensity"], off["intensity"], rtol=0.05)


def test_range_to_velocity_follows_incidence(small_sim):
    out = simulate([Scene(incidence=i) for i in (20.0, 32.5, 45.0)], outputs=["intensity"], sim=small_sim)
    assert out["range_to_velocity_s"].tolist() == pytest.approx([71.97, 80.19, 95.65], abs=0.01)


def test_same_seed_is_bitwise_identical_and_another_seed_differs(small_sim):
    a = SarSimulator(small_sim).simulate(Scene(seed=11))
    b = SarSimulator(small_sim).simulate(Scene(seed=11))
    c = SarSimulator(small_sim).simulate(Scene(seed=12))
    for name in LAYERS:
        assert torch.equal(a[name], b[name]), name
    assert not torch.allclose(a["sea_elevation"], c["sea_elevation"])
    assert not torch.allclose(a["noisy"], c["noisy"])


def test_cached_spectra_give_the_same_scenes(small_sim):
    simulator = SarSimulator(small_sim)
    first = simulator.simulate(Scene(seed=5, wind_speed=6.0))
    simulator.simulate(Scene(seed=6, wind_speed=6.0))
    again = simulator.simulate(Scene(seed=5, wind_speed=6.0))
    uncached = SarSimulator({**small_sim, "cache_size": 0}).simulate(Scene(seed=5, wind_speed=6.0))
    for name in ("sea_elevation", "image", "noisy", "denoised"):
        assert torch.equal(first[name], again[name]) and torch.equal(first[name], uncached[name])


@pytest.mark.parametrize("sim", [SMALL_SIM, {}], ids=["small", "default"])
def test_a_batch_equals_single_calls_bitwise(sim):
    scenes = [
        Scene(seed=1, wind_speed=3.0, wind_dir=0.0, incidence=20.0),
        Scene(seed=2, wind_speed=6.0, wind_dir=135.0, incidence=32.5),
        Scene(seed=3, wind_speed=9.0, wind_dir=270.0, incidence=45.0),
    ]
    _assert_batch_equals_singles(SarSimulator(sim), scenes)


def _assert_batch_equals_singles(simulator: SarSimulator, scenes: list[Scene]) -> None:
    batch = simulator.simulate(scenes)
    for i, scene in enumerate(scenes):
        single = simulator.simulate(scene)
        for name in LAYERS:
            assert torch.equal(batch[name][i], single[name][0]), (name, i)


@pytest.fixture
def torch_threads():
    """Sets torch's intra-op threads for one test and puts them back after."""
    previous = torch.get_num_threads()
    yield torch.set_num_threads
    torch.set_num_threads(previous)


def test_a_batch_split_over_threads_equals_it_on_one_bitwise(small_sim, torch_threads):
    # Uneven parts, a part with no ship (its ship figures NaN), ship features on.
    sim = {**small_sim, "wake": {"breaking": True}, "ship_echo": True}
    scenes = [
        Scene(ship="fishing_i", ship_speed=4.0, heading=30.0, seed=1),
        Scene(seed=2, wind_speed=6.0),
        Scene(ship="fishing_i", ship_speed=4.0, heading=30.0, seed=3, incidence=40.0),
        Scene(seed=4),
        Scene(seed=5, wind_speed=9.0),
    ]
    simulator = SarSimulator(sim)
    torch_threads(1)
    assert simulator.batch_threads(len(scenes)) == 1
    alone = simulator.simulate(scenes)
    torch_threads(3)
    assert simulator.batch_threads(len(scenes)) == 3 and simulator.batch_threads(2) == 2
    torch_threads(16)  # at most four parts, each on its share of the threads
    assert simulator.batch_threads(len(scenes)) == 4
    torch_threads(3)
    split = SarSimulator(sim).simulate(scenes)  # its own caches: every wake solved in the call
    assert set(split) == set(alone)
    for name, values in alone.items():
        torch.testing.assert_close(split[name], values, rtol=0, atol=0, equal_nan=True, msg=name)
    assert math.isnan(float(split["breaking_energy_fraction"][3]))
    assert not math.isnan(float(split["breaking_energy_fraction"][2]))


@pytest.mark.parametrize(("preset", "chunk"), [("fast", 32), ("standard", 8), ("reference", 1)])
def test_a_chunks_planes_stay_within_chunk_plane_bytes(preset, chunk):
    simulator = SarSimulator({"fidelity": preset})
    grid = simulator.grid
    plane = (grid.size + 2 * grid.margin) * grid.size * simulator.dtype.itemsize
    assert plane == simulator.wake_grid.rows * grid.size * simulator.dtype.itemsize
    assert simulator.scenes_per_chunk() == chunk
    assert chunk * plane <= CHUNK_PLANE_BYTES < 2 * chunk * plane


def test_a_grid_too_large_for_the_threshold_goes_one_scene_at_a_time():
    simulator = SarSimulator({"grid_size": 2048, "precision": "float64"})
    assert simulator.scenes_per_chunk() == 1


def test_a_batch_off_the_cpu_goes_through_whole(small_sim):
    simulator = SarSimulator(small_sim)
    simulator.device = torch.device("meta")  # as a GPU's: only the device's type is read
    assert simulator.scenes_per_chunk() is None


def test_a_batch_in_chunks_equals_it_in_one_pass_bitwise(small_sim, torch_threads, monkeypatch):
    # Uneven chunks, a chunk with no ship (its ship figures NaN), ship features on.
    sim = {**small_sim, "wake": {"breaking": True}, "ship_echo": True}
    scenes = [
        Scene(seed=1),
        Scene(seed=2, wind_speed=6.0),
        Scene(ship="fishing_i", ship_speed=4.0, heading=30.0, seed=3),
        Scene(seed=4, incidence=40.0),
        Scene(ship="fishing_i", ship_speed=4.0, heading=30.0, seed=5),
    ]
    torch_threads(1)
    whole = SarSimulator(sim)
    assert whole.scenes_per_chunk() >= len(scenes)
    alone = whole.simulate(scenes)
    chunked = SarSimulator(sim)
    passes, chunk_timings = [], []
    one_pass = chunked._simulate_chunk

    def recorded(batch, outputs):
        passes.append(len(batch.scenes))
        result, timings = one_pass(batch, outputs)
        chunk_timings.append(dict(timings))
        return result, timings

    monkeypatch.setattr(chunked, "scenes_per_chunk", lambda: 2)
    monkeypatch.setattr(chunked, "_simulate_chunk", recorded)
    split = chunked.simulate(scenes)
    assert passes == [2, 2, 1]
    assert set(split) == set(alone)
    for name, values in alone.items():
        torch.testing.assert_close(split[name], values, rtol=0, atol=0, equal_nan=True, msg=name)
    assert math.isnan(float(split["breaking_energy_fraction"][0]))
    assert not math.isnan(float(split["breaking_energy_fraction"][2]))
    assert set(chunked.timings) == set(whole.timings)
    for stage, seconds in chunked.timings.items():
        assert seconds == pytest.approx(sum(t.get(stage, 0.0) for t in chunk_timings)), stage
    # Two threads, each part (2 and 3 scenes) in chunks of its own: 2, and 2 and 1.
    passes.clear()
    torch_threads(2)
    assert chunked.batch_threads(len(scenes)) == 2
    threaded = chunked.simulate(scenes)
    assert sorted(passes) == [1, 2, 2]
    for name, values in alone.items():
        torch.testing.assert_close(threaded[name], values, rtol=0, atol=0, equal_nan=True, msg=name)


def test_a_batch_stays_on_one_thread_where_threads_are_not_safe_or_useless(small_sim, torch_threads):
    torch_threads(2)
    assert SarSimulator({**small_sim, "compile": True}).batch_threads(8) == 1
    assert SarSimulator(small_sim).batch_threads(1) == 1
    plugin = SarSimulator(small_sim)
    plugin._thread_safe = False  # as with a component from outside wakeml
    assert plugin.batch_threads(8) == 1


def test_the_stage_timings_of_a_split_batch_add_the_parts(small_sim, torch_threads):
    torch_threads(2)
    simulator = SarSimulator(small_sim)
    simulator.simulate([Scene(seed=1), Scene(seed=2)])
    assert set(simulator.timings) == {"sea", "nrcs", "intensity", "speckle", "denoise", "normalise"}
    assert all(seconds > 0 for seconds in simulator.timings.values())


def test_noise_free_requests_never_call_the_speckle_model(small_sim, monkeypatch):
    simulator = SarSimulator(small_sim)
    calls = []

    class Spy:
        statistics = GammaSpeckle(1.0).statistics

        def __call__(self, intensity, generators):
            calls.append(len(generators))
            return intensity

    monkeypatch.setattr(simulator, "speckle", Spy())
    plan = simulator.plan(["image", "intensity"])
    assert "speckle" not in plan.stages and "denoise" not in plan.stages
    simulator.simulate(Scene(), outputs=["image", "intensity", "nrcs", "sea_elevation"])
    assert calls == []
    simulator.simulate(Scene(), outputs=["noisy", "denoised"])
    assert calls == [1]  # the two variants share one speckle draw and one noise-free simulation


def test_plan_computes_only_the_sea_fields_it_needs(small_sim):
    simulator = SarSimulator(small_sim)
    assert simulator.plan(["sea_elevation"]).sea_fields == ("elevation",)
    assert simulator.plan(["sea_elevation"]).stages == ("sea",)
    assert simulator.plan(["nrcs"]).sea_fields == ("slope_x", "slope_y", "hydrodynamic", "radial_velocity")
    no_motion = SarSimulator(
        {**small_sim, "radar": {"velocity_bunching": False, "hydrodynamic_modulation": False}}
    )
    assert no_motion.plan(["image"]).sea_fields == ("slope_x", "slope_y")
    assert "radial_velocity" in simulator.plan(["image"]).sea_fields
    assert simulator.plan(["wake_elevation"]).stages == ()
    low, high = simulator.plan().band
    assert low == pytest.approx(math.pi / 240.0) and high == pytest.approx(math.pi / 2.5)
    with pytest.raises(ParameterError, match="unknown output"):
        simulator.plan(["picture"])


def test_noisy_and_denoised_variants_share_one_noise_free_scene(small_sim):
    simulator = SarSimulator(small_sim)
    all_layers = simulator.simulate(Scene(seed=8))
    clean_only = simulator.simulate(Scene(seed=8), outputs=["image"])
    noisy_only = simulator.simulate(Scene(seed=8), outputs=["noisy"])
    assert torch.equal(all_layers["image"], clean_only["image"])
    assert torch.equal(all_layers["noisy"], noisy_only["noisy"])
    assert torch.equal(all_layers["nrcs"], simulator.simulate(Scene(seed=8), outputs=["nrcs"])["nrcs"])
    denoised_only = simulator.simulate(Scene(seed=8), outputs=["denoised"])  # no resize of the others
    assert torch.equal(all_layers["denoised"], denoised_only["denoised"])


def test_sea_elevation_variance_matches_its_spectrum(small_sim):
    simulator = SarSimulator({**small_sim, "precision": "float64"})
    scene = Scene(wind_speed=6.0)
    target = float(simulator.directional_spectrum(scene).sum()) * simulator.dk**2
    out = simulator.simulate([Scene(seed=s, wind_speed=6.0) for s in range(40)], outputs=["sea_elevation"])
    assert float(out["sea_elevation"].pow(2).mean()) == pytest.approx(target, rel=0.05)


def test_a_ship_adds_its_wake_to_the_scene(small_sim):
    simulator = SarSimulator(small_sim)
    sea = simulator.simulate(Scene(seed=3))
    ship = simulator.simulate(Scene(seed=3, ship="hsc_ii", ship_speed=8.0, heading=30.0))
    assert not sea["wake_elevation"].any() and ship["wake_elevation"].abs().max() > 0.05
    assert torch.equal(sea["sea_elevation"], ship["sea_elevation"])  # the wake is a layer of its own
    assert not torch.allclose(sea["nrcs"], ship["nrcs"]) and not torch.allclose(sea["image"], ship["image"])


def test_a_wake_is_computed_once_and_only_for_ships(small_sim, monkeypatch):
    simulator = SarSimulator(small_sim)
    calls = []

    class Spy:
        def __init__(self, solver):
            self.solver = solver

        def solve(self, *args, **kwargs):
            calls.append(args[1:3])
            return self.solver.solve(*args, **kwargs)

    monkeypatch.setattr(simulator, "wake_solver", Spy(simulator.wake_solver))
    simulator.simulate([Scene(seed=s) for s in range(3)])
    assert calls == []
    for wind, incidence, seed in ((3.0, 20.0, 1), (6.0, 45.0, 2), (9.0, 32.5, 3)):
        simulator.simulate(
            Scene(
                ship="tanker_i", ship_speed=7.0, heading=90.0, wind_speed=wind, incidence=incidence, seed=seed
            )
        )
    assert calls == [(7.0, 90.0)]


def test_a_mixed_batch_equals_single_calls(small_sim):
    scenes = [Scene(seed=1), Scene(seed=2, ship="fishing_ii", ship_speed=6.0, heading=200.0, wind_speed=6.0)]
    _assert_batch_equals_singles(SarSimulator(small_sim), scenes)


def test_figure_one_case_shows_a_visible_wake():
    # The seed's Figure 1: Passenger Vessel I, 8 m/s, heading 45 deg, wind 3 m/s, incidence 20 deg.
    simulator = SarSimulator()
    case = dict(wind_speed=3.0, incidence=20.0, seed=0)
    outputs = ["intensity", "image"]
    sea = simulator.simulate(Scene(**case), outputs=outputs)
    ship = simulator.simulate(
        Scene(ship="passenger_i", ship_speed=8.0, heading=45.0, **case), outputs=outputs
    )
    behind = (slice(20, 113), slice(20, 113))  # the ship sails towards +x, +y from the centre
    ahead = (slice(130, 220), slice(130, 220))
    image_change = ship["image"][0] - sea["image"][0]
    # Behind the ship the wake changes the noise-free image by more than the sea's own texture...
    assert float(image_change[behind].std()) > float(sea["image"][0][behind].std())
    # ...and ahead of it the intensity hardly changes.
    intensity_change = ship["intensity"][0] - sea["intensity"][0]
    assert float(intensity_change[ahead].std()) < 0.1 * float(sea["intensity"][0][ahead].std())


def test_ship_speed_must_carry_a_wake():
    with pytest.raises(ParameterError, match=r"scene\.ship_speed = 0\.5 m/s is below 1 m/s"):
        Scene(ship="cargo_i", ship_speed=0.5)
    assert Scene(ship="none", ship_speed=0.0).ship_speed == 0.0


def test_fidelity_presets():
    assert FIDELITY_PRESETS["reference"].precision == "float64"
    assert SimConfig(fidelity="reference").dtype == torch.float64
    assert SimConfig(fidelity="fast").dtype == torch.float32
    sizes = [SimConfig(fidelity=f).resolved_grid_size for f in ("fast", "standard", "reference")]
    assert sizes == sorted(sizes) and all(960.0 / s < 3.3 for s in sizes)
    # The yardstick evaluates every facet; the others read them from a table.
    tables = [SimConfig(fidelity=f).resolved_facet_table for f in ("fast", "standard", "reference")]
    assert tables[2] == 0 and 0 < tables[0] <= tables[1]
    assert SimConfig(fidelity="fast", facet_table=0).resolved_facet_table == 0


@pytest.mark.parametrize(
    ("values", "fragment"),
    [
        ({"fidelity": "ultra"}, "sim.fidelity = 'ultra' is not one of: fast, standard, reference"),
        ({"grid_size": 256}, "coarser than the 3.3 m resolution"),
        (
            {"spectrum": "foo"},
            "sim.spectrum = 'foo' is not installed; installed in wakeml.spectra: elfouhaily (wakeml)",
        ),
        ({"colour": 1}, "unknown key(s) ['sim.colour']"),
        ({"radar": {"polarisation": "HV"}}, "sim.radar.polarisation = 'HV' is not one of: HH, VV"),
        ({"fetch_m": 10.0}, "sim.fetch_m = 10.0 m is outside its valid range"),
        ({"components": {"cos2s": {"width": 3}}}, "sim.components.cos2s"),
        ({"wake": {"solver": "spline"}}, "sim.wake.solver = 'spline' is not one of: fft, integral"),
        ({"wake": {"pad": 4}}, "unknown key(s) ['sim.wake.pad']"),
        ({"facet_table": 8}, "sim.facet_table = 8 must be 0 (every pixel evaluated) or an integer"),
        ({"facet_table": 100.5}, "sim.facet_table = 100.5 must be 0"),
    ],
)
def test_bad_sim_settings_fail_clearly(values, fragment):
    with pytest.raises(ParameterError) as error:
        SarSimulator(values)
    assert fragment in str(error.value)


@pytest.mark.parametrize("spectrum", ["jonswap", "pierson_moskowitz", "elfouhaily"])
@pytest.mark.parametrize("spreading", ["cos2s", "mitsuyasu"])
def test_every_spectrum_and_spreading_simulates(small_sim, spectrum, spreading):
    out = simulate(
        Scene(seed=1), outputs=["image"], sim={**small_sim, "spectrum": spectrum, "spreading": spreading}
    )
    assert torch.isfinite(out["image"]).all()


@pytest.mark.parametrize("speckle", ["k", "gamma"])
@pytest.mark.parametrize("denoiser", ["median", "lee", "frost"])
def test_every_speckle_and_denoiser_simulates(small_sim, speckle, denoiser):
    out = simulate(
        Scene(seed=1), outputs=["denoised"], sim={**small_sim, "speckle": speckle, "denoiser": denoiser}
    )
    assert torch.isfinite(out["denoised"]).all()


def test_vv_is_brighter_than_hh_at_45_degrees(small_sim):
    hh = _mean_nrcs(small_sim, incidence=45.0)
    vv = _mean_nrcs({**small_sim, "radar": {"polarisation": "VV"}}, incidence=45.0)
    assert 4.0 < vv / hh < 9.0


def test_small_sim_is_used_by_the_suite():
    assert SMALL_SIM["scene_size_m"] / SMALL_SIM["grid_size"] < 3.3


def test_scenes_sharing_a_wake_keep_their_batch_shape(small_sim):
    scenes = [Scene(ship="cargo_i", ship_speed=5.0, seed=s) for s in range(3)]
    out = SarSimulator(small_sim).simulate(scenes)
    assert out["wake_elevation"].shape == (3, 96, 96) and out["image"].shape == (3, 57, 57)
    _assert_batch_equals_singles(SarSimulator(small_sim), scenes)


def test_the_noise_floor_shows_in_a_dark_noisy_scene(small_sim):
    # Low wind, 45 deg, crosswind: the open sea is below TerraSAR-X's -19 dB NESZ.
    simulator = SarSimulator({**small_sim, "fidelity": "fast"})
    scene = Scene(wind_speed=2.0, wind_dir=0.0, incidence=45.0, seed=3)
    layers = simulator.simulate(scene, outputs=["intensity", "noisy_intensity"])
    reference = float(layers["reference_nrcs"][0])
    nesz = 10 ** (-19.0 / 10.0)
    assert reference < nesz
    noisy_nrcs = float(layers["noisy_intensity"].double().mean()) * reference
    assert noisy_nrcs >= nesz
    # The noise-free intensity keeps its scale: its mean is the open sea's, 1.
    assert float(layers["intensity"].double().mean()) == pytest.approx(1.0, rel=0.05)
    quiet = SarSimulator({**small_sim, "fidelity": "fast", "radar": {"thermal_noise": False}})
    quiet_nrcs = float(quiet.simulate(scene, outputs=["noisy_intensity"])["noisy_intensity"].double().mean())
    assert quiet_nrcs * reference < nesz


def test_speckle_looks_follow_the_sensor_unless_set(small_sim):
    # The seed's order: speckle on the grid of the 3.3 m cells, one look each.
    assert SarSimulator(SimConfig.from_mapping(small_sim)).speckle.looks == 1.0
    on_output = SimConfig.from_mapping({**small_sim, "noise_grid": "output"})
    assert SarSimulator(on_output).speckle.looks == pytest.approx((240.0 / 57.0) ** 2 / 3.3**2, rel=1e-3)
    coarse = SarSimulator({**small_sim, "platform": "sentinel1_iw"})
    assert coarse.speckle.looks == pytest.approx(4.4)  # 22 x 20 m cells are larger than the pixels
    fixed = SarSimulator({**small_sim, "components": {"k": {"looks": 1.0}}})
    assert fixed.speckle.looks == 1.0


def test_the_bragg_term_leaves_the_resolved_sea_alone(small_sim):
    scene = Scene(wind_speed=6.0, wind_dir=30.0, incidence=30.0, seed=2)
    seed_bragg = {**small_sim, "bragg_spectrum": None, "bragg_spreading": None}
    now = simulate(scene, outputs=["sea_elevation", "nrcs"], sim=small_sim)
    before = simulate(scene, outputs=["sea_elevation", "nrcs"], sim=seed_bragg)
    assert torch.equal(now["sea_elevation"], before["sea_elevation"])
    assert not torch.allclose(now["nrcs"], before["nrcs"])


def test_noise_acts_on_the_resolution_cells_grid_then_the_image_is_resized(small_sim):
    config = SimConfig.from_mapping(small_sim)
    assert config.native_size == 75 and config.noise_size == 75  # 240 m / 3.3 m = 73, rounded up to 3 x 5^2
    layers = simulate(Scene(seed=4), outputs=["intensity", "noisy", "denoised"], sim=small_sim)
    assert layers["noisy"].shape == layers["denoised"].shape == layers["intensity"].shape == (1, 57, 57)
    output = simulate(
        Scene(seed=4), outputs=["intensity", "noisy"], sim={**small_sim, "noise_grid": "output"}
    )
    assert not torch.allclose(layers["noisy"], output["noisy"])
    assert float(layers["intensity"].mean()) == pytest.approx(float(output["intensity"].mean()), rel=0.02)


def test_unresolved_tilt_raises_the_bragg_nrcs_most_where_it_falls_fastest(small_sim):
    bragg = {"breaking_zones": False}
    plain = SarSimulator({**small_sim, "fidelity": "fast", "radar": bragg})
    tilted = SarSimulator({**small_sim, "fidelity": "fast", "radar": {**bragg, "unresolved_tilt": True}})
    gains = []
    for incidence in (25.0, 45.0):
        scene = Scene(wind_speed=8.0, wind_dir=0.0, incidence=incidence, seed=1)
        a = float(plain.simulate(scene, outputs=["nrcs"])["nrcs"].double().mean())
        b = float(tilted.simulate(scene, outputs=["nrcs"])["nrcs"].double().mean())
        gains.append(10 * math.log10(b / a))
    assert 0.0 < gains[1] < gains[0] < 3.0
    # Off by default, and the resolved sea is the same either way.
    assert not SimConfig().radar.unresolved_tilt


def test_breaking_zones_raise_hh_more_than_vv_and_most_at_low_incidence_and_high_wind(small_sim):
    def gain(polarisation: str, wind: float, incidence: float) -> float:
        scene = Scene(wind_speed=wind, wind_dir=0.0, incidence=incidence, seed=1)
        levels = []
        for zones in (False, True):
            radar = {"polarisation": polarisation, "breaking_zones": zones}
            sim = SarSimulator({**small_sim, "fidelity": "fast", "radar": radar})
            levels.append(float(sim.simulate(scene, outputs=["nrcs"])["nrcs"].double().mean()))
        return 10 * math.log10(levels[1] / levels[0])

    assert gain("HH", 10.0, 30.0) > gain("VV", 10.0, 30.0) > 0.0
    assert gain("VV", 10.0, 25.0) > gain("VV", 10.0, 40.0)
    assert gain("VV", 12.0, 30.0) > gain("VV", 5.0, 30.0)
    assert SimConfig().radar.breaking_zones


def test_breaking_zones_return_more_looking_upwind_than_downwind(small_sim):
    # They lean towards the waves' travel, so they face a radar the wind blows towards.
    def up_over_down(zones: bool) -> float:
        sim = SarSimulator({**small_sim, "fidelity": "fast", "radar": {"breaking_zones": zones}})
        levels = []
        for wind_dir in (270.0, 90.0):  # the wind blowing towards the radar (-y), then away
            scene = Scene(wind_speed=12.0, wind_dir=wind_dir, incidence=40.0, seed=2)
            levels.append(float(sim.simulate(scene, outputs=["nrcs"])["nrcs"].double().mean()))
        return levels[0] / levels[1]

    assert up_over_down(True) > up_over_down(False) * 1.01


def test_forgetting_wakes_keeps_the_heading_zero_solves_and_sampling_matrices(monkeypatch):
    simulator = SarSimulator({**SMALL_SIM, "wake": {"solver": "fft", "rotate": True}})
    scene = Scene(ship="fishing_i", ship_speed=4.0, heading=30.0)
    first = simulator.wake(scene)["elevation"]
    simulator.forget_wakes()
    # The heading is turned again from the kept heading-0 solve and matrix, neither built again.
    solver = simulator.wake_solver
    monkeypatch.setattr(type(solver.base), "solve", lambda *args, **kwargs: pytest.fail("solved again"))
    monkeypatch.setattr(solver, "sampling_matrix", lambda *args: pytest.fail("matrix built again"))
    assert torch.equal(simulator.wake(scene)["elevation"], first)
