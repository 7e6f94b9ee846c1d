"""``python -m wakeml fit`` end to end: MLflow store, artifacts, resume into the same run."""

import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
import torch
from mlflow.tracking import MlflowClient

from wakeml.cli import main
from wakeml.config import compose_config, config_dir
from wakeml.training.fit import prepare
from wakeml.training.tracking import RUN_ID_FILE

# A 480 m scene on 3 m cells, 113 px images: AlexNet still fits, everything is quicker.
QUICK = ["sim.scene_size_m=480", "sim.grid_size=160", "sim.output_size=113"]


def _fit(cwd: Path, *overrides: str, wait: bool = True) -> subprocess.Popen | subprocess.CompletedProcess:
    command = [sys.executable, "-m", "wakeml", "fit", *overrides]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    if not wait:
        return subprocess.Popen(
            command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=False)


def _client(cwd: Path) -> MlflowClient:
    return MlflowClient(tracking_uri=f"sqlite:///{cwd.resolve() / 'mlflow.db'}")


@pytest.mark.slow
def test_smoke_fit_from_the_cli_is_tracked_in_the_sqlite_store(tmp_path):
    result = _fit(tmp_path, "experiment=smoke")
    assert result.returncode == 0, result.stderr[-3000:]
    printed = result.stdout + result.stderr
    for benign in ("💡 Tip", "LeafSpec", "You have overridden `on_after_batch_transfer`"):
        assert benign not in printed, benign  # silenced at their source (wakeml/training/quiet.py)
    assert "projected wall time" in printed
    client = _client(tmp_path)
    (experiment,) = [e for e in client.search_experiments() if e.name == "wakeml"]
    (run,) = client.search_runs([experiment.experiment_id])
    assert run.info.run_name == "smoke" and run.info.status == "FINISHED"
    assert (
        run.data.params["model.learning_rate"] == "0.0025684" and run.data.params["data.source"] == "stream"
    )
    for metric in ("train/loss", "train/acc", "val/loss", "val/acc", "test/acc/denoised", "test/acc/noisy"):
        assert metric in run.data.metrics, metric
    # The run's own variant (denoised) is also test/acc, the metric runs are sorted by.
    assert run.data.metrics["test/acc"] == run.data.metrics["test/acc/denoised"]
    assert max(m.step for m in client.get_metric_history(run.info.run_id, "train/loss")) >= 15
    artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert {
        "config.yaml",
        "best.ckpt",
        "confusion_denoised.png",
        "confusion_noisy.png",
        "sample_grid.png",
    } <= artifacts


