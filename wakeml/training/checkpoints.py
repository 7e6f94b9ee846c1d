"""Checkpoints a long fit can resume from: on validation, on time, and when it is stopped.

``ResumePoint`` keeps ``last.ckpt`` (a file of its own, never a link to ``best.ckpt``, which
holds an older step whenever the last validation was not the best) up to date at every
validation, every ``checkpoint.every_minutes`` of training and at the end of training. On
SIGTERM (Lightning stops at the end of the running batch) or a first Ctrl+C (SIGINT, turned
here into the same stop at the end of the batch; a second one stops at once) it writes
``last.ckpt`` before the process ends, and records which signal stopped the run, so that
the fit can end its MLflow run KILLED and ``ckpt_path=last`` can continue it.
"""

import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

import lightning as L
from lightning.pytorch.callbacks import Checkpoint
from lightning.pytorch.utilities.exceptions import SIGTERMException

from wakeml.errors import check_range
from wakeml.settings import field_names, reject_unknown

LAST = "last.ckpt"


@dataclass(frozen=True)
class CheckpointConfig:
    """The ``checkpoint`` section of ``configs/fit.yaml``.

    Attributes:
        every_minutes: write ``last.ckpt`` after this much training time [min] since the last one
            (validations write it too); ``None``: only on validation, at the end and when stopped.
    """

    every_minutes: float | None = 30.0

    def __post_init__(self) -> None:
        if self.every_minutes is not None:
            check_range("checkpoint.every_minutes", self.every_minutes, 0.0, 1e6)

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "CheckpointConfig":
        """Build from a mapping of ``checkpoint.*`` keys; unknown keys fail by name."""
        values = dict(values or {})
        reject_unknown("checkpoint", values, field_names(cls))
        return cls(**values)


class StopAtBatchEnd(KeyboardInterrupt):
    """The stop a first Ctrl+C asks for, raised at the end of a training batch."""


class ResumePoint(Checkpoint):
    """Keeps ``folder/last.ckpt`` resumable (see the module's docstring).

    A ``Checkpoint`` subclass: Lightning moves checkpoint callbacks after all others, in the
    order given, so given after the ``ModelCheckpoint`` of the best weights (as ``fit`` does)
    it saves a state that records this validation's best score.

    Args:
        folder: the checkpoints' folder.
        every_minutes: the time between two checkpoints of training [min]; ``None``: none on time.

    Attributes:
        stopped_by: ``"SIGTERM"`` or ``"SIGINT"`` once a signal has stopped the fit, else ``None``.
    """

    def __init__(self, folder: Path, every_minutes: float | None = None):
        self.folder, self.every_minutes = Path(folder), every_minutes
        self.stopped_by: str | None = None
        self._last_save = time.monotonic()
        self._training = False
        self._interrupt_requested = False
        self._previous_sigint: Any = None

    @property
    def path(self) -> Path:
        """Where the checkpoint goes."""
        return self.folder / LAST

    @property
    def interrupt_requested(self) -> bool:
        """Whether a Ctrl+C asked the fit to stop."""
        return self._interrupt_requested

    def save(self, trainer: L.Trainer) -> None:
        """Write ``last.ckpt`` atomically: a reader (or a kill mid-write) never sees half a file.

        Every rank calls it (saving synchronises them); rank 0 writes.
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        partial = self.folder / f".{LAST}.{os.getpid()}.partial"
        partial.unlink(missing_ok=True)  # never write through a link left there
        trainer.save_checkpoint(partial, weights_only=False)  # the whole state: resumable
        if trainer.is_global_zero:
            os.replace(partial, self.path)
        self._last_save = time.monotonic()

    # -------------------------------------------------------------- signals
    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        if self._interrupt_requested:  # a second Ctrl+C: stop now, saving nothing
            raise KeyboardInterrupt
        self._interrupt_requested = True
        print("\nCtrl+C: stopping after this batch and saving a checkpoint (press again to stop at once)")

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._last_save = time.monotonic()
        self._training = True
        # On every rank: a terminal's Ctrl+C reaches them all, and they stop at the same batch.
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous_sigint = signal.signal(signal.SIGINT, self._on_sigint)

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self.save(trainer)
        self._training = False
        self._restore_sigint()

    def _restore_sigint(self) -> None:
        if self._previous_sigint is not None:
            signal.signal(signal.SIGINT, self._previous_sigint)
            self._previous_sigint = None

    # ------------------------------------------------------------ the saves
    def on_train_batch_end(
        self, trainer: L.Trainer, pl_module: L.LightningModule, outputs: Any, batch: Any, batch_idx: int
    ) -> None:
        # Decided together (any rank's Ctrl+C; rank 0's clock), so that all ranks save at one step.
        if trainer.strategy.reduce_boolean_decision(self._interrupt_requested, all=False):
            raise StopAtBatchEnd  # at the end of a batch, as Lightning stops for SIGTERM
        due = (
            self.every_minutes is not None and time.monotonic() - self._last_save >= 60.0 * self.every_minutes
        )
        if trainer.strategy.broadcast(due, src=0):
            self.save(trainer)

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self._training and not trainer.sanity_checking:
            self.save(trainer)

    def on_exception(
        self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException
    ) -> None:
        # Only a stop at the end of a training batch leaves weights, optimiser and loops agreeing:
        # not a second Ctrl+C mid-step, nor a stop while testing or restoring a checkpoint.
        consistent = isinstance(exception, SIGTERMException | StopAtBatchEnd) and self._training
        if consistent:
            self.stopped_by = "SIGTERM" if isinstance(exception, SIGTERMException) else "SIGINT"
            self.save(trainer)
        self._training = False
        self._restore_sigint()
