"""Data throughput against training speed, side by side (part of ``python -m wakeml bench``).

It measures, on one machine and in one run: images per second of a training step of the
seed's AlexNet from batches held in memory; the same with the batches streamed from the
simulator by a DataLoader with 0, 1 and 2 workers; and the DataLoader alone. And the same,
but for the DataLoader alone, with each ``fit`` experiment's own network, optimiser and stream.
"""

import itertools
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import torch
from torch.utils.data import DataLoader

from wakeml.bench.settings import DataBenchSettings, TrainingBenchSettings
from wakeml.bench.timing import torch_threads
from wakeml.bench.train_loop import train_step
from wakeml.data.datasets import SceneStream, StreamSampling
from wakeml.models import alexnet_one_channel
from wakeml.reporting.tables import Report, rows_csv, rows_markdown, write_report, write_text
from wakeml.simulator import SarSimulator, SimConfig, get_simulator
from wakeml.training.fit import prepare

Batches = Iterable[tuple[torch.Tensor, ...]]

HELD_FROM = 1_000_000
"""The first batch of the stream held in memory: far past any the streamed steps reach, so
their scenes (and in a continuous stream, their wakes) are not the held ones, cached."""


def train_rate(
    batches: Batches, count: int, model: torch.nn.Module, optimiser: torch.optim.Optimizer
) -> float:
    """Images per second of ``count`` training steps over ``batches`` (after one warm-up step)."""
    return interleaved_train_rates({"": batches}, count, model, optimiser)[""]


def steady_stream(stream: SceneStream, batches: int) -> None:
    """Draw the stream's first ``batches`` batches, then forget each heading's wake: a rotated
    wake solver's heading-0 solves and per-heading sampling matrices stay, as in a long grid-mode
    run, where the grid's 60 (ship, speed) pairs and 16 headings have been seen and every wake
    after is a rotation."""
    for b in range(batches):
        stream.batch(b)
    simulator = get_simulator(stream.sim, stream.device)
    if isinstance(simulator, SarSimulator):
        simulator.forget_wakes()


def interleaved_train_rates(
    sources: Mapping[str, Batches], count: int, model: torch.nn.Module, optimiser: torch.optim.Optimizer
) -> dict[str, float]:
    """Images per second of ``count`` training steps over each of ``sources``, a step of each in
    turn (after one warm-up step of each), so a burst from another tenant falls on all alike.

    A step's time includes drawing its batch, which for a stream simulated in this process
    is the simulation. (A DataLoader worker keeps simulating between the steps, so streams
    with workers are timed in blocks instead.)
    """
    iterators = {name: iter(batches) for name, batches in sources.items()}
    for iterator in iterators.values():
        images, labels, *_ = next(iterator)
        train_step(model, optimiser, images, labels)
    seen = dict.fromkeys(iterators, 0)
    spent = dict.fromkeys(iterators, 0.0)
    for _ in range(count):
        for name, iterator in iterators.items():
            start = time.perf_counter()
            images, labels, *_ = next(iterator)
            train_step(model, optimiser, images, labels)
            spent[name] += time.perf_counter() - start
            seen[name] += len(labels)
    return {name: seen[name] / spent[name] for name in iterators}


def load_rate(batches: Batches, count: int) -> float:
    """Images per second of ``count`` batches drawn from ``batches`` alone (after one warm-up batch)."""
    iterator = iter(batches)
    next(iterator)
    start = time.perf_counter()
    seen = sum(len(batch[1]) for batch in itertools.islice(iterator, count))
    return seen / (time.perf_counter() - start)


