"""The package as users install it: configs and C sources inside the wheel, importable entry points."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from wakeml.config import compose_config, config_dir

ROOT = Path(__file__).resolve().parents[1]


def test_configs_are_found_and_compose():
    assert (config_dir() / "simulate.yaml").is_file()
    cfg = compose_config("simulate", ["scene.wind_speed=6"])
    assert cfg.scene.wind_speed == 6 and cfg.sim.name == "sar"


def test_config_defaults_match_the_code_defaults():
    from wakeml import Scene, SimConfig
    from wakeml.config import to_container

    cfg = to_container(compose_config("simulate"))
    sim = SimConfig.from_mapping(cfg["sim"])
    assert sim == SimConfig()
    scene = Scene.from_mapping(cfg["scene"])
    assert scene.wind_speed == Scene().wind_speed and scene.incidence == Scene().incidence


@pytest.mark.slow
def test_the_wheel_ships_the_configs(tmp_path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    if result.returncode != 0 and "hatchling" in result.stderr:
        result = subprocess.run(
            [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
            capture_output=True,
            text=True,
            check=False,
        )
    assert result.returncode == 0, result.stderr
    (wheel,) = tmp_path.glob("wakeml-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {
        "wakeml/configs/simulate.yaml",
        "wakeml/configs/sim/sar.yaml",
        "wakeml/configs/scene/default.yaml",
        "wakeml/native/median.c",  # the C kernels are built from their sources where they run
        "wakeml/native/bunching.c",
        "wakeml/native/speckle.c",
    } <= names
