"""``python -m wakeml evaluate``: Table 3, confusion matrices and a sample grid."""

from wakeml.config import compose_config, to_container
from wakeml.data.datamodule import DataConfig, WakeDataModule
from wakeml.io import check_writable
from wakeml.simulator import SimConfig
from wakeml.training.evaluation import EvaluateConfig, cross_evaluate
from wakeml.training.tracking import LoggerConfig


def run(overrides: list[str]) -> int:
    """Compose ``evaluate.yaml`` with ``overrides`` and evaluate; returns the exit status."""
    cfg = to_container(compose_config("evaluate", overrides))
    sim = SimConfig.from_mapping(cfg["sim"])
    settings = EvaluateConfig.from_mapping(cfg["evaluate"])
    check_writable("evaluate.out", settings.out)
    data = WakeDataModule(DataConfig.from_mapping(cfg["data"]), sim)
    logger = LoggerConfig.from_mapping(cfg["logger"])
    result = cross_evaluate(settings, data, logger)
    print(result.table)
    print(f"evaluation run {result.run_id}; tables and pictures in {result.out}")
    return 0
