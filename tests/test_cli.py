import importlib
import json
import subprocess
import sys

import numpy as np
import pytest

from wakeml import LAYERS
from wakeml.cli import VERBS, main
from wakeml.physics import median_native

SMALL = ["sim.scene_size_m=240", "sim.grid_size=96", "sim.output_size=57"]
NPZ_KEYS = {*LAYERS, "grid_spacing_m", "pixel_spacing_m", "params"}


def test_simulate_from_the_real_command_line(tmp_path):
    out, png = tmp_path / "scene.npz", tmp_path / "scene.png"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "wakeml",
            "simulate",
            *SMALL,
            "scene.wind_speed=6",
            f"out={out}",
            f"png={png}",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    with np.load(out) as data:
        assert set(data.files) == NPZ_KEYS
        params = json.loads(str(data["params"]))
        assert params["scene"]["wind_speed"] == 6.0 and params["sim"]["grid_size"] == 96
        # The sensor: the seed's platform, its NESZ, one look per 3.3 m cell (speckle on their grid).
        assert params["platform"] == "terrasar_x" and params["nesz_db"] == -19.0
        assert params["looks"] == 1.0
        # X band at 6 m/s: breaking zones cover about 1 % of the sea (docs/physics.md R16)
        assert 0.005 < params["breaking_zone_fraction"] < 0.02
        assert params["reference_nrcs"] > 0
        assert data["image"].shape == (57, 57) and data["sea_elevation"].shape == (96, 96)
        assert float(data["grid_spacing_m"]) == pytest.approx(2.5)
        assert not data["wake_elevation"].any()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_output_matches_the_python_api(tmp_path):
    import torch

    from wakeml import Scene, simulate

    out = tmp_path / "s.npz"
    assert main(["simulate", *SMALL, "scene.seed=9", "scene.incidence=45", f"out={out}"]) == 0
    api = simulate(
        Scene(seed=9, incidence=45.0, ship_speed=8.0, heading=45.0),
        sim=dict(scene_size_m=240.0, grid_size=96, output_size=57),
    )
    with np.load(out) as data:
        for name in ("nrcs", "image", "noisy", "denoised"):
            assert torch.equal(torch.from_numpy(data[name]), api[name][0]), name


