"""The study loop of ``python -m wakeml tune``: Bayesian search for a fit's hyperparameters with Optuna.

Every trial is a fit composed from ``fit.yaml`` through Hydra's Compose API, with the
command's own overrides plus the trial's values, so ``tune experiment=denoised``
searches the run that ``fit experiment=denoised`` makes. The study lives in a
database: rerunning the command continues it up to ``tune.n_trials`` in all, and
several processes (or machines, on one RDB URL) share it. In MLflow the study is a
parent run and each trial a child run under it. The best values are written to
``<out_dir>/<study>/best_params.yaml``, which ``fit best_params=...`` takes.
"""

import os
import socket
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import optuna
import yaml
from mlflow.entities import Param
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from wakeml.config import compose_config
from wakeml.errors import ParameterError
from wakeml.io import atomic_write
from wakeml.training.fit import fit, prepare
from wakeml.training.tracking import LoggerConfig, experiment_id, flatten
from wakeml.training.tuning import (
    Dimension,
    StepPruning,
    TuneConfig,
    counted_trials,
    experimental_heartbeat,
    has_complete_trial,
    is_surplus,
    make_pruner,
    make_sampler,
    open_study,
    store_creation_lock,
    suggest,
)

OWN_KEYS = ("name", "out_dir", "test", "ckpt_path", "keep_checkpoints")
"""Fit keys that the study sets for each trial, so they are not passed on from the command line."""


class SurplusTrial(Exception):
    """A trial asked for at the same moment as another process's last one; it is not run."""


@dataclass(frozen=True)
class StudyResult:
    """Where a study stands when this process stops.

    Attributes:
        study_name: the Optuna study.
        finished: its complete and pruned trials.
        n_trials: the total asked for.
        best_params: the ``best_params.yaml`` path (written once a trial is complete).
        run_id: the study's MLflow run.
        tracking_uri: the MLflow store.
    """

    study_name: str
    finished: int
    n_trials: int
    best_params: Path
    run_id: str
    tracking_uri: str


def fit_overrides(overrides: list[str]) -> list[str]:
    """The overrides that go on to each trial's fit: not ``tune.*`` and not the study's own keys."""
    kept = []
    for override in overrides:
        key = override.lstrip("+~").split("=", 1)[0]
        if key == "tune" or key.startswith("tune.") or key in OWN_KEYS:
            continue
        kept.append(override)
    return kept


def check_space(dimensions: Sequence[Dimension], overrides: list[str]) -> None:
    """Every searched key must be a key of the fit config."""
    cfg = compose_config("fit", overrides)
    missing = object()
    for d in dimensions:
        if OmegaConf.select(cfg, d.key, default=missing) is missing:
            raise ParameterError(f"tune.space.{d.name}.key = {d.key!r} is not a fit config key")


def parent_run(study: optuna.Study, client: MlflowClient, experiment: str, settings: TuneConfig) -> str:
    """The study's MLflow run (created once, its id kept in the study)."""
    run_id = study.user_attrs.get("mlflow_run_id")
    if run_id is not None:
        client.update_run(run_id, status="RUNNING")
        return run_id
    run = client.create_run(
        experiment_id(client, experiment),
        run_name=study.study_name,
        tags={"wakeml.kind": "tune", "optuna.study": study.study_name},
    )
    params = flatten({"tune": settings.to_dict()})
    client.log_batch(run.info.run_id, params=[Param(k, str(v)) for k, v in params.items()])
    study.set_user_attr("mlflow_run_id", run.info.run_id)
    return run.info.run_id


def best_params(study: optuna.Study, dimensions: Sequence[Dimension]) -> dict[str, float] | None:
    """The best complete trial's values as ``{fit config key: value}``, or None before any."""
    if not has_complete_trial(study):
        return None
    return {d.key: float(study.best_trial.params[d.name]) for d in dimensions}


