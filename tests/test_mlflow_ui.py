"""The MLflow UI, for real: served on loopback over the store ``fit`` wrote, read by headless Chromium."""

import html
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from wakeml.cli import main

BROWSER = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
SCREENSHOTS = Path(
    os.environ.get("WAKEML_UI_SCREENSHOTS", Path(__file__).resolve().parents[1] / ".ci-artifacts")
)
"""Where the check leaves its screenshots (CI keeps the folder as an artifact)."""

FIT = [
    "experiment=smoke",
    "sim.scene_size_m=480",
    "sim.grid_size=160",
    "sim.output_size=113",
    "data.batch_size=4",
    "trainer.max_steps=3",
    "trainer.val_check_interval=3",
    "trainer.limit_val_batches=1",
    "trainer.log_every_n_steps=1",
    "trainer.enable_progress_bar=false",
    "test=false",
]
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",  # CI runs as root, where Chromium's sandbox cannot start
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-background-networking",
    "--disable-extensions",
    "--no-first-run",
    "--virtual-time-budget=20000",  # let the page's scripts fetch and draw the runs
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_healthy(url: str, server: subprocess.Popen, timeout_s: float = 120.0) -> None:
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if server.poll() is not None:
            raise RuntimeError(f"mlflow ui exited with {server.returncode}")
        try:
            with urllib.request.urlopen(f"{url}/health", timeout=2) as response:
                if response.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"mlflow ui did not answer at {url} in {timeout_s} s")


def _browse(url: str, profile: Path, *extra: str) -> str:
    command = [BROWSER, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *extra, url]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def _visible_text(dom: str) -> str:
    dom = re.sub(r"<(script|style)\b.*?</\1>", " ", dom, flags=re.S)
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", dom)).split())


def _compare_address(url: str, experiment: str, runs: list[str], metric: str) -> str:
    """The UI's chart of ``metric`` against step for ``runs`` (what *Compare* leads to)."""
    ids = urllib.parse.quote(json.dumps(runs))
    return (
        f"{url}/#/metric?runs={ids}&metric={urllib.parse.quote(json.dumps(metric))}"
        f"&experiments={urllib.parse.quote(json.dumps([experiment]))}&plot_metric_keys="
        f"{urllib.parse.quote(json.dumps([metric]))}&x_axis=step&workflowType=machine_learning"
    )


@pytest.mark.slow
@pytest.mark.skipif(BROWSER is None, reason="no Chromium: .ci/run installs Debian's chromium package")
def test_the_mlflow_ui_opens_on_the_fit_runs_and_compares_them(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("run_a", "run_b"):  # through the CLI's entry point, in this process
        assert main(["fit", *FIT, f"name={name}", f"seed={len(name) + ord(name[-1])}"]) == 0
    store = f"sqlite:///{tmp_path.resolve() / 'mlflow.db'}"
    client = MlflowClient(tracking_uri=store)
    experiment = client.get_experiment_by_name("wakeml")
    assert experiment.tags.get("mlflow.experimentKind") == "custom_model_development"
    runs = client.search_runs([experiment.experiment_id], order_by=["attributes.start_time ASC"])
    assert [r.info.run_name for r in runs] == ["run_a", "run_b"]
    run = runs[0]

    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    mlflow = Path(sys.executable).with_name("mlflow")
    # One worker: the default four each import the server, which took 25 s to answer on two cores.
    ui = [str(mlflow), "ui", "--backend-store-uri", store, "--host", "127.0.0.1", "--port", str(port)]
    server = subprocess.Popen(
        [*ui, "--workers", "1"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        _wait_healthy(url, server)
        # The addresses the README gives: MLflow 3.18 opens in its GenAI mode unless told the workflow.
        mode = "workflowType=machine_learning"
        first_page = f"{url}/#/experiments/{experiment.experiment_id}?{mode}"
        runs_page = f"{url}/#/experiments/{experiment.experiment_id}/runs?{mode}"
        run_page = f"{url}/#/experiments/{experiment.experiment_id}/runs/{run.info.run_id}?{mode}"
        compare_page = _compare_address(
            url, experiment.experiment_id, [r.info.run_id for r in runs], "val/acc"
        )
        opened = _visible_text(_browse(first_page, tmp_path / "profile", "--dump-dom"))
        assert "run_a" in opened and "run_b" in opened, opened[:2000]
        assert "first trace" not in opened, opened[:2000]  # not the GenAI onboarding page
        listed = _visible_text(_browse(runs_page, tmp_path / "profile", "--dump-dom"))
        assert "run_a" in listed and "2 matching runs" in listed, listed[:2000]
        shown = _visible_text(_browse(run_page, tmp_path / "profile", "--dump-dom"))
        for metric in ("train/loss", "train/acc", "val/loss", "val/acc"):
            assert metric in shown, (metric, shown[:2000])
        compared = _browse(compare_page, tmp_path / "profile", "--dump-dom")
        text = _visible_text(compared)
        assert "val/acc" in text and "run_a" in text and "run_b" in text, text[:2000]
        assert "<svg" in compared or "<canvas" in compared  # the chart is drawn
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        pages = {
            "mlflow_ui_experiment.png": first_page,
            "mlflow_ui_runs.png": runs_page,
            "mlflow_ui_run.png": run_page,
            "mlflow_ui_compare.png": compare_page,
        }
        for name, page in pages.items():
            shot = SCREENSHOTS / name
            _browse(page, tmp_path / "profile", f"--screenshot={shot}", "--window-size=1400,1000")
            assert shot.stat().st_size > 10_000
    finally:
        os.killpg(server.pid, 15)
        server.wait(timeout=30)
