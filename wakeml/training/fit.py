"""The fit library (``python -m wakeml fit``): train a classifier, tracked in MLflow, resumable.

Every setting is composed and checked before anything is simulated. The whole
resolved config is logged as the run's parameters; metrics are docs/design.md §3.8's;
the config, the best checkpoint, the confusion matrices and a grid of labelled
test images are the run's artifacts. ``ckpt_path=last`` resumes the last
checkpoint into the same MLflow run, its step count continuing.
"""

import shutil
import signal
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import torch
import yaml
from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.loggers import MLFlowLogger
from lightning.pytorch.utilities import rank_zero_only
from mlflow.tracking import MlflowClient
from omegaconf import DictConfig, OmegaConf

from wakeml.config import compose_config, to_container
from wakeml.data.datamodule import DataConfig, WakeDataModule
from wakeml.errors import ParameterError
from wakeml.io import atomic_write, check_writable
from wakeml.models.module import WakeClassifier
from wakeml.reporting.plots import plot_confusion, plot_sample_grid
from wakeml.simulator import SimConfig
from wakeml.training.checkpoints import CheckpointConfig, ResumePoint
from wakeml.training.projection import WallTimeProjection
from wakeml.training.quiet import silence_known_messages
from wakeml.training.tracking import LoggerConfig, experiment_id, flatten, read_run_id, write_run_id

RESUME_WARNING = r"Checkpoint directory .* exists and is not empty"
"""Lightning's warning about a checkpoint directory it finds in use, silenced where the fit
resumes from it (``ckpt_path=last``) and kept for a new run, where it warns of overwriting."""


def prepare(overrides: list[str]) -> tuple[dict[str, Any], WakeDataModule, WakeClassifier]:
    """Compose ``fit.yaml`` with ``overrides`` and check everything a fit needs; nothing is simulated.

    Returns:
        The resolved config (plain containers, its YAML under ``_yaml``), the DataModule (its
        settings and the SimConfig parsed once) and the untrained model.
    """
    cfg = compose_config("fit", overrides)
    if cfg.best_params:
        apply_best_params(cfg, Path(cfg.best_params))
    container = to_container(cfg)
    sim = SimConfig.from_mapping(container["sim"])
    data = WakeDataModule(DataConfig.from_mapping(container["data"]), sim)
    if data.store is not None:  # the run records what it trains on: the export's settings
        container["data"], container["sim"] = data.config.to_dict(), data.sim.to_dict()
    LoggerConfig.from_mapping(container["logger"])
    CheckpointConfig.from_mapping(container.get("checkpoint"))
    check_writable("out_dir", Path(container["out_dir"]) / container["name"])
    model = build_model(container["model"], data)
    container["_yaml"] = OmegaConf.to_yaml(OmegaConf.create(container))
    return container, data, model


def build_model(values: dict[str, Any], data: WakeDataModule) -> WakeClassifier:
    """The ``model`` section's classifier, tested on ``data``'s test variants, sized to its images."""
    targets = {"speed": "ship_speed", "heading": "heading"}
    for head in values.get("heads") or ():
        if head in targets and not data.knows(targets[head]):
            raise ParameterError(
                f"model.heads = {list(values['heads'])}: the data at data.root = {data.config.root!r} gives no "
                f"{targets[head]} for every image (a CSV with that column, or an export, does); "
                f"leave {head} out of model.heads"
            )
    try:
        return WakeClassifier(
            **values,
            test_variants=data.config.test_variants,
            trained_variant=data.config.variant,
            image_size=data.image_size,
        )
    except TypeError as error:
        raise ParameterError(f"model: {error}") from None


class Interrupted(Exception):
    """A fit stopped by a signal after saving ``last.ckpt``; its MLflow run is KILLED.

    Attributes:
        signal_name: ``"SIGTERM"`` or ``"SIGINT"``.
        exit_status: the shell's status for that signal (143 or 130).
    """

    def __init__(self, signal_name: str):
        super().__init__(f"fit stopped by {signal_name}")
        self.signal_name = signal_name
        self.exit_status = 128 + int(getattr(signal, signal_name))


@dataclass(frozen=True)
class FitResult:
    """What a fit leaves behind.

    Attributes:
        run_id: its MLflow run (None on DDP ranks other than 0).
        tracking_uri: the MLflow store.
        best_val_acc: the best validation accuracy seen (``None`` if it never validated).
        best_checkpoint: path of the best checkpoint, if any.
        global_step: optimiser steps taken.
    """

    run_id: str | None
    tracking_uri: str
    best_val_acc: float | None
    best_checkpoint: str | None
    global_step: int


def apply_best_params(cfg: DictConfig, path: Path) -> None:
    """Set the ``{dotted key: value}`` of a tune study's ``best_params.yaml`` in ``cfg``."""
    if not path.is_file():
        raise ParameterError(
            f"best_params = {str(path)!r}: no such file (tune writes outputs/<study>/best_params.yaml)"
        )
    values = yaml.safe_load(path.read_text())
    if not isinstance(values, dict):
        raise ParameterError(f"best_params = {str(path)!r}: expected a mapping of config keys to values")
    for key, value in values.items():
        if OmegaConf.select(cfg, key, default=_MISSING) is _MISSING:
            raise ParameterError(f"best_params: {key!r} in {path} is not a fit config key")
        OmegaConf.update(cfg, key, value, merge=False)


_MISSING = object()