def run_study(
    settings: TuneConfig, overrides: list[str], fit_name: str, out_dir: Path, logger: LoggerConfig
) -> StudyResult:
    """Run (or continue) the study up to ``settings.n_trials`` trials in all.

    Args:
        settings: the ``tune`` section.
        overrides: the command's overrides; each trial's fit takes those of ``fit_overrides``.
        fit_name: the fit's ``name`` (the default study name is ``<fit_name>_tune``).
        out_dir: the fit's ``out_dir``; the study's trials and ``best_params.yaml`` go under
            ``out_dir/<study name>``.
        logger: the MLflow store and experiment.
    """
    n_trials = settings.n_trials
    passed_on = fit_overrides(overrides)
    _, _, model = prepare(passed_on)  # every fit setting is checked before any trial simulates
    if "class" not in model.heads:
        raise ParameterError(
            f"model.heads = {list(model.heads)}: a study maximises val/acc, which needs the class head; "
            "add class to model.heads"
        )
    dimensions = settings.space
    check_space(dimensions, passed_on)
    study_name = settings.study_name_for(fit_name)
    storage = settings.storage_uri
    tracking = logger.uri
    with store_creation_lock(storage, tracking):  # one parent run, one schema, however many start
        client = MlflowClient(tracking_uri=tracking)
        client.search_experiments(max_results=1)  # creates the store's tables now, under the lock
        study = open_study(
            study_name,
            storage,
            make_sampler(settings.sampler, settings.seed, settings.worker),
            make_pruner(settings.pruner),
            int(settings.heartbeat_s),
        )
        parent = parent_run(study, client, logger.experiment_name, settings)
    out = out_dir / study_name

    ran: list[int] = []

    def objective(trial: optuna.Trial) -> float:
        ran.append(trial.number)
        trial.set_user_attr("process", f"{socket.gethostname()}:{os.getpid()}")
        if is_surplus(study, trial, n_trials):
            raise SurplusTrial
        values = suggest(trial, dimensions)
        trial_overrides = [
            *passed_on,
            *(f"{key}={value!r}" for key, value in values.items()),
            f"name=trial_{trial.number:03d}",
            f"out_dir={out}",
            f"test={bool(settings.test_trials)}",
            f"keep_checkpoints={bool(settings.keep_checkpoints)}",
        ]
        pruning = StepPruning(trial)
        tags = {
            "mlflow.parentRunId": parent,
            "optuna.study": study_name,
            "optuna.trial": str(trial.number),
        }
        result = fit(prepare(trial_overrides), callbacks=[pruning], tags=tags)
        trial.set_user_attr("mlflow_run_id", result.run_id)
        client.log_metric(parent, "trial/global_step", result.global_step, step=trial.number)
        if pruning.pruned_at is not None:
            client.set_tag(result.run_id, "optuna.state", "PRUNED")
            raise optuna.TrialPruned(f"pruned at step {pruning.pruned_at}")
        if result.best_val_acc is None:
            raise ParameterError(
                "a trial never validated: set trainer.val_check_interval <= trainer.max_steps"
            )
        client.set_tag(result.run_id, "optuna.state", "COMPLETE")
        return result.best_val_acc

    with experimental_heartbeat():
        optuna.storages.fail_stale_trials(study)  # a killed process's trials go back in the queue
    while counted_trials(study) < n_trials:
        study.optimize(objective, n_trials=1, catch=(SurplusTrial,))
        last = next(t for t in study.get_trials(deepcopy=False) if t.number == ran[-1])
        if last.state == optuna.trial.TrialState.FAIL:
            break  # a surplus trial: the study is full
        report(study, last, client, parent, n_trials)
        write_best(study, dimensions, out, client, parent)
    trials = study.get_trials(deepcopy=False)
    done = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    finished = [t for t in trials if t.state in done]
    if all(t.state != optuna.trial.TrialState.RUNNING for t in trials):
        client.set_terminated(parent, "FINISHED")
    return StudyResult(
        study_name=study_name,
        finished=len(finished),
        n_trials=n_trials,
        best_params=out / "best_params.yaml",
        run_id=parent,
        tracking_uri=tracking,
    )


def report(
    study: optuna.Study, trial: optuna.trial.FrozenTrial, client: MlflowClient, parent: str, n_trials: int
) -> None:
    """One line and the parent run's metrics for a finished trial."""
    value = trial.value if trial.value is not None else float("nan")
    client.log_metric(parent, "trial/val_acc", value, step=trial.number)
    best = None
    if has_complete_trial(study):
        best = study.best_trial
        client.log_metric(parent, "best/val_acc", float(best.value), step=trial.number)
    best_text = f"best {best.value:.4f} (trial {best.number})" if best else "no complete trial yet"
    print(
        f"trial {trial.number} {trial.state.name.lower()}: val/acc {value:.4f}; {best_text}; "
        f"{counted_trials(study)}/{n_trials}"
    )


def write_best(
    study: optuna.Study, dimensions: Sequence[Dimension], out: Path, client: MlflowClient, parent: str
) -> None:
    """``best_params.yaml`` for ``fit best_params=...``, also logged to the study's run."""
    values = best_params(study, dimensions)
    if values is None:
        return
    out.mkdir(parents=True, exist_ok=True)
    path = out / "best_params.yaml"
    text = f"# study {study.study_name}, trial {study.best_trial.number}: val/acc {study.best_value:.4f}\n"
    text += yaml.safe_dump(values, sort_keys=False)
    atomic_write(path, lambda f: f.write(text.encode()))
    client.log_artifact(parent, str(path))
    for key, value in values.items():
        set_shared_tag(client, parent, f"best.{key}", f"{value:.6g}")


TAG_ATTEMPTS = 3
"""Tries of a tag that other processes of the study may be writing at once (``set_shared_tag``)."""


def set_shared_tag(client: MlflowClient, run_id: str, key: str, value: str) -> None:
    """``client.set_tag`` on a run that the study's other processes share: MLflow's SQL store looks
    a tag up, then inserts it, so two processes that write one new tag at once may both insert,
    and the second fails on the table's unique key. The tag exists by then, so a second try
    updates it (the last writer's value stands, as it would have in turn)."""
    for attempt in range(TAG_ATTEMPTS):
        try:
            client.set_tag(run_id, key, value)
            return
        except MlflowException as error:
            if "UNIQUE constraint" not in str(error) or attempt == TAG_ATTEMPTS - 1:
                raise
