"""MLflow helpers shared by fit, tune and evaluate: the store, the experiment, params, run ids."""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mlflow.tracking import MlflowClient

from wakeml.io import atomic_write
from wakeml.settings import field_names, reject_unknown

RUN_ID_FILE = "mlflow_run_id"
"""The file, in a fit's output folder, holding its MLflow run id (for resume and evaluate)."""


def default_tracking_uri() -> str:
    """``sqlite:///<absolute working directory>/mlflow.db`` (docs/design.md §3.6)."""
    return f"sqlite:///{Path.cwd().resolve() / 'mlflow.db'}"


@dataclass(frozen=True)
class LoggerConfig:
    """The ``logger`` section (``configs/logger/mlflow.yaml``).

    Attributes:
        tracking_uri: the MLflow store; ``None``: ``default_tracking_uri()``.
        experiment_name: the MLflow experiment every run goes to.
    """

    tracking_uri: str | None = None
    experiment_name: str = "wakeml"

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "LoggerConfig":
        """Build from a mapping of ``logger.*`` keys; unknown keys fail by name."""
        values = dict(values or {})
        reject_unknown("logger", values, field_names(cls))
        return cls(**values)

    @property
    def uri(self) -> str:
        """The store's URI, the default resolved against the working directory now."""
        return self.tracking_uri or default_tracking_uri()


EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
EXPERIMENT_KIND = "custom_model_development"
"""The kind MLflow gives model-training experiments. MLflow 3.18's UI follows its own
GenAI / Model training switch (or ``?workflowType=machine_learning`` in the address, which the
README gives) rather than this tag, which older and other front ends read."""


def experiment_id(client: MlflowClient, name: str) -> str:
    """The id of MLflow experiment ``name``, created if there is none, tagged as model training
    (``EXPERIMENT_KIND``) unless it already has a kind."""
    found = client.get_experiment_by_name(name)
    if found is None:
        return client.create_experiment(name, tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})
    if EXPERIMENT_KIND_TAG not in found.tags:
        client.set_experiment_tag(found.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
    return found.experiment_id


def flatten(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested config -> {"a.b.c": value}, lists as JSON (MLflow params are flat strings)."""
    flat: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = json.dumps(value) if isinstance(value, list | tuple) else value
    return flat


def write_run_id(folder: Path, run_id: str) -> None:
    """Keep ``run_id`` in ``folder`` (``RUN_ID_FILE``), atomically."""
    atomic_write(folder / RUN_ID_FILE, lambda f: f.write(run_id.encode()))


def read_run_id(folder: Path) -> str | None:
    """The run id kept in ``folder``, or None if there is none."""
    path = folder / RUN_ID_FILE
    return path.read_text().strip() if path.is_file() else None
