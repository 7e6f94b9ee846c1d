"""The simulator's settings: the code states each default once, the YAML lists the same."""

import dataclasses

import pytest
from omegaconf import OmegaConf

from wakeml import plugins
from wakeml.config import config_dir
from wakeml.errors import ParameterError
from wakeml.physics.denoise import Median
from wakeml.physics.spectra import Jonswap
from wakeml.simulator.config import SimConfig, default_components, quick_fft_size
from wakeml.simulator.platforms import PLATFORM_KEYS, PLATFORMS


def _yaml() -> dict:
    container = OmegaConf.to_container(OmegaConf.load(config_dir() / "sim" / "sar.yaml"))
    assert isinstance(container, dict)
    return container


def test_the_yaml_lists_every_default_of_the_code():
    listed = _yaml()
    assert SimConfig.from_mapping(listed) == SimConfig()
    resolved = SimConfig().to_dict()
    assert set(listed) == set(resolved) and set(listed["radar"]) == set(resolved["radar"])
    # The platform's keys are left null in the YAML (the platform fills them); the rest are listed.
    for key, value in listed["radar"].items():
        assert value == (None if key in PLATFORM_KEYS else resolved["radar"][key]), key
    assert {k: v for k, v in listed.items() if k != "radar"} == {
        k: v for k, v in resolved.items() if k != "radar"
    }


@pytest.mark.parametrize("name", sorted(PLATFORMS))
def test_a_platform_fills_the_radar_and_an_override_wins(name):
    config = SimConfig.from_mapping({"platform": name, "radar": {"polarisation": "VV"}})
    platform = PLATFORMS[name].radar
    assert config.radar.frequency_hz == platform["frequency_hz"]
    assert config.radar.nesz_db == platform["nesz_db"] and config.radar.looks == platform["looks"]
    assert config.radar.polarisation == "VV"
    assert SimConfig(platform=name).radar.altitude_m == platform["altitude_m"]


def test_an_unknown_platform_is_refused_by_name():
    with pytest.raises(ParameterError, match=r"sim\.platform = 'ers2' is not one of: terrasar_x"):
        SimConfig.from_mapping({"platform": "ers2"})


def test_the_yaml_lists_the_components_in_the_codes_order():
    # export.json records the settings in this order
    assert list(_yaml()["components"]) == list(SimConfig().components)


def test_component_defaults_are_the_component_classes_own():
    defaults = default_components()
    assert defaults["jonswap"] == {f.name: f.default for f in dataclasses.fields(Jonswap)}
    assert defaults["median"] == {f.name: f.default for f in dataclasses.fields(Median)}
    assert defaults["pierson_moskowitz"] == {}
    builtins = {
        p.name for kind in plugins.COMPONENT_KINDS for p in plugins.installed(kind) if p.package == "wakeml"
    }
    assert set(defaults) == builtins


def test_each_config_gets_its_own_copy_of_the_defaults():
    first = SimConfig()
    first.components["jonswap"]["gamma"] = 7.0
    assert SimConfig().components["jonswap"]["gamma"] == Jonswap().gamma


def test_a_partial_component_mapping_keeps_the_other_defaults():
    config = SimConfig.from_mapping({"components": {"frost": {"damping": 4.0}}})
    assert config.components["frost"] == {"size": 7, "damping": 4.0, "border": "reflect"}


@pytest.mark.parametrize(
    ("kind", "name", "params", "message"),
    [
        (
            "spectrum",
            "jonswap",
            {"gamma": 50.0},
            "sim.components.jonswap.gamma = 50.0 is outside its valid range [1, 10]",
        ),
        (
            "spectrum",
            "jonswap",
            {"peak_law": "x"},
            "sim.components.jonswap.peak_law = 'x' is not one of: textbook, hasselmann",
        ),
        (
            "spreading",
            "cos2s",
            {"s": -1.0},
            "sim.components.cos2s.s = -1.0 is outside its valid range [0, 1000]",
        ),
        (
            "speckle",
            "gamma",
            {"looks": 0.0},
            "sim.components.gamma.looks = 0.0 is outside its valid range [1, 1000]",
        ),
        ("denoiser", "median", {"size": 4}, "sim.components.median.size = 4 is not an odd number of pixels"),
        (
            "denoiser",
            "lee",
            {"size": 41},
            "sim.components.lee.size = 41 px is outside its valid range [1, 31] px",
        ),
        (
            "denoiser",
            "frost",
            {"border": "x"},
            "sim.components.frost.border = 'x' is not one of: reflect, mirror, nearest, wrap, constant",
        ),
    ],
)
def test_the_registry_names_a_built_in_parameter_by_its_full_key(kind, name, params, message):
    with pytest.raises(ParameterError) as error:
        plugins.build(kind, name, params)
    assert str(error.value) == message


def test_the_noise_grid_is_the_resolution_cells_rounded_up_to_a_quick_fft_size():
    assert [quick_fft_size(n) for n in (1, 16, 97, 145, 291)] == [1, 16, 98, 147, 294]
    for n in range(1, 400):
        size = quick_fft_size(n)
        assert size >= n and all(quick_fft_size(m) == size for m in range(n, size + 1))
    seed = SimConfig()  # 960 m over 3.3 m cells: 291 = 3 x 97, rounded up to 2 x 3 x 7^2
    assert seed.native_size == 294 and seed.sensor_looks == 1.0
    assert SimConfig(scene_size_m=2000.0, grid_size=640).native_size == 625  # 606 cells, up to 5^4
    assert SimConfig(scene_size_m=2000.0, grid_size=610).native_size == 610  # no more than the grid


@pytest.mark.parametrize("key", ["compile", "native", "reuse_memory"])
def test_the_simulators_switches_are_flags(key):
    with pytest.raises(ParameterError, match=rf"sim\.{key} = 'yes' is not one of: true, false"):
        SimConfig(**{key: "yes"})
