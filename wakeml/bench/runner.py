"""``python -m wakeml bench``'s sections, run in order, each one's report written as it ends.

By default only the quick ``simulator`` section runs (the cost per preset beside its FFT floor,
the wakes, the denoisers: ``simulator.md``, a few minutes). The heavy ones, the open sea against
empirical GMFs, the wake's visibility per input, fidelity, stability, training (streamed against
in memory, and the data pipeline), the accuracy per preset and what each ship feature changes,
are named in ``sections`` (``sections=all``: every one).
Before a section starts it is announced with how long it took the last time it ran here
(``durations.csv`` in ``out_dir``, which each finished section updates). Each section's
tables and figures go to ``out_dir``, and all name the machine they ran on (the
preset-accuracy section its own, as it runs on all threads).
"""

import csv
import datetime
import time
from collections.abc import Callable
from pathlib import Path

from tqdm import tqdm

from wakeml.bench.accuracy import write_preset_accuracy
from wakeml.bench.cost import bench_denoisers, bench_preset, bench_wakes, write_simulator
from wakeml.bench.fidelity import write_fidelity
from wakeml.bench.gmf import write_gmf
from wakeml.bench.options import write_wake_options
from wakeml.bench.settings import BenchSettings
from wakeml.bench.stability import stability_rows, write_stability
from wakeml.bench.throughput import write_training
from wakeml.bench.timing import machine_description, torch_threads
from wakeml.bench.visibility import write_visibility
from wakeml.reporting.tables import Report

DURATIONS = "durations.csv"
"""Per section, how long its last run took, where and when (in ``out_dir``)."""


def last_duration(out_dir: Path, section: str) -> dict[str, str] | None:
    """The last recorded run of ``section`` in ``out_dir``: its seconds, machine and date, if any."""
    path = out_dir / DURATIONS
    if not path.exists():
        return None
    with path.open(newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if row.get("section") == section]
    return rows[-1] if rows else None


def record_duration(out_dir: Path, section: str, seconds: float, machine: str) -> None:
    """Keep ``section``'s latest duration in ``out_dir/durations.csv`` (one row per section)."""
    path = out_dir / DURATIONS
    rows: dict[str, dict[str, str]] = {}
    if path.exists():
        with path.open(newline="") as handle:
            rows = {row["section"]: row for row in csv.DictReader(handle)}
    rows[section] = {
        "section": section,
        "seconds": f"{seconds:.0f}",
        "machine": machine,
        "finished": datetime.date.today().isoformat(),
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["section", "seconds", "machine", "finished"])
        writer.writeheader()
        writer.writerows(rows[name] for name in sorted(rows))


def announcement(out_dir: Path, section: str) -> str:
    """What is said before ``section`` starts: its name and how long it took the last time."""
    last = last_duration(out_dir, section)
    if last is None:
        return f"{section}: no earlier run recorded in {out_dir / DURATIONS}"
    minutes = float(last["seconds"]) / 60.0
    return (
        f"{section}: about {minutes:.0f} min (its last run took {minutes:.1f} min, on {last['machine']}, "
        f"{last['finished']})"
    )


def run_bench(
    settings: BenchSettings,
    on_report: Callable[[Report], object] | None = None,
    on_start: Callable[[str, str], object] | None = None,
) -> list[Report]:
    """Run the sections of ``settings`` in order, on ``settings.threads`` torch threads unless a
    section sets its own (the previous count is restored after).

    Args:
        settings: what to measure and where to write.
        on_report: called with each section's report as soon as it is written.
        on_start: called with each section's name and ``announcement`` before it starts.

    Returns:
        The reports, in order.
    """
    out_dir = settings.out_dir
    reports: list[Report] = []
    with torch_threads(settings.threads):
        machine = machine_description()
        sections: dict[str, Callable[[], Report]] = {
            "simulator": lambda: simulator_section(settings, machine),
            "gmf": lambda: write_gmf(settings.gmf, settings.sim, out_dir, machine),
            "wake_visibility": lambda: write_visibility(
                settings.wake_visibility, settings.sim, out_dir, machine
            ),
            "fidelity": lambda: write_fidelity(settings.fidelity, settings.sim, out_dir, machine),
            "stability": lambda: write_stability(
                stability_rows({**settings.sim, "fidelity": settings.stability.fidelity}),
                out_dir,
                machine,
                settings.stability.fidelity,
            ),
            "training": lambda: write_training(
                settings.training_bench, settings.data_bench, settings.sim, out_dir, machine
            ),
            "preset_accuracy": lambda: write_preset_accuracy(
                settings.preset_accuracy, settings.preset_accuracy_sim, out_dir
            ),
            "wake_options": lambda: write_wake_options(
                settings.wake_options, settings.wake_options_sim, out_dir
            ),
        }
        for name in settings.sections:
            if not _has_work(settings, name):
                continue
            if on_start is not None:
                on_start(name, announcement(out_dir, name))
            start = time.perf_counter()
            report = sections[name]()
            record_duration(out_dir, name, time.perf_counter() - start, machine)
            reports.append(report)
            if on_report is not None:
                on_report(report)
    return reports


def _has_work(settings: BenchSettings, section: str) -> bool:
    if section == "simulator":
        return bool(settings.presets)
    if section == "training":
        return settings.training_bench.enabled or settings.data_bench.steps > 0
    return True


def simulator_section(settings: BenchSettings, machine: str) -> Report:
    """The simulator's cost per preset beside its FFT floor, its wakes and denoisers: ``simulator.md``."""
    sim, scene, repeats = settings.sim, settings.scene, settings.repeats
    presets = [
        bench_preset(preset, sim, scene, repeats, settings.compiled)
        for preset in tqdm(settings.presets, desc="simulator: presets", unit="preset", leave=False)
    ]
    return write_simulator(
        settings.out_dir,
        machine,
        presets=presets,
        wakes=bench_wakes(settings.presets, sim, scene, repeats) if settings.wakes else [],
        denoisers=bench_denoisers(sim, scene, repeats, settings.denoisers),
    )