def test_outputs_override_writes_only_those_layers(tmp_path):
    out = tmp_path / "s.npz"
    assert main(["simulate", *SMALL, "outputs=[image]", f"out={out}"]) == 0
    with np.load(out) as data:
        assert set(data.files) == {"image", "grid_spacing_m", "pixel_spacing_m", "params"}


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("scene.wind_speed=50", "scene.wind_speed = 50 m/s is outside its valid range [1, 20] m/s"),
        ("scene.incidence=70", "scene.incidence"),
        ("scene.ship=ferry", "scene.ship = 'ferry' is not one of"),
        ("scene.colour=red", "Could not override 'scene.colour'"),
        ("sim.fidelity=best", "sim.fidelity = 'best' is not one of: fast, standard, reference"),
        ("outputs=[pictures]", "unknown output(s) ['pictures']"),
    ],
)
def test_bad_overrides_exit_2_with_the_reason(override, message, capsys, tmp_path):
    assert main(["simulate", *SMALL, override, f"out={tmp_path / 'x.npz'}"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_usage_and_unknown_verb(capsys):
    assert main([]) == 0 and "simulate" in capsys.readouterr().out
    assert main(["train"]) == 2 and "unknown verb" in capsys.readouterr().err


def test_simulate_a_ship_writes_its_wake(tmp_path):
    out = tmp_path / "ship.npz"
    overrides = ["scene.ship=hsc_ii", "scene.ship_speed=10", "scene.heading=90", f"out={out}"]
    assert main(["simulate", *SMALL, *overrides]) == 0
    with np.load(out) as data:
        assert np.abs(data["wake_elevation"]).max() > 0.01
        assert json.loads(str(data["params"]))["scene"]["ship"] == "hsc_ii"


def test_simulate_with_every_ship_feature_records_them_and_marks_the_picture(tmp_path):
    out, png = tmp_path / "features.npz", tmp_path / "features.png"
    overrides = [
        "scene.ship=fishing_ii",
        "scene.ship_speed=7",
        "scene.heading=30",
        "sim.ship_echo=true",
        "sim.turbulent_wake=true",
        "sim.wake.breaking=true",
        f"out={out}",
        f"png={png}",
    ]
    assert main(["simulate", *SMALL, *overrides]) == 0
    with np.load(out) as data:
        params = json.loads(str(data["params"]))
    assert params["plan"]["ship_features"] == ["breaking", "turbulent_wake", "ship_echo"]
    assert params["ship_echo"]["rcs_m2"] == pytest.approx(1816.0, rel=1e-3)  # Skolnik, 0.50 kt at 9.65 GHz
    assert params["ship_echo"]["azimuth_offset_m"] < 0.0
    assert 0.0 <= params["breaking_energy_fraction"] < 1.0
    assert png.stat().st_size > 10_000
    plain = tmp_path / "plain.npz"
    assert main(["simulate", *SMALL, "scene.ship=fishing_ii", f"out={plain}"]) == 0
    with np.load(plain) as data:
        params = json.loads(str(data["params"]))
    assert params["plan"]["ship_features"] == [] and "ship_echo" not in params


def test_bench_runs_and_writes_its_tables(tmp_path, capsys):
    # The quick simulator section and the training one (with the data pipeline), on the smallest
    # settings: the fast preset, one repeat, one data step. tests/bench runs the others (stability, GMF, visibility, fidelity,
    # accuracy per preset) on their own.
    overrides = [
        "sections=[simulator,training]",
        "presets=[fast]",
        "repeats=1",
        "compiled=false",  # tests/simulator/test_kernels.py compiles
        "denoisers=[median]",
        "data_bench.fidelity=fast",
        "data_bench.batch_size=2",
        "data_bench.steps=1",
        "data_bench.workers=[0]",
        "data_bench.compile=false",
        "training_bench.experiments=[smoke]",
        "training_bench.steps=1",
        "training_bench.workers=[0]",
    ]
    assert main(["bench", *overrides, f"out_dir={tmp_path}"]) == 0
    training = (tmp_path / "training.md").read_text()
    assert "| smoke | grid | 8 | 227 | train from tensors in memory |" in training
    assert "| smoke | grid | 8 | 227 | train streaming, 0 workers |" in training
    assert "| smoke | continuous | 8 | 227 | train streaming, 0 workers |" in training
    assert (tmp_path / "training.csv").read_text().startswith("experiment,mode,batch_size,image_px,pipeline,")
    assert "The data pipeline against training" in training and "| DataLoader alone, 0 workers |" in training
    assert (tmp_path / "data.csv").read_text().startswith("pipeline,")
    text = (tmp_path / "simulator.md").read_text()
    assert "| fast |" in text and "ratio_to_fft" in text and "far_field_error" in text
    kernel = "C kernel" if median_native.kernel_available() else "tensors: no C kernel built"
    assert f"| median ({kernel}) | wakeml |" in text and "| median (native: false) | wakeml |" in text
    assert "train streaming" not in text
    assert (tmp_path / "simulator.csv").read_text().startswith("preset,")
    assert (tmp_path / "wake.csv").read_text().startswith("preset,solver,")
    assert (
        "compiled_scene_ms" in text
        and "every_facet_scene_ms" in text
        and "native_off_scene_ms" in text
        and "new_heading_ms" in text
        and "batch_8_ms_per_scene" in text
        and "singles_8_ms_per_scene" in text
        and "compiled_batch_8_ms_per_scene" in text
    )
    printed = capsys.readouterr()
    assert "Machine:" in printed.out
    assert "bench: simulator: no earlier run recorded" in printed.out
    durations = (tmp_path / "durations.csv").read_text().splitlines()
    assert durations[0] == "section,seconds,machine,finished" and len(durations) == 3
    # The next run says how long the last one took.
    assert main(["bench", *overrides, "sections=[training]", f"out_dir={tmp_path}"]) == 0
    assert "bench: training: about" in capsys.readouterr().out


def test_every_verb_is_a_command_module_with_run():
    assert set(VERBS) == {"fit", "tune", "evaluate", "simulate", "bench", "plugins", "export"}
    for verb, module in VERBS.items():
        assert module == f"wakeml.commands.{verb}" and callable(importlib.import_module(module).run)


@pytest.mark.parametrize(
    ("verb", "override", "key"),
    [
        ("export", "out={file}/export", "out"),
        ("simulate", "out={file}/scene.npz", "out"),
        ("simulate", "png={file}/scene.png", "png"),
        ("fit", "out_dir={file}/outputs", "out_dir"),
        ("evaluate", "evaluate.out={file}/evaluation evaluate.networks.denoised=run", "evaluate.out"),
        ("bench", "out_dir={file}/results", "out_dir"),
    ],
)
def test_every_writing_verb_refuses_an_output_it_cannot_create_before_working(
    verb, override, key, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert main([verb, *override.format(file=blocker).split()]) == 2
    message = capsys.readouterr().err
    assert f"{key} = " in message and f"cannot be created: {str(blocker)!r} is a file" in message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # nothing written, nothing simulated


def test_an_existing_file_where_a_folder_goes_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "export").write_text("")
    assert main(["export", "out=export"]) == 2
    assert "out = 'export' is a file, not a folder" in capsys.readouterr().err