def bench_data(settings: DataBenchSettings, sim: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of (pipeline, images/s, ratio to in-memory training) of AlexNet on streamed denoised scenes.

    Args:
        settings: the section (its threads train in the main process).
        sim: simulator settings; the section's fidelity preset replaces theirs.
    """
    stream = SceneStream(
        StreamSampling(),
        "denoised",
        settings.batch_size,
        {**sim, "fidelity": settings.fidelity, "compile": settings.compile},
    )
    torch.manual_seed(0)
    model = alexnet_one_channel()
    optimiser = torch.optim.SGD(model.parameters(), lr=1e-3, momentum=0.9)
    with torch_threads(settings.threads):
        return pipelines(stream, model, optimiser, settings.steps, list(settings.workers))


def bench_training(
    experiment: str, steps: int, workers: list[int], mode: str = "grid"
) -> list[dict[str, Any]]:
    """Training images per second of ``fit experiment=<experiment>``'s network, optimiser and
    stream (``data.stream.mode=<mode>``), from batches held in memory and streamed, side by side."""
    cfg, data, model = prepare([f"experiment={experiment}", f"data.stream.mode={mode}"])
    torch.manual_seed(0)
    optimiser = model.configure_optimizers()
    rows = pipelines(
        data.train_dataset(), model, optimiser, steps, workers, loader_alone=False, steady=mode == "grid"
    )
    size = SimConfig.from_mapping(cfg["sim"]).output_size
    return [
        {
            "experiment": experiment,
            "mode": mode,
            "batch_size": data.config.batch_size,
            "image_px": size,
            **row,
        }
        for row in rows
    ]


def pipelines(
    stream: SceneStream,
    model: torch.nn.Module,
    optimiser: torch.optim.Optimizer,
    steps: int,
    workers: list[int],
    loader_alone: bool = True,
    steady: bool = True,
) -> list[dict[str, Any]]:
    """Training from ``steps + 1`` batches held in memory, then streamed by a DataLoader with each of
    ``workers`` (and, with ``loader_alone``, the DataLoader without training): a row each.

    With 0 among ``workers``, the in-memory and the 0-worker streamed steps are timed in turn
    (``interleaved_train_rates``), so that ratio is side by side; the others in blocks.

    Args:
        steady: start the streams as a long grid-mode run stands: its (few) heading-0 wakes
            solved, each wake still turned anew (``steady_stream``). False for a continuous
            stream, whose every wake is new in a long run too.
    """
    # Held batches from far along the stream: the streamed steps then meet no wake those cached.
    held = [stream.batch(HELD_FROM + b) for b in range(steps + 1)]
    if steady:
        steady_stream(stream, steps + 1 + 2 * max(workers, default=0))
    if 0 in workers:
        in_process = DataLoader(stream, batch_size=None, num_workers=0)
        paired = interleaved_train_rates({"memory": held, "stream": in_process}, steps, model, optimiser)
    else:
        paired = {"memory": train_rate(held, steps, model, optimiser)}
    in_memory = paired["memory"]
    rates = [("train from tensors in memory", in_memory)]
    for count in workers:
        if count == 0:
            rate = paired["stream"]
        else:
            loader = DataLoader(stream, batch_size=None, num_workers=count)
            rate = train_rate(loader, steps, model, optimiser)
        rates.append((f"train streaming, {count} workers", rate))
    for count in workers if loader_alone else []:
        loader = DataLoader(stream, batch_size=None, num_workers=count)
        rates.append((f"DataLoader alone, {count} workers", load_rate(loader, steps)))
    return [
        {"pipeline": pipeline, "images_per_s": rate, "ratio_to_in_memory": rate / in_memory}
        for pipeline, rate in rates
    ]


def write_training(
    settings: TrainingBenchSettings, data: DataBenchSettings, sim: dict[str, Any], out_dir: Path, machine: str
) -> Report:
    """The training section: images per second per experiment, streamed and in memory (training.md
    and training.csv), and AlexNet against its data pipeline alone (in training.md, and data.csv).

    Args:
        settings: the experiments timed (none, or no steps: that table is skipped).
        data: the data pipeline's table (no steps: skipped).
        sim: simulator settings under the data pipeline's (its preset replaces theirs).
        out_dir: where the files go.
        machine: what it runs on (``wakeml.bench.timing.machine_description``).
    """
    rows: list[dict[str, Any]] = []
    if settings.enabled:
        with torch_threads(settings.threads):
            rows = [
                row
                for experiment in settings.experiments
                for mode in settings.modes
                for row in bench_training(experiment, settings.steps, list(settings.workers), mode)
            ]
    pipeline = bench_data(data, sim) if data.steps else []
    size = SimConfig.from_mapping({**sim, "fidelity": data.fidelity}).output_size
    lines = [f"Machine: {machine}"]
    if rows:
        lines += [
            "",
            "Training images per second of each experiment's network, optimiser and stream "
            f"(the same {settings.steps} steps each), from batches held in memory and streamed:",
            "",
            *rows_markdown(rows),
            "",
            "The main process trains with the threads torch chooses; each DataLoader worker simulates on "
            "one thread. mode: the stream's data.stream.mode (grid: the seed's values, each wake turned from "
            "a cached heading-0 solve; continuous: every speed, heading, wind and incidence drawn from its "
            "range, every wake solved anew, shared by data.stream.scenes_per_wake scenes). "
            "ratio_to_in_memory: the streamed rate over the in-memory rate of the same experiment and mode. "
            "The in-memory and the 0-worker streamed steps are timed in turn (side by side), streams with "
            "workers in blocks; the held batches come from far along the stream, so no streamed scene is "
            "cached; a grid stream starts with its heading-0 wakes solved (each heading turned anew), as a "
            "long run stands, a continuous one cold.",
        ]
    if pipeline:
        lines += [
            "",
            f"The data pipeline against training (AlexNet at {size} px, 1 channel, SGD, batches of {data.batch_size} "
            f"denoised `{data.fidelity}` scenes, sim.compile={str(data.compile).lower()}):",
            "",
            *rows_markdown(pipeline),
            "",
            f"images_per_s over the same {data.steps} steps; the main process trains with the threads torch "
            "chooses, each DataLoader worker simulates on one thread; DataLoader alone: the stream without "
            "training.",
        ]
    report = write_report(out_dir / "training", lines, rows or pipeline, machine)
    if not pipeline:
        return report
    return report.with_files(write_text(out_dir / "data.csv", rows_csv(pipeline, machine=machine)))
