"""``python -m wakeml tune``: the study, its MLflow runs, resume to a total, shared workers."""

import os
import subprocess
import sys
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import optuna
import pytest
import yaml
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient
from optuna.storages import RetryHeartbeatStaleTrialCallback
from optuna.trial import TrialState

from wakeml.cli import main
from wakeml.config import compose_config, to_container
from wakeml.errors import ParameterError
from wakeml.training.fit import prepare
from wakeml.training.study import TAG_ATTEMPTS, fit_overrides, set_shared_tag
from wakeml.training.tracking import RUN_ID_FILE
from wakeml.training.tuning import (
    StepPruning,
    TuneConfig,
    experimental_heartbeat,
    is_surplus,
    make_sampler,
    open_study,
    search_space,
)

QUICK = ["sim.scene_size_m=480", "sim.grid_size=160", "sim.output_size=113"]
TINY = [
    "experiment=smoke",
    *QUICK,
    "data.batch_size=4",
    "trainer.max_steps=2",
    "trainer.val_check_interval=1",
    "trainer.limit_val_batches=1",
    "trainer.enable_progress_bar=false",
]


def _start(cwd: Path, *args: str) -> subprocess.Popen:
    """``python -m wakeml *args`` started in its own process, its output piped."""
    command = [sys.executable, "-m", "wakeml", *args]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def _study(cwd: Path, name: str) -> optuna.Study:
    return optuna.load_study(study_name=name, storage=f"sqlite:///{cwd.resolve() / 'optuna.db'}")


def _children(client: MlflowClient, parent: str) -> list:
    experiment = client.get_experiment_by_name("wakeml").experiment_id
    return client.search_runs([experiment], f"tags.mlflow.parentRunId = '{parent}'")


@pytest.mark.slow
def test_fit_tune_resume_to_three_trials_then_evaluate(tmp_path, monkeypatch):
    # In this process, through the CLI's own entry point: a new process would add only its
    # imports (some 14 s each); the study is resumed from its database either way.
    monkeypatch.chdir(tmp_path)
    assert main(["fit", *TINY, "test=false"]) == 0
    assert main(["tune", *TINY, "tune.n_trials=2"]) == 0
    study = _study(tmp_path, "smoke_tune")
    assert len(study.trials) == 2
    assert main(["tune", *TINY, "tune.n_trials=3"]) == 0
    study = _study(tmp_path, "smoke_tune")
    assert [t.number for t in study.trials] == [0, 1, 2]  # exactly one more
    assert all(t.state.is_finished() and t.state.name != "FAIL" for t in study.trials)

    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path.resolve() / 'mlflow.db'}")
    parent = study.user_attrs["mlflow_run_id"]
    run = client.get_run(parent)
    assert run.info.run_name == "smoke_tune" and run.info.status == "FINISHED"
    assert run.data.params["tune.space.learning_rate.low"] == "1e-05"
    assert [m.step for m in client.get_metric_history(parent, "trial/val_acc")] == [0, 1, 2]
    children = _children(client, parent)
    assert sorted(c.info.run_name for c in children) == ["trial_000", "trial_001", "trial_002"]
    assert all("val/acc" in c.data.metrics for c in children)
    assert {t.user_attrs["mlflow_run_id"] for t in study.trials} == {c.info.run_id for c in children}
    assert "best_params.yaml" in {a.path for a in client.list_artifacts(parent)}

    best = tmp_path / "outputs" / "smoke_tune" / "best_params.yaml"
    values = yaml.safe_load(best.read_text())
    assert values["model.learning_rate"] == pytest.approx(study.best_params["learning_rate"])
    _, _, model = prepare(["experiment=smoke", f"best_params={best}"])
    assert model.hparams.momentum == pytest.approx(study.best_params["momentum"])
    assert model.hparams.weight_decay == pytest.approx(study.best_params["l2"])
    assert not (tmp_path / "outputs" / "smoke_tune" / "trial_000" / "checkpoints").exists()

    run_id = (tmp_path / "outputs" / "smoke" / RUN_ID_FILE).read_text()
    evaluate = ["evaluate", *QUICK, "data.batch_size=4", f"evaluate.networks.denoised={run_id}"]
    assert main([*evaluate, "evaluate.limit_batches=1"]) == 0
    assert "| I_d-Net |" in (tmp_path / "evaluation" / "table3.md").read_text()