@pytest.mark.slow
def test_a_killed_fit_resumes_into_the_same_run(tmp_path, monkeypatch):
    overrides = [
        "experiment=smoke",
        *QUICK,
        "trainer.val_check_interval=3",
        "trainer.log_every_n_steps=1",
        "test=false",
    ]
    process = _fit(tmp_path, *overrides, "trainer.max_steps=60", wait=False)
    last = tmp_path / "outputs" / "smoke" / "checkpoints" / "last.ckpt"
    deadline = time.time() + 240
    while time.time() < deadline and not last.exists():
        time.sleep(0.2)
    time.sleep(1.0)  # let the checkpoint's rename finish
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert last.exists()
    run_id = (tmp_path / "outputs" / "smoke" / RUN_ID_FILE).read_text()
    before = max(m.step for m in _client(tmp_path).get_metric_history(run_id, "train/loss"))
    # The killed fit had a process of its own; the resume runs here, through the CLI's entry
    # point (a process more would add its imports only).
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["fit", *overrides, "trainer.max_steps=9", "ckpt_path=last"]) == 0
    # Lightning warns of a checkpoint directory in use; resuming from it, that is no news.
    assert not [w for w in caught if "exists and is not empty" in str(w.message)]
    client = _client(tmp_path)
    runs = client.search_runs([client.get_experiment_by_name("wakeml").experiment_id])
    assert [r.info.run_id for r in runs] == [run_id]  # the same run, no new one
    steps = sorted({m.step for m in client.get_metric_history(run_id, "train/loss")})
    assert steps[-1] >= 8 > before  # the step count continued past the kill
    assert client.get_run(run_id).info.status == "FINISHED"


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_fit_stopped_by_a_signal_saves_a_checkpoint_ends_killed_and_continues(
    tmp_path, monkeypatch, signum, status
):
    overrides = [
        "experiment=smoke",
        *QUICK,
        "trainer.val_check_interval=100",  # no validation before the signal: no checkpoint but the one it writes
        "trainer.log_every_n_steps=1",
        "checkpoint.every_minutes=null",
        "trainer.enable_progress_bar=false",
        "test=false",
    ]
    command = [sys.executable, "-m", "wakeml", "fit", *overrides, "trainer.max_steps=200"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen(
        command,
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        # A background job (CI, nohup) starts with SIGINT ignored, which the child would inherit.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    lines = []
    assert process.stdout is not None
    for line in process.stdout:  # the projection is printed once training steps are timed
        lines.append(line)
        if "projected wall time" in line:
            break
    process.send_signal(signum)
    lines += process.stdout.readlines()
    assert process.wait(timeout=120) == status, "".join(lines)[-3000:]
    folder = tmp_path / "outputs" / "smoke"
    last = folder / "checkpoints" / "last.ckpt"
    assert last.is_file() and not (folder / "checkpoints" / "best.ckpt").exists()
    stopped_at = int(torch.load(last, map_location="cpu", weights_only=False)["global_step"])
    assert 1 <= stopped_at < 200 and "ckpt_path=last" in "".join(lines)
    run_id = (folder / RUN_ID_FILE).read_text()
    client = _client(tmp_path)
    assert client.get_run(run_id).info.status == "KILLED"
    monkeypatch.chdir(tmp_path)  # the continuation here, as in the test above
    assert main(["fit", *overrides, f"trainer.max_steps={stopped_at + 2}", "ckpt_path=last"]) == 0
    runs = client.search_runs([client.get_experiment_by_name("wakeml").experiment_id])
    assert [r.info.run_id for r in runs] == [run_id] and client.get_run(run_id).info.status == "FINISHED"
    steps = sorted({m.step for m in client.get_metric_history(run_id, "train/loss")})
    assert steps[-1] == stopped_at + 1  # two more steps, counted on from the checkpoint


EXPERIMENTS = sorted(path.stem for path in (config_dir() / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_runs_one_step(tmp_path, monkeypatch, experiment):
    monkeypatch.chdir(tmp_path)
    if compose_config("fit", [f"experiment={experiment}"]).data.source == "stored":
        # Its data are an export: a small one where the experiment looks for it.
        root = compose_config("fit", [f"experiment={experiment}"]).data.root
        assert main(["export", *QUICK, "export.limit=48", "export.batch_size=16", f"out={root}"]) == 0
    overrides = [
        f"experiment={experiment}",
        *QUICK,
        "data.batch_size=2",
        "data.limit=48",
        "trainer.max_steps=1",
        "trainer.max_epochs=1",
        "trainer.val_check_interval=1",
        "trainer.limit_val_batches=1",
        "trainer.limit_test_batches=1",
        "trainer.enable_progress_bar=false",
        "data.test_variants=[noisy]",
    ]
    assert main(["fit", *overrides]) == 0
    assert (tmp_path / "mlflow.db").exists()


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("model.learning_rat=0.1", "Could not override 'model.learning_rat'"),
        ("data.variant=clean", "data.variant = 'clean' is not one of"),
        ("data.test_variants=[clean]", "data.test_variants = 'clean' is not one of"),
        (
            "data=stream data.stream.mode=spiral",
            "data.stream.mode = 'spiral' is not one of: grid, continuous",
        ),
        (
            "data=stream data.stream.wind_speed=[6.0,3.0]",
            "data.stream.wind_speed = [6.0, 3.0] must be two values low <= high",
        ),
        (
            "data=stream data.stream.incidence=[10.0,45.0]",
            "data.stream.incidence = 10.0 deg is outside its valid range",
        ),
        ("model.net=resnet", "model.net = 'resnet' is not one of: alexnet_seed, alexnet, compact"),
        ("sim.fidelity=best", "sim.fidelity = 'best' is not one of"),
        ("experiment=huge", "Could not find 'experiment/huge'"),
    ],
)
def test_a_wrong_key_or_value_fails_before_any_simulation(override, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["fit", *override.split()]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "mlflow.db").exists() and not (tmp_path / "outputs").exists()


def test_experiments_set_the_seeds_protocol():
    for experiment, (lr, momentum, l2) in {
        "noise_free": (2.1245e-3, 0.89919, 5.4902e-4),
        "noisy": (1.0122e-3, 0.97300, 2.0062e-10),
        "denoised": (2.5684e-3, 0.93352, 7.8834e-5),
    }.items():
        cfg, data, model = prepare([f"experiment={experiment}"])
        assert (model.hparams.learning_rate, model.hparams.momentum, model.hparams.weight_decay) == (
            lr,
            momentum,
            l2,
        )
        assert data.config.batch_size == 256 and data.config.variant == experiment
        assert cfg["trainer"]["max_epochs"] == 50 and cfg["trainer"]["val_check_interval"] == 108


def test_evaluate_writes_table_3_figures_and_an_mlflow_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = [
        "data.ships=[hsc_ii,tanker_i]",
        "data.incidences=[20.0]",
        "data.wind_speeds=[3.0]",
        "data.batch_size=4",
    ]
    fit = [
        "experiment=smoke",
        *QUICK,
        *data,
        "trainer.max_steps=2",
        "trainer.val_check_interval=1",
        "trainer.enable_progress_bar=false",
        "test=false",
    ]
    assert main(["fit", *fit]) == 0
    run_id = (tmp_path / "outputs" / "smoke" / RUN_ID_FILE).read_text()
    checkpoint = tmp_path / "outputs" / "smoke" / "checkpoints" / "best.ckpt"
    networks = [f"evaluate.networks.noise_free={checkpoint}", f"evaluate.networks.denoised={run_id}"]
    assert main(["evaluate", *QUICK, *data, *networks, "evaluate.limit_batches=1"]) == 0
    table = (tmp_path / "evaluation" / "table3.md").read_text()
    assert "| I-Net | synthwake |" in table and "| I_d-Net | synthwake |" in table and "test I_n" in table
    rows = (tmp_path / "evaluation" / "table3.csv").read_text().splitlines()
    header = "network,data,split,variant,accuracy,seed_accuracy,speed_mae,heading_mae_deg"
    assert rows[0] == header and len(rows) == 1 + 2 * 2 * 3
    assert "noise_free,synthwake,test,noise_free," in "\n".join(rows)
    assert any(r.endswith(",0.9616,,") for r in rows)  # no speed or heading heads: empty
    assert "Distance from the seed" in table and "| I_d-Net | seed | - | " in table
    assert (tmp_path / "evaluation" / "curves.png").is_file()
    client = _client(tmp_path)
    (evaluation,) = client.search_runs(
        [client.get_experiment_by_name("wakeml").experiment_id], "attributes.run_name = 'evaluate'"
    )
    assert "test/acc/noisy/denoised" in evaluation.data.metrics
    artifacts = {a.path for a in client.list_artifacts(evaluation.info.run_id)}
    assert {
        "table3.md",
        "table3.csv",
        "confusion_denoised_on_noisy.png",
        "sample_grid.png",
        "curves.png",
    } <= artifacts


def test_evaluate_needs_a_network(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["evaluate"]) == 2
    assert "evaluate.networks: give at least one run id or checkpoint" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("evaluate.limit_batches=0", "evaluate.limit_batches = 0 is outside its valid range [1, 1e+12]"),
        ("evaluate.splits=[dev]", "evaluate.splits = 'dev' is not one of: train, val, test"),
        ("evaluate.variants=[clean]", "evaluate.variants = 'clean' is not one of"),
    ],
)
def test_bad_evaluate_settings_fail_before_any_network_loads(
    override, message, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    assert main(["evaluate", "evaluate.networks.denoised=no_such_run", override]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "evaluation").exists() and not (tmp_path / "mlflow.db").exists()


@pytest.mark.slow
def test_a_ddp_fit_on_two_cpu_processes_makes_one_run(tmp_path):
    overrides = [
        "experiment=smoke",
        *QUICK,
        "trainer=ddp",
        "trainer.accelerator=cpu",
        "data.batch_size=4",
        "trainer.max_steps=4",
        "trainer.val_check_interval=2",
        "trainer.limit_val_batches=2",
        "trainer.limit_test_batches=2",
        "trainer.log_every_n_steps=1",
        "trainer.enable_progress_bar=false",
    ]
    result = _fit(tmp_path, *overrides)
    assert result.returncode == 0, result.stderr[-3000:]
    client = _client(tmp_path)
    (run,) = client.search_runs([client.get_experiment_by_name("wakeml").experiment_id])
    assert run.info.status == "FINISHED" and run.data.params["trainer.strategy"] == "ddp"
    assert run.data.params["trainer.devices"] == "2"
    assert max(m.step for m in client.get_metric_history(run.info.run_id, "train/loss")) == 3
    assert {"val/acc", "test/acc/denoised", "test/acc/noisy"} <= set(run.data.metrics)
    assert "confusion_noisy.png" in {a.path for a in client.list_artifacts(run.info.run_id)}
