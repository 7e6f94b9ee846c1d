"""``python -m wakeml fit``: train a classifier on streamed or indexed scenes, tracked in MLflow."""

from wakeml.training.fit import Interrupted, fit, prepare


def run(overrides: list[str]) -> int:
    """Fit (and test) as ``fit.yaml`` composed with ``overrides`` says; returns the exit status
    (128 + the signal's number when SIGTERM or SIGINT stopped it, as a shell reports a kill)."""
    try:
        result = fit(prepare(overrides))
    except Interrupted as stop:
        return stop.exit_status
    if result.run_id is not None:
        print(f"run {result.run_id} in {result.tracking_uri}; best checkpoint {result.best_checkpoint}")
    return 0
