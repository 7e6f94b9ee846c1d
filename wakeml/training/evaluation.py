"""The cross-evaluation of ``python -m wakeml evaluate``: every network on the train and test sets of
every variant (the seed's Table 3), a confusion matrix per (network, variant) pair (Figure 4) and 25
labelled test images (Figure 5), written out and logged to MLflow."""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torchmetrics
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient
from tqdm import tqdm

from wakeml.bench.timing import machine_description
from wakeml.data.datamodule import WakeDataModule
from wakeml.data.datasets import GridBatches, variant_layer
from wakeml.data.grid import SPLITS
from wakeml.data.stored import StoredBatches
from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.models.module import WakeClassifier
from wakeml.reporting.plots import plot_confusion, plot_curves, plot_sample_grid
from wakeml.reporting.tables import csv_text, markdown_table, write_text
from wakeml.settings import as_tuple, field_names, reject_unknown
from wakeml.training.tracking import LoggerConfig, experiment_id

SYMBOLS = {"noise_free": "I", "noisy": "I_n", "denoised": "I_d"}

SEED_TABLE3: dict[tuple[str, str, str], float] = {
    ("noise_free", "train", "noise_free"): 98.68,
    ("noise_free", "train", "noisy"): 77.35,
    ("noise_free", "train", "denoised"): 74.21,
    ("noise_free", "test", "noise_free"): 96.16,
    ("noise_free", "test", "noisy"): 75.90,
    ("noise_free", "test", "denoised"): 73.18,
    ("noisy", "train", "noisy"): 97.82,
    ("noisy", "train", "denoised"): 72.24,
    ("noisy", "test", "noisy"): 92.70,
    ("noisy", "test", "denoised"): 69.93,
    ("denoised", "train", "noisy"): 50.21,
    ("denoised", "train", "denoised"): 99.16,
    ("denoised", "test", "noisy"): 48.79,
    ("denoised", "test", "denoised"): 93.59,
}
"""The seed's Table 3 [%], (network, split, variant) -> accuracy: the I-, I_n- and I_d-Net
(trained on the noise-free, noisy and denoised images) on the sets it evaluated; it left out
the I_n- and I_d-Net on noise-free images, which real radar images never are."""


@dataclass(frozen=True)
class EvaluateConfig:
    """The ``evaluate`` section of ``configs/evaluate.yaml``; ``from_mapping`` reads it.

    Attributes:
        networks: network name -> MLflow run id or checkpoint path (at least one).
        variants: the data variants every network is evaluated on.
        splits: the grid splits evaluated (``train``, ``val``, ``test``).
        limit_batches: only the first N batches of each split (seeded, class-mixed order); ``None``: all.
        out: the folder of the tables and pictures.
    """

    networks: dict[str, str] = field(default_factory=dict)
    variants: tuple[str, ...] = ("noise_free", "noisy", "denoised")
    splits: tuple[str, ...] = ("train", "test")
    limit_batches: int | None = None
    out: str = "evaluation"

    def __post_init__(self) -> None:
        if not self.networks:
            raise ParameterError(
                "evaluate.networks: give at least one run id or checkpoint, e.g. evaluate.networks.denoised=RUN_ID"
            )
        for variant in self.variants:
            variant_layer(variant, "evaluate.variants")
        for split in self.splits:
            check_choice("evaluate.splits", split, SPLITS)
        if self.limit_batches is not None:
            check_range("evaluate.limit_batches", self.limit_batches, 1, 1e12)

    @classmethod
    def from_mapping(cls, values: dict[str, Any] | None) -> "EvaluateConfig":
        """Build from a mapping of ``evaluate.*`` keys; unknown keys fail by name, null networks are skipped."""
        values = {key: as_tuple(value) for key, value in dict(values or {}).items()}
        reject_unknown("evaluate", values, field_names(cls))
        networks = {name: str(ref) for name, ref in dict(values.pop("networks", None) or {}).items() if ref}
        return cls(**values, networks=networks)


@dataclass(frozen=True)
class Evaluation:
    """What an evaluation leaves behind.

    Attributes:
        table: Table 3 as markdown.
        run_id: its MLflow run.
        out: the folder of its tables and pictures.
    """

    table: str
    run_id: str
    out: Path


def load_network(reference: str, client: MlflowClient, scratch: Path) -> WakeClassifier:
    """A trained network from a checkpoint path or an MLflow run id (its ``best.ckpt`` artifact).

    Checkpoints are read with ``weights_only=True``: tensors and plain values, no pickled code.
    """
    path = Path(reference)
    if not path.exists():
        try:
            path = Path(client.download_artifacts(reference, "best.ckpt", str(scratch)))
        except Exception as error:
            raise ParameterError(
                f"evaluate.networks: {reference!r} is neither a checkpoint nor a run with best.ckpt ({error})"
            ) from None
    checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    model = WakeClassifier(**checkpoint["hyper_parameters"])
    model.load_state_dict(checkpoint["state_dict"])
    return model.eval()