@pytest.mark.slow
def test_two_processes_share_one_study_without_duplicates(tmp_path):
    shared = [*TINY, "tune.n_trials=4", "tune.study_name=shared", "tune.sampler=tpe"]
    workers = [_start(tmp_path, "tune", *shared, f"tune.worker={w}") for w in (0, 1)]
    for worker in workers:
        output, _ = worker.communicate(timeout=600)
        assert worker.returncode == 0, output[-3000:]
    trials = _study(tmp_path, "shared").trials
    finished = [t for t in trials if t.state.name in ("COMPLETE", "PRUNED")]
    assert len(finished) == 4 and all(t.state.name != "RUNNING" for t in trials)
    assert len({tuple(sorted(t.params.items())) for t in finished}) == 4  # no values drawn twice
    assert len({t.user_attrs["process"] for t in finished}) == 2  # both processes ran trials


def test_tune_overrides_pass_on_to_each_fit_but_not_the_studys_own():
    given = [
        "experiment=smoke",
        "tune.n_trials=3",
        "name=x",
        "+tune.extra=1",
        "model.momentum=0.5",
        "test=true",
    ]
    assert fit_overrides(given) == ["experiment=smoke", "model.momentum=0.5"]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("tune.sampler=grid", "tune.sampler = 'grid' is not one of"),
        ("tune.n_trials=0", "tune.n_trials = 0 must be >= 1"),
        ("tune.space.l2.low=0", "tune.space.l2: low = 0"),
        ("tune.space.l2.key=model.l2", "tune.space.l2.key = 'model.l2' is not a fit config key"),
        ("tune.space.l2.high=big", "tune.space.l2.high = 'big' is not a number"),
        ("tune.heartbeat_s=0", "tune.heartbeat_s = 0 s is outside its valid range [1, 86400] s"),
        ("tune.pruner.n_startup_trials=-1", "tune.pruner.n_startup_trials = -1 is outside its valid range"),
        ("+tune.pruner.patience=3", "unknown key(s) ['tune.pruner.patience']"),
        ("model.learning_rat=0.1", "Could not override 'model.learning_rat'"),
        ("model.heads=[speed,heading]", "a study maximises val/acc, which needs the class head"),
    ],
)
def test_a_bad_tune_setting_fails_before_any_trial(override, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["tune", "experiment=smoke", override]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "outputs").exists()


def test_the_tune_settings_are_the_configs_and_log_as_its_keys():
    raw = to_container(compose_config("tune"))["tune"]
    settings = TuneConfig.from_mapping(raw)
    assert settings == TuneConfig()  # the code's defaults are table2.yaml's
    assert settings.to_dict() == raw  # so the study's MLflow params keep their names and values
    assert settings.study_name_for("smoke") == "smoke_tune"
    assert TuneConfig(study_name="s").study_name_for("smoke") == "s"


def test_the_search_space_is_table_2s():
    space = {d.key: d for d in search_space(to_container(compose_config("tune"))["tune"]["space"])}
    assert (space["model.learning_rate"].low, space["model.learning_rate"].high) == (1e-5, 0.5)
    assert (space["model.momentum"].low, space["model.momentum"].high) == (0.1, 0.98)
    assert (space["model.weight_decay"].low, space["model.weight_decay"].high) == (1e-10, 1e-2)
    assert space["model.learning_rate"].log and space["model.weight_decay"].log
    assert not space["model.momentum"].log