def fit(
    prepared: tuple[dict[str, Any], WakeDataModule, WakeClassifier],
    callbacks: Sequence[L.Callback] = (),
    tags: dict[str, str] | None = None,
) -> FitResult:
    """Fit (and test) a prepared run.

    Args:
        prepared: what ``prepare`` returned.
        callbacks: further Lightning callbacks (e.g. a pruner).
        tags: MLflow tags of a new run (e.g. ``mlflow.parentRunId`` to nest it under a study).
    """
    cfg, data, model = prepared
    silence_known_messages()
    L.seed_everything(int(cfg["seed"]), workers=True)
    out = Path(cfg["out_dir"]) / cfg["name"]
    checkpoints = out / "checkpoints"
    ckpt_path = cfg["ckpt_path"]
    run_id = None
    if ckpt_path == "last":
        ckpt_path = checkpoints / "last.ckpt"
        run_id = read_run_id(out)
        if not ckpt_path.exists() or run_id is None:
            raise ParameterError(f"ckpt_path=last: no checkpoint to resume at {ckpt_path}")
    tracking = LoggerConfig.from_mapping(cfg["logger"])
    tracking_uri = tracking.uri
    if rank_zero_only.rank == 0:  # created (and tagged for the UI) here rather than by the logger
        experiment_id(MlflowClient(tracking_uri=tracking_uri), tracking.experiment_name)
    logger = MLFlowLogger(
        experiment_name=tracking.experiment_name,
        tracking_uri=tracking_uri,
        run_name=cfg["name"],
        run_id=run_id,
        tags=tags if run_id is None else None,
    )
    # Under DDP every rank runs this; only rank 0 writes files and talks to MLflow.
    zero = rank_zero_only.rank == 0
    if run_id is None and zero:
        out.mkdir(parents=True, exist_ok=True)
        text = cfg.pop("_yaml")
        logger.log_hyperparams(flatten(cfg))
        write_run_id(out, logger.run_id)
        atomic_write(out / "config.yaml", lambda f: f.write(text.encode()))
        logger.experiment.log_artifact(logger.run_id, str(out / "config.yaml"))
    monitor, mode = model.monitor
    best = ModelCheckpoint(
        dirpath=checkpoints, filename="best", monitor=monitor, mode=mode, auto_insert_metric_name=False
    )
    resume = ResumePoint(checkpoints, CheckpointConfig.from_mapping(cfg.get("checkpoint")).every_minutes)
    trainer_cfg = {k: v for k, v in cfg["trainer"].items() if v is not None}
    trainer = L.Trainer(
        **trainer_cfg,
        logger=logger,
        callbacks=[best, resume, WallTimeProjection(), *callbacks],
        default_root_dir=out,
    )
    try:
        with warnings.catch_warnings():
            if run_id is not None:
                # Resuming, the checkpoints are there on purpose; on a new run the warning stays.
                warnings.filterwarnings("ignore", message=RESUME_WARNING)
            trainer.fit(model, datamodule=data, ckpt_path=ckpt_path)
    except (SystemExit, KeyboardInterrupt):
        if resume.stopped_by is None:
            raise
        stopped(logger, resume, trainer.global_step, zero)
    if resume.interrupt_requested:  # a Ctrl+C in the last batch or validation: last.ckpt is written
        resume.stopped_by = "SIGINT"
        stopped(logger, resume, trainer.global_step, zero)
    if best.best_model_path and cfg["keep_checkpoints"] and zero:
        logger.experiment.log_artifact(logger.run_id, best.best_model_path)
    if cfg["test"]:
        if best.best_model_path:  # the best weights, read back safely
            trainer.test(model, datamodule=data, ckpt_path=best.best_model_path, weights_only=True)
        else:
            trainer.test(model, datamodule=data)
        log_test_pictures(model, data, logger, out)
    score = best.best_model_score
    if not cfg["keep_checkpoints"] and zero:
        shutil.rmtree(checkpoints, ignore_errors=True)
    return FitResult(
        run_id=logger.run_id,
        tracking_uri=tracking_uri,
        best_val_acc=None if score is None or monitor != "val/acc" else float(score),
        best_checkpoint=(best.best_model_path or None) if cfg["keep_checkpoints"] else None,
        global_step=trainer.global_step,
    )


def stopped(logger: MLFlowLogger, resume: ResumePoint, step: int, zero: bool) -> None:
    """End a fit that a signal stopped: its run KILLED (Lightning marked it FAILED), how to go on."""
    if zero:
        logger.experiment.set_terminated(logger.run_id, "KILLED")
        print(
            f"stopped by {resume.stopped_by} at step {step}: checkpoint {resume.path}; "
            f"continue with: python -m wakeml fit <the same overrides> ckpt_path=last"
        )
    raise Interrupted(resume.stopped_by or "SIGINT") from None


def log_test_pictures(model: WakeClassifier, data: WakeDataModule, logger: MLFlowLogger, out: Path) -> None:
    """Confusion matrix per test variant (as Figure 4) and 25 labelled test images (as Figure 5),
    for a network with a class head."""
    if "class" not in model.heads:
        return
    # compute() gathers over the DDP ranks, so every rank calls it; rank 0 draws.
    matrices = [confusion.compute().cpu().numpy() for confusion in model.confusion]
    if rank_zero_only.rank != 0:
        return
    for variant, matrix in zip(model.hparams.test_variants, matrices, strict=True):
        path = plot_confusion(matrix, f"{variant} test set", out / f"confusion_{variant}.png")
        logger.experiment.log_artifact(logger.run_id, str(path))
    images, labels, _ = next(iter(data.test_dataloader()[0]))
    model.eval()
    with torch.no_grad():
        probabilities = model.logits(images.to(model.device)).softmax(-1).cpu()
    chosen = np.random.default_rng(0).choice(len(labels), size=min(25, len(labels)), replace=False)
    title = f"{model.hparams.test_variants[0]} test images: true class, predicted class and probability"
    path = plot_sample_grid(
        images[chosen], labels[chosen], probabilities[chosen], title, out / "sample_grid.png"
    )
    logger.experiment.log_artifact(logger.run_id, str(path))