def evaluate(
    model: WakeClassifier, dataset: GridBatches | StoredBatches, limit: int | None
) -> tuple[float, np.ndarray]:
    """Accuracy and confusion matrix of ``model`` over (the first ``limit`` batches of) ``dataset``."""
    classes = model.hparams.classes
    accuracy = torchmetrics.classification.MulticlassAccuracy(classes, average="micro")
    confusion = torchmetrics.classification.MulticlassConfusionMatrix(classes)
    count = len(dataset) if limit is None else min(limit, len(dataset))
    with torch.no_grad():
        for b in range(count):
            images, labels = dataset[b]
            logits = model(images)
            accuracy.update(logits, labels)
            confusion.update(logits, labels)
    return float(accuracy.compute()), confusion.compute().numpy()


def cross_evaluate(settings: EvaluateConfig, data: WakeDataModule, logger: LoggerConfig) -> Evaluation:
    """Evaluate every network on every split and variant; write Table 3, the confusion matrices of
    the test split and a sample grid to ``settings.out``, and log them all to a new MLflow run."""
    client = MlflowClient(tracking_uri=logger.uri)
    out = Path(settings.out)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    models = {
        name: load_network(ref, client, out / "checkpoints" / name) for name, ref in settings.networks.items()
    }
    results: dict[tuple[str, str, str], float] = {}
    matrices: dict[tuple[str, str], np.ndarray] = {}
    progress = tqdm(
        total=len(settings.splits) * len(settings.variants) * len(models), desc="evaluate", unit="set"
    )
    for split in settings.splits:
        for variant in settings.variants:
            dataset = data.split_batches(split, variant)
            for name, model in models.items():
                progress.set_postfix_str(
                    f"{SYMBOLS.get(name, name)}-Net on {split} {SYMBOLS.get(variant, variant)}"
                )
                accuracy, matrix = evaluate(model, dataset, settings.limit_batches)
                results[(name, split, variant)] = accuracy
                if split == "test":
                    matrices[(name, variant)] = matrix
                progress.update(1)
    progress.close()
    table = f"Machine: {machine_description()}\n\nAccuracy [%]:\n\n"
    table += render_table(results, list(models), settings.splits, settings.variants)
    table += "\n" + render_distance(results, list(models), settings.splits, settings.variants)
    table += render_runs(client, settings.networks)
    files = [write_text(out / "table3.md", table), write_text(out / "table3.csv", render_csv(results))]
    curves = validation_curves(client, settings.networks)
    if curves:
        title = "validation accuracy of each network (its own variant)"
        files.append(plot_curves(curves, "val/acc", title, out / "curves.png"))
    files += [
        plot_confusion(
            matrix, f"{SYMBOLS.get(n, n)}-Net on {SYMBOLS.get(v, v)}", out / f"confusion_{n}_on_{v}.png"
        )
        for (n, v), matrix in matrices.items()
    ]
    # The last network trained on a variant, on that variant (I_d-Net on I_d; the seed's Figure 5 is I_n-Net on I_n).
    own = [n for n in models if n in settings.variants]
    shown = own[-1] if own else next(iter(models))
    variant = shown if shown in settings.variants else settings.variants[-1]
    files.append(
        plot_samples(
            models[shown], data, variant, out / "sample_grid.png", f"{SYMBOLS.get(shown, shown)}-Net"
        )
    )
    run_id = client.create_run(experiment_id(client, logger.experiment_name), run_name="evaluate").info.run_id
    for (name, split, variant), accuracy in results.items():
        client.log_metric(run_id, f"{split}/acc/{variant}/{name}", accuracy)
    for name, ref in settings.networks.items():
        client.log_param(run_id, f"network.{name}", ref)
    for path in files:
        client.log_artifact(run_id, str(path))
    client.set_terminated(run_id)
    return Evaluation(table=table, run_id=run_id, out=out)


Results = dict[tuple[str, str, str], float]
"""Accuracy by (network, split, variant)."""
Names = tuple[str, ...]


def table_header(splits: Names, variants: Names) -> list[str]:
    """``network``, then one column per (split, variant), as the seed's Table 3."""
    return ["network", *[f"{split} {SYMBOLS.get(v, v)}" for split in splits for v in variants]]


