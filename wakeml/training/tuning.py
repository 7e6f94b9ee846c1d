"""The pieces of ``tune``: its settings and search space, the sampler, a pruner by global step, the
study's storage. ``wakeml.training.study`` runs the loop over them.

Optuna's own Lightning pruning callback reports per epoch, which a stream never
finishes; ``StepPruning`` reports at each validation's global step instead.
"""

import dataclasses
import fcntl
import math
import os
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import optuna
from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback
from optuna.trial import TrialState

from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.settings import field_names, reject_unknown

COUNTED = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
"""Trial states that count towards a study's total (failed ones are retried or redone)."""


@dataclass(frozen=True)
class Dimension:
    """One searched hyperparameter.

    Attributes:
        name: its name in the study (e.g. ``learning_rate``).
        key: the fit config key it sets (e.g. ``model.learning_rate``).
        low, high: its range, inclusive.
        log: search on a log scale.
    """

    name: str
    key: str
    low: float
    high: float
    log: bool = False

    def __post_init__(self) -> None:
        check_range(f"tune.space.{self.name}.low", self.low, -math.inf, math.inf)
        check_range(f"tune.space.{self.name}.high", self.high, -math.inf, math.inf)
        if not self.low < self.high or (self.log and self.low <= 0):
            raise ParameterError(
                f"tune.space.{self.name}: low = {self.low}, high = {self.high} need low < high"
                + (" and low > 0 on a log scale" if self.log else "")
            )


def search_space(space: dict[str, dict[str, Any]]) -> list[Dimension]:
    """``tune.space`` as Dimensions, checked."""
    dimensions = []
    for name, spec in space.items():
        try:
            dimensions.append(Dimension(name=name, **spec))
        except TypeError as error:
            raise ParameterError(f"tune.space.{name}: {error}") from None
    return dimensions


TABLE_2_SPACE: tuple[Dimension, ...] = (
    Dimension("learning_rate", "model.learning_rate", 1.0e-5, 0.5, log=True),
    Dimension("momentum", "model.momentum", 0.1, 0.98),
    Dimension("l2", "model.weight_decay", 1.0e-10, 1.0e-2, log=True),
)
"""The seed's search space (Table 2), as ``configs/tune/table2.yaml`` has it."""


@dataclass(frozen=True)
class PrunerConfig:
    """``tune.pruner``: median pruning on ``val/acc``, reported at each validation's global step.

    Attributes:
        enabled: prune at all.
        n_startup_trials: trials that always run to the end.
        n_warmup_steps: steps before a trial can be pruned.
    """

    enabled: bool = True
    n_startup_trials: int = 5
    n_warmup_steps: int = 0

    def __post_init__(self) -> None:
        check_range("tune.pruner.n_startup_trials", self.n_startup_trials, 0, 1_000_000)
        check_range("tune.pruner.n_warmup_steps", self.n_warmup_steps, 0, 1e12)


@dataclass(frozen=True)
class TuneConfig:
    """The ``tune`` section (``configs/tune/table2.yaml``); ``from_mapping`` reads it.

    Attributes:
        n_trials: the study's total; a rerun with more adds only the difference.
        sampler: ``gp`` (Gaussian process, as the seed) or ``tpe`` (for many workers).
        seed, worker: seed this process's sampler with (seed, worker); ``worker=None``: the process id.
        study_name: ``None``: ``<fit name>_tune``.
        storage: the study's SQLAlchemy URL; ``None``: ``default_storage_uri()``.
        space: the searched hyperparameters.
        pruner: the pruning.
        test_trials: also test each trial's best checkpoint (slower).
        keep_checkpoints: keep each trial's checkpoints (about 0.5 GB a trial) and log its best.
        heartbeat_s: a trial silent this long (its process killed) is failed and retried [s].
    """

    n_trials: int = 30
    sampler: str = "gp"
    seed: int = 0
    worker: int | None = None
    study_name: str | None = None
    storage: str | None = None
    space: tuple[Dimension, ...] = TABLE_2_SPACE
    pruner: PrunerConfig = field(default_factory=PrunerConfig)
    test_trials: bool = False
    keep_checkpoints: bool = False
    heartbeat_s: int = 60

    def __post_init__(self) -> None:
        if isinstance(self.n_trials, int | float) and self.n_trials < 1:
            raise ParameterError(f"tune.n_trials = {self.n_trials} must be >= 1")
        check_range("tune.n_trials", self.n_trials, 1, 1_000_000)
        check_choice("tune.sampler", self.sampler, ["gp", "tpe"])
        check_range("tune.heartbeat_s", self.heartbeat_s, 1, 86_400, "s")

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "TuneConfig":
        """Build from a mapping of ``tune.*`` keys; unknown keys fail by name."""
        values = dict(values or {})
        reject_unknown("tune", values, field_names(cls))
        pruner = dict(values.pop("pruner", None) or {})
        reject_unknown("tune.pruner", pruner, field_names(PrunerConfig))
        if "space" in values:
            values["space"] = tuple(search_space(dict(values["space"] or {})))
        return cls(**values, pruner=PrunerConfig(**pruner))

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of every setting, keyed as the ``tune`` config section (for MLflow params)."""
        values = dataclasses.asdict(self)
        values["space"] = {
            d.name: {k: v for k, v in dataclasses.asdict(d).items() if k != "name"} for d in self.space
        }
        return values

    def study_name_for(self, fit_name: str) -> str:
        """The study's name: ``study_name``, else ``<fit_name>_tune``."""
        return self.study_name or f"{fit_name}_tune"

    @property
    def storage_uri(self) -> str:
        """The study's database: ``storage``, else ``default_storage_uri()`` now."""
        return self.storage or default_storage_uri()