def test_pruning_reports_by_global_step_and_stops_the_fit():
    study = optuna.create_study(direction="maximize", pruner=optuna.pruners.ThresholdPruner(lower=0.5))
    trial = study.ask()
    pruning = StepPruning(trial)
    trainer = SimpleNamespace(
        sanity_checking=False, callback_metrics={"val/acc": 0.7}, global_step=108, should_stop=False
    )
    pruning.on_validation_end(trainer, None)
    assert trial.storage.get_trial(trial._trial_id).intermediate_values == {108: 0.7}
    assert not trainer.should_stop and pruning.pruned_at is None
    trainer.global_step, trainer.callback_metrics = 216, {"val/acc": 0.3}
    pruning.on_validation_end(trainer, None)
    assert trainer.should_stop and pruning.pruned_at == 216
    trainer.sanity_checking, trainer.global_step = True, 0  # the sanity check reports nothing
    pruning.on_validation_end(trainer, None)
    assert 0 not in trial.storage.get_trial(trial._trial_id).intermediate_values


def test_workers_draw_different_values_and_one_worker_repeats_itself():
    def first_draws(worker: int) -> list[float]:
        study = optuna.create_study(sampler=make_sampler("tpe", 0, worker))
        return [study.ask().suggest_float("x", 0.0, 1.0) for _ in range(3)]

    assert first_draws(0) == first_draws(0)
    assert first_draws(0) != first_draws(1)


def test_a_trial_past_the_total_is_surplus():
    study = optuna.create_study()
    trials = [study.ask() for _ in range(3)]
    assert not is_surplus(study, trials[1], 2) and is_surplus(study, trials[2], 2)


def test_best_params_must_name_fit_keys(tmp_path):
    path = tmp_path / "best.yaml"
    path.write_text("model.learning_rat: 0.1\n")
    with pytest.raises(ParameterError, match=r"'model.learning_rat' in .* is not a fit config key"):
        prepare([f"best_params={path}"])
    with pytest.raises(ParameterError, match="no such file"):
        prepare([f"best_params={tmp_path / 'none.yaml'}"])


@pytest.mark.filterwarnings("error::FutureWarning")  # as Optuna's deprecated callback keyword warns
def test_the_trial_of_a_killed_process_goes_back_in_the_queue_with_its_values(tmp_path):
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        study = open_study("s", url, optuna.samplers.RandomSampler(seed=0), optuna.pruners.NopPruner(), 1)
    # The heartbeat is Optuna's experimental API, used on purpose: no warning at every study.
    assert not [w for w in caught if issubclass(w.category, optuna.exceptions.ExperimentalWarning)]
    trial = study.ask()
    value = trial.suggest_float("learning_rate", 1e-5, 0.5, log=True)
    study._storage.record_heartbeat(trial._trial_id)  # then its process dies: no more beats
    time.sleep(3.5)  # past the grace period of two heartbeats, counted in whole seconds
    with experimental_heartbeat():
        optuna.storages.fail_stale_trials(study)
        first, retry = study.get_trials(deepcopy=False)
        assert first.state == TrialState.FAIL and retry.state == TrialState.WAITING
        assert retry.params == {"learning_rate": value}
        assert RetryHeartbeatStaleTrialCallback.retried_trial_number(retry) == first.number


class _RacingClient:
    """Stands for an MLflow client whose first writes of a tag lose a race to another process."""

    def __init__(self, failures: int, message: str = "UNIQUE constraint failed: tags.key, tags.run_uuid"):
        self.failures, self.message, self.tags = failures, message, {}

    def set_tag(self, run_id, key, value):
        if self.failures:
            self.failures -= 1
            raise MlflowException(self.message)
        self.tags[(run_id, key)] = value


def test_a_tag_that_another_process_inserted_first_is_written_again():
    client = _RacingClient(failures=1)
    set_shared_tag(client, "run", "best.lr", "0.01")
    assert client.tags == {("run", "best.lr"): "0.01"}


def test_a_tag_that_keeps_failing_or_fails_otherwise_raises():
    with pytest.raises(MlflowException, match="UNIQUE"):
        set_shared_tag(_RacingClient(failures=TAG_ATTEMPTS), "run", "best.lr", "0.01")
    with pytest.raises(MlflowException, match="disk I/O error"):
        set_shared_tag(_RacingClient(failures=1, message="disk I/O error"), "run", "best.lr", "0.01")
