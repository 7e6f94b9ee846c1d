"""``python -m wakeml tune``: an Optuna study of fits, tracked in MLflow."""

from pathlib import Path

from wakeml.config import compose_config, to_container
from wakeml.training.fit import Interrupted
from wakeml.training.study import run_study
from wakeml.training.tracking import LoggerConfig
from wakeml.training.tuning import TuneConfig


def run(overrides: list[str]) -> int:
    """Run the study as ``tune.yaml`` composed with ``overrides`` says; returns the exit status."""
    cfg = to_container(compose_config("tune", overrides))
    settings = TuneConfig.from_mapping(cfg["tune"])
    logger = LoggerConfig.from_mapping(cfg["logger"])
    try:
        result = run_study(settings, overrides, cfg["name"], Path(cfg["out_dir"]), logger)
    except (
        Interrupted
    ) as stop:  # Optuna marks the running trial failed; the same command goes on with new ones
        print(f"tune stopped by {stop.signal_name}; the same command continues the study")
        return stop.exit_status
    print(
        f"study {result.study_name}: {result.finished} of {result.n_trials} trials finished; "
        f"best params in {result.best_params}; MLflow run {result.run_id} in {result.tracking_uri}"
    )
    return 0
