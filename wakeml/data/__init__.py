"""Data: the paper's grid, an endless stream, a stored export, the DataModule (docs/design.md §3.7)."""

from wakeml.data.datamodule import DataConfig, WakeDataModule
from wakeml.data.datasets import GridBatches, SceneStream, StreamSampling
from wakeml.data.grid import GridSelection, SynthWakeGrid
from wakeml.data.stored import StoredBatches, StoredImages

__all__ = [
    "DataConfig",
    "GridBatches",
    "GridSelection",
    "SceneStream",
    "StoredBatches",
    "StoredImages",
    "StreamSampling",
    "SynthWakeGrid",
    "WakeDataModule",
]
