"""A stored copy of the grid: one image per scene and variant, and ``manifest.csv``.

Images are 16-bit PNGs in the layout of ``wakeml.data.layout``, named
``<variant>/<index>_<ship>.png`` with ``index`` the scene's place in the 46,080-scene
grid. Every file is written to a temporary name and renamed, so an interrupted export
leaves no half-written image; run again, it skips what is done and finishes; the
manifest is written last, when every image it lists exists.
"""

import csv
import io
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from tqdm import tqdm

from wakeml.data.datamodule import DataConfig
from wakeml.data.datasets import VARIANT_LAYERS, variant_layer
from wakeml.data.grid import SynthWakeGrid
from wakeml.data.layout import EXPORT_RECORD, MANIFEST, MANIFEST_COLUMNS, image_path, write_png
from wakeml.errors import ParameterError
from wakeml.io import atomic_write
from wakeml.settings import as_tuple, field_names, reject_unknown
from wakeml.simulator import SimConfig, get_simulator


@dataclass(frozen=True)
class ExportConfig:
    """The ``export`` section of ``configs/export.yaml``.

    Attributes:
        limit: only the first N scenes (in grid order) of the data's selection; ``None``: all.
        variants: the variants written, each to its own folder.
        batch_size: scenes simulated together.
    """

    limit: int | None = None
    variants: tuple[str, ...] = ("noise_free", "noisy", "denoised")
    batch_size: int = 8

    def __post_init__(self) -> None:
        for variant in self.variants:
            variant_layer(variant, "export.variants")
        if self.limit is not None and self.limit < 1:
            raise ParameterError(f"export.limit = {self.limit} must be at least 1")
        if self.batch_size < 1:
            raise ParameterError(f"export.batch_size = {self.batch_size} must be at least 1")

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "ExportConfig":
        """Build from a mapping of ``export.*`` keys; unknown keys fail by name."""
        values = {key: as_tuple(value) for key, value in dict(values or {}).items()}
        reject_unknown("export", values, field_names(cls))
        return cls(**values)


def refuse_other_settings(out: Path, record: dict[str, Any]) -> None:
    """A folder that holds an export made with other settings is not written into: its images,
    skipped by name, would be mixed with the new ones under a record of the new settings.

    Raises:
        ParameterError: naming what differs.
    """
    path = out / EXPORT_RECORD
    if not path.is_file():
        return
    before = json.loads(path.read_text())

    def images_depend_on(values: dict[str, Any]) -> dict[str, Any]:
        # The scenes' axes and seeds, through JSON so that tuples and lists compare alike; the
        # limit may grow or shrink (the same scenes, more or fewer of them).
        keys = ("ships", "incidences", "wind_speeds", "seed", "split_seed")
        return json.loads(json.dumps({key: values.get(key) for key in keys}))

    differing = []
    if images_depend_on(record["data"]) != images_depend_on(before.get("data", {})):
        differing.append("data")
    if json.loads(json.dumps(record["sim"])) != before.get("sim"):
        differing.append("sim")
    if differing:
        raise ParameterError(
            f"out = {str(out)!r} holds an export made with other {' and '.join(differing)} settings "
            f"({EXPORT_RECORD}); export into a new folder, or give the same settings to finish it"
        )


def manifest(grid: SynthWakeGrid) -> str:
    """``manifest.csv``: one row per scene of ``grid``, ``MANIFEST_COLUMNS`` in order."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(MANIFEST_COLUMNS))
    writer.writeheader()
    for i in range(len(grid)):
        values = {
            **grid[i].to_dict(),
            "index": grid.full_index(i),
            "label": grid.label(i),
            "split": grid.split_of(i),
        }
        writer.writerow({column: values[column] for column in MANIFEST_COLUMNS})
    return buffer.getvalue()


def export_grid(settings: ExportConfig, data: DataConfig, sim: SimConfig, out: Path, device: str) -> int:
    """Write every missing image of the selected grid, then ``export.json`` and ``manifest.csv``.

    Args:
        settings: what to export.
        data: the grid selection and seeds (``export.limit``, when set, replaces ``data.limit``);
            ``export.json`` records the selection exported, so that ``data=stored`` reads it back.
        sim: the simulator settings.
        out: the folder.
        device: where the simulator runs.

    Returns:
        The number of scenes of the export (those already on disk included).
    """
    selected = data if settings.limit is None else replace(data, limit=settings.limit)
    grid = SynthWakeGrid(selected.selection, seed=data.seed, split_seed=data.split_seed)
    record = {"data": selected.to_dict(), "sim": sim.to_dict(), "variants": list(settings.variants)}
    refuse_other_settings(out, record)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.rglob(".*.tmp"):  # left by a process that was killed mid-write
        stale.unlink()
    simulator = get_simulator(sim, device)
    variants = settings.variants
    layers = [VARIANT_LAYERS[v] for v in variants]
    with tqdm(total=len(grid), unit="scene", desc="export") as progress:
        for start in range(0, len(grid), settings.batch_size):
            positions = range(start, min(start + settings.batch_size, len(grid)))
            scenes = [grid[i] for i in positions]
            missing = [
                k
                for k, i in enumerate(positions)
                if not all(image_path(out, v, grid.full_index(i), scenes[k].ship).exists() for v in variants)
            ]
            if missing:
                images = simulator.simulate([scenes[k] for k in missing], outputs=layers)
                for row, k in enumerate(missing):
                    index = grid.full_index(positions[k])
                    for variant, layer in zip(variants, layers, strict=True):
                        write_png(
                            image_path(out, variant, index, scenes[k].ship), images[layer][row].cpu().numpy()
                        )
            progress.update(len(positions))
    atomic_write(out / EXPORT_RECORD, lambda f: f.write(json.dumps(record, indent=2).encode()))
    text = manifest(grid)
    atomic_write(out / MANIFEST, lambda f: f.write(text.encode()))
    return len(grid)
