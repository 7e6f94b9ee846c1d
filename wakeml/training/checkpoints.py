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


class ResumePoint(L.Callback):
    """Keeps ``folder/last.ckpt`` resumable (see the module's docstring).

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
        self._interrupt_requested = False
        self._previous_sigint: Any = None

    @property
    def path(self) -> Path:
        """Where the checkpoint goes."""
        return self.folder / LAST

    def save(self, trainer: L.Trainer) -> None:
        """Write ``last.ckpt`` atomically: a reader (or a kill mid-write) never sees half a file."""
        self.folder.mkdir(parents=True, exist_ok=True)
        partial = self.folder / f".{LAST}.partial"
        trainer.save_checkpoint(partial, weights_only=False)  # the whole state: resumable
        if trainer.is_global_zero:
            os.replace(partial, self.path)
        self._last_save = time.monotonic()

    # -------------------------------------------------------------- signals
    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        if self._interrupt_requested:  # a second Ctrl+C: stop now
            raise KeyboardInterrupt
        self._interrupt_requested = True
        print("\nCtrl+C: stopping after this batch and saving a checkpoint (press again to stop at once)")

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._last_save = time.monotonic()
        if trainer.is_global_zero and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous_sigint = signal.signal(signal.SIGINT, self._on_sigint)

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self.save(trainer)
        self._restore_sigint()

    def _restore_sigint(self) -> None:
        if self._previous_sigint is not None:
            signal.signal(signal.SIGINT, self._previous_sigint)
            self._previous_sigint = None

    # ------------------------------------------------------------ the saves
    def on_train_batch_end(
        self, trainer: L.Trainer, pl_module: L.LightningModule, outputs: Any, batch: Any, batch_idx: int
    ) -> None:
        if self._interrupt_requested:
            # At the end of a batch, as Lightning stops for SIGTERM: weights and optimiser agree.
            raise KeyboardInterrupt
        if self.every_minutes is not None and time.monotonic() - self._last_save >= 60.0 * self.every_minutes:
            self.save(trainer)

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.state.fn == "fit" and not trainer.sanity_checking:
            self.save(trainer)

    def on_exception(
        self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException
    ) -> None:
        self._restore_sigint()
        if isinstance(exception, SIGTERMException):
            self.stopped_by = "SIGTERM"
        elif isinstance(exception, KeyboardInterrupt):
            self.stopped_by = "SIGINT"
        else:
            return
        self.save(trainer)