def suggest(trial: optuna.Trial, dimensions: Sequence[Dimension]) -> dict[str, float]:
    """The trial's values, as ``{fit config key: value}``."""
    return {d.key: trial.suggest_float(d.name, d.low, d.high, log=d.log) for d in dimensions}


def make_sampler(name: str, seed: int, worker: int | None) -> optuna.samplers.BaseSampler:
    """A Gaussian-process (``gp``) or TPE (``tpe``) sampler.

    Processes that share a study must not draw the same start points, so each seeds
    its sampler with (seed, worker), the worker defaulting to the process id.
    """
    check_choice("tune.sampler", name, ["gp", "tpe"])
    worker = os.getpid() if worker is None else int(worker)
    process_seed = int(np.random.SeedSequence([int(seed), worker]).generate_state(1)[0])
    if name == "gp":
        return optuna.samplers.GPSampler(seed=process_seed)
    # constant_liar: running trials count as bad ones, so parallel workers spread out.
    return optuna.samplers.TPESampler(seed=process_seed, constant_liar=True)


def make_pruner(config: PrunerConfig) -> optuna.pruners.BasePruner:
    """Median pruning over validation accuracy reported by global step, or none."""
    if not config.enabled:
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(
        n_startup_trials=config.n_startup_trials, n_warmup_steps=config.n_warmup_steps
    )


def default_storage_uri() -> str:
    """``sqlite:///<absolute working directory>/optuna.db``."""
    return f"sqlite:///{Path.cwd().resolve() / 'optuna.db'}"


@contextmanager
def experimental_heartbeat() -> Iterator[None]:
    """Optuna's heartbeat API without its ExperimentalWarning at every study: experimental since
    Optuna 2.8, it is still the way a study resumes a killed process's trials, and the tests
    pin what this project uses of it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        yield


def open_study(
    name: str,
    url: str,
    sampler: optuna.samplers.BaseSampler,
    pruner: optuna.pruners.BasePruner,
    heartbeat_s: int,
) -> optuna.Study:
    """Create or load study ``name`` in the database at ``url``.

    A heartbeat marks the trials of a killed process as failed, and those are put back
    in the queue with their values, so an interrupted study resumes where it stopped.
    """
    with experimental_heartbeat():
        storage = RDBStorage(
            url,
            heartbeat_interval=heartbeat_s,
            grace_period=2 * heartbeat_s,
            heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=2),
        )
    return optuna.create_study(
        storage=storage,
        study_name=name,
        sampler=sampler,
        pruner=pruner,
        direction="maximize",
        load_if_exists=True,
    )


def counted_trials(study: optuna.Study) -> int:
    """Trials that count towards the study's total: finished, running or queued."""
    return len(study.get_trials(deepcopy=False, states=COUNTED))


def has_complete_trial(study: optuna.Study) -> bool:
    """Whether any trial has finished without being pruned (so ``best_trial`` exists)."""
    return any(t.state == TrialState.COMPLETE for t in study.get_trials(deepcopy=False))


def is_surplus(study: optuna.Study, trial: optuna.Trial, n_trials: int) -> bool:
    """Whether ``trial`` goes past the total because another process asked at the same moment."""
    earlier = [t for t in study.get_trials(deepcopy=False, states=COUNTED) if t.number < trial.number]
    return len(earlier) >= n_trials


class StepPruning(L.Callback):
    """Report ``monitor`` to an Optuna trial at each validation, by global step, and stop
    the fit when the pruner says so (the caller then marks the trial pruned).

    Args:
        trial: the Optuna trial.
        monitor: the logged metric to report.
    """

    def __init__(self, trial: optuna.Trial, monitor: str = "val/acc"):
        self.trial = trial
        self.monitor = monitor
        self.pruned_at: int | None = None

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking or self.monitor not in trainer.callback_metrics:
            return
        step = trainer.global_step
        self.trial.report(float(trainer.callback_metrics[self.monitor]), step)
        if self.trial.should_prune():
            self.pruned_at = step
            trainer.should_stop = True


@contextmanager
def store_creation_lock(*uris: str) -> Iterator[None]:
    """Hold an exclusive lock beside each sqlite database while it is opened, so that
    processes starting together do not both create (migrate) a new file. Other URLs
    (a database server) need no lock."""
    handles = []
    try:
        for uri in sorted(set(uris)):
            if uri.startswith("sqlite:///"):
                path = Path(uri.removeprefix("sqlite:///") + ".lock")
                path.parent.mkdir(parents=True, exist_ok=True)
                handle = path.open("a")
                fcntl.flock(handle, fcntl.LOCK_EX)
                handles.append(handle)
        yield
    finally:
        for handle in handles:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
