"""The bench verb's settings: bench.yaml's keys, typed, and a bad value failing by its full key."""

from pathlib import Path

import pytest

from wakeml.bench.settings import (
    SECTIONS,
    BenchSettings,
    DataBenchSettings,
    FidelitySettings,
    Protocol,
    WakeOptionsSettings,
)
from wakeml.config import compose_config, to_container
from wakeml.errors import ParameterError
from wakeml.scene import Scene


def _settings(*overrides: str) -> BenchSettings:
    return BenchSettings.from_mapping(to_container(compose_config("bench", list(overrides))))


def test_the_defaults_are_bench_yaml_s():
    settings = _settings()
    assert settings == BenchSettings(
        scene=settings.scene, sim=settings.sim, preset_accuracy=settings.preset_accuracy
    )
    assert isinstance(settings.scene, Scene) and settings.out_dir == Path("benchmarks/results")
    assert settings.preset_accuracy.protocol == Protocol()
    assert settings.preset_accuracy_sim == {**settings.sim, "scene_size_m": 480.0, "output_size": 64}
    assert settings.fidelity == FidelitySettings() and settings.data_bench == DataBenchSettings()
    assert settings.wake_options == WakeOptionsSettings()
    assert settings.wake_options_sim["output_size"] == 96 and settings.wake_options.options[0] == "baseline"


def test_the_wake_options_section_takes_the_protocol_but_not_its_configurations():
    options = _settings("wake_options.options=[baseline,ship_echo]", "wake_options.epochs=2").wake_options
    assert options.options == ("baseline", "ship_echo") and options.protocol.epochs == 2
    with pytest.raises(ParameterError, match=r"wake_options\.configurations"):
        _settings("+wake_options.configurations=[[fast,fft]]")
    with pytest.raises(ParameterError, match=r"^wake_options\.options = 'wakes' is not one of: baseline"):
        _settings("wake_options.options=[wakes]")
    with pytest.raises(ParameterError, match=r"^wake_options\.breaking_fidelity"):
        _settings("wake_options.breaking_fidelity=best")


def test_overrides_arrive_typed():
    settings = _settings(
        "presets=[fast]", "data_bench.workers=[0]", "fidelity.threads=[2,null]", "sections=[stability,gmf]"
    )
    assert settings.presets == ("fast",) and settings.data_bench.workers == (0,)
    assert settings.fidelity.threads == (2, None) and settings.sections == ("gmf", "stability")
    assert _settings().sections == ("simulator",)
    assert _settings("sections=all").sections == SECTIONS
    pairs = _settings("preset_accuracy.configurations=[[fast,fft]]").preset_accuracy.protocol.configurations
    assert pairs == (("fast", "fft"),)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("repeats=0", r"^bench\.repeats = 0 is outside its valid range \[1, 100000\]$"),
        (
            "sections=[gmf,speed]",
            r"^bench\.sections = 'speed' is not one of: simulator, gmf, .*preset_accuracy, wake_options$",
        ),
        ("sections=everything", r"^bench\.sections = 'everything' is not one of: simulator, .*, all$"),
        ("threads=1.5", r"^bench\.threads = 1\.5 is not a whole number"),
        ("presets=[fastest]", r"^bench\.presets = 'fastest' is not one of: fast, standard, reference$"),
        ("wakes=sometimes", r"^bench\.wakes = 'sometimes' is not one of: true, false$"),
        ("+colour=red", r"^unknown key\(s\) \['bench\.colour'\]"),
        ("data_bench.fidelity=best", r"^data_bench\.fidelity = 'best'"),
        ("data_bench.threads=0", r"^data_bench\.threads = 0 is outside"),
        ("+data_bench.thread=1", r"^unknown key\(s\) \['data_bench\.thread'\]"),
        (
            "training_bench.experiments=[nope]",
            r"^training_bench\.experiments = 'nope' is not one of: .*smoke",
        ),
        ("training_bench.workers=[-1]", r"^training_bench\.workers = -1 is outside"),
        (
            "training_bench.modes=[random]",
            r"^training_bench\.modes = 'random' is not one of: grid, continuous",
        ),
        ("stability.fidelity=best", r"^stability\.fidelity = 'best'"),
        ("fidelity.repeats=0", r"^fidelity\.repeats = 0 is outside"),
        ("fidelity.threads=[]", r"^fidelity\.threads = \[\] must name"),
        ("fidelity.gpu=1", r"^fidelity\.gpu = 1 is not one of: true, false$"),
        ("preset_accuracy.epochs=0", r"^preset_accuracy\.epochs = 0 is outside its valid range"),
        ("preset_accuracy.incidences=[70.0]", r"^preset_accuracy\.incidences = 70\.0 deg is outside"),
        ("+preset_accuracy.epoch=3", r"^unknown key\(s\) \['preset_accuracy\.epoch'\]"),
        ("preset_accuracy.sim={output_size: 8}", r"^sim\.output_size = 8 px is outside"),
        ("sim.fetch_m=1", r"^sim\.fetch_m = 1 m is outside"),
        ("scene.wind_speed=50", r"^scene\.wind_speed = 50"),
    ],
)
def test_a_bad_value_fails_in_one_line_naming_its_key(override, message):
    with pytest.raises(ParameterError, match=message) as error:
        _settings(override)
    assert "\n" not in str(error.value)
