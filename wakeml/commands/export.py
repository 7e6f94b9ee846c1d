"""``python -m wakeml export``: a stored copy of the grid, one image per scene and variant, and ``manifest.csv``."""

from wakeml.config import compose_config, to_container
from wakeml.data.datamodule import DataConfig
from wakeml.data.export import ExportConfig, export_grid
from wakeml.io import check_writable
from wakeml.simulator import SimConfig


def run(overrides: list[str]) -> int:
    """Compose ``export.yaml`` with ``overrides`` and export; returns the exit status."""
    cfg = to_container(compose_config("export", overrides))
    data = DataConfig.from_mapping(cfg["data"])
    sim = SimConfig.from_mapping(cfg["sim"])
    settings = ExportConfig.from_mapping(cfg["export"])
    out = check_writable("out", cfg["out"])
    done = export_grid(settings, data, sim, out, cfg["device"])
    print(f"exported {done} scenes x {len(settings.variants)} variants to {out} (manifest.csv)")
    return 0