def render_table(results: Results, names: list[str], splits: Names, variants: Names) -> str:
    """Table 3 as markdown: networks by rows, (split, variant) by columns, accuracies in %."""
    header = table_header(splits, variants)
    body = (
        [
            f"{SYMBOLS.get(name, name)}-Net",
            *(f"{100 * results[(name, s, v)]:.2f}" for s in splits for v in variants),
        ]
        for name in names
    )
    return "\n".join(markdown_table(header, body)) + "\n"


def render_distance(results: Results, names: list[str], splits: Names, variants: Names) -> str:
    """The seed's Table 3 and this one's distance from it, cell by cell, in points (this - seed)."""
    header = table_header(splits, variants)

    def cells(name: str, of: Any) -> list[str]:
        return [
            "-" if (name, s, v) not in SEED_TABLE3 else of(results[(name, s, v)], SEED_TABLE3[(name, s, v)])
            for s in splits
            for v in variants
        ]

    seed = [[f"{SYMBOLS.get(n, n)}-Net", *cells(n, lambda ours, theirs: f"{theirs:.2f}")] for n in names]
    distance = [
        [f"{SYMBOLS.get(n, n)}-Net", *cells(n, lambda ours, theirs: f"{100 * ours - theirs:+.2f}")]
        for n in names
    ]
    return (
        "\n".join(
            [
                "The seed's Table 3 [%] (it did not evaluate the cells marked -):",
                "",
                *markdown_table(header, seed),
                "",
                "Distance from the seed [points, this table minus the seed's]:",
                "",
                *markdown_table(header, distance),
            ]
        )
        + "\n"
    )


def render_csv(results: dict[tuple[str, str, str], float]) -> str:
    """network, split, variant, accuracy rows, with the seed's accuracy where it has one (else empty)."""
    body = (
        [name, split, variant, f"{accuracy:.6f}", _seed_cell((name, split, variant))]
        for (name, split, variant), accuracy in results.items()
    )
    return csv_text(["network", "split", "variant", "accuracy", "seed_accuracy"], body)


def _seed_cell(key: tuple[str, str, str]) -> str:
    return f"{SEED_TABLE3[key] / 100:.4f}" if key in SEED_TABLE3 else ""


def render_runs(client: MlflowClient, networks: dict[str, str]) -> str:
    """The fits behind the networks given by run id: steps, wall time, best ``val/acc``."""
    rows = []
    for name, reference in networks.items():
        if Path(reference).exists():
            continue
        try:
            run = client.get_run(reference)
            steps = client.get_metric_history(reference, "train/loss")
            best = client.get_metric_history(reference, "val/acc")
        except MlflowException:  # not a run of this store: load_network has said so already
            continue
        wall_s = ((run.info.end_time or run.info.start_time) - run.info.start_time) / 1000.0
        rows.append(
            [
                f"{SYMBOLS.get(name, name)}-Net",
                reference,
                str(max((m.step for m in steps), default=-1) + 1),
                f"{wall_s / 60:.1f}",
                f"{100 * max((m.value for m in best), default=float('nan')):.2f}",
            ]
        )
    if not rows:
        return ""
    header = [
        "network",
        "MLflow run",
        "steps (to the logging interval)",
        "fit wall time [min]",
        "best val/acc [%]",
    ]
    caption = (
        "\nThe fits (wall time: their MLflow run's, from start to end, training, validation and test "
        "included, and any pause between a stop and its resume):\n\n"
    )
    return caption + "\n".join(markdown_table(header, rows)) + "\n"


def validation_curves(client: MlflowClient, networks: dict[str, str]) -> dict[str, list[tuple[int, float]]]:
    """``val/acc`` against step of each network given by its MLflow run id (checkpoints have none)."""
    curves = {}
    for name, reference in networks.items():
        if Path(reference).exists():
            continue
        try:
            history = client.get_metric_history(reference, "val/acc")
        except MlflowException:  # not a run of this store: load_network has said so already
            continue
        if history:
            curves[f"{SYMBOLS.get(name, name)}-Net"] = sorted((m.step, m.value) for m in history)
    return curves


def plot_samples(
    model: WakeClassifier, data: WakeDataModule, variant: str, path: Path, network: str = "", count: int = 25
) -> Path:
    """25 random test images with the true class, the predicted one and its probability (as the seed's Figure 5)."""
    test = data.grid.indices("test")
    chosen = [
        test[i] for i in np.random.default_rng(0).choice(len(test), size=min(count, len(test)), replace=False)
    ]
    images, labels = data.batches(chosen, variant, len(chosen))[0]
    with torch.no_grad():
        probabilities = model(images).softmax(-1)
    by = f"{network} on " if network else ""
    title = f"{by}{variant} test images: true class, predicted class and probability (green: right)"
    return plot_sample_grid(images, labels, probabilities, title, path)
