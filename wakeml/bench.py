"""``python -m wakeml bench``: simulator cost per fidelity preset, side by side with its FFT floor.

Every figure comes from one run on one machine, which the report names. The
FFT floor is the bare torch FFT work the same scene needs on the same grid
(its paired inverse transforms, the forward transform of the intensity and
the inverse transform onto the output grid), timed alone.
"""

import csv
import io
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from wakeml.config import compose_config, to_container
from wakeml.scene import Scene
from wakeml.sim_config import SimConfig
from wakeml.simulator import SarSimulator


def machine_description() -> str:
    """CPU model, core count, torch version and thread count of this run."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os

    return f"{model}, {os.cpu_count()} logical CPUs, torch {torch.__version__}, {torch.get_num_threads()} thread(s)"


def median_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """Median wall time of ``fn`` over ``repeats`` calls, after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def fft_floor_seconds(simulator: SarSimulator, repeats: int) -> float:
    """Median time of the FFTs one all-layer scene needs, on the simulator's grid and dtype."""
    n, m = simulator.config.resolved_grid_size, simulator.config.output_size
    complex_dtype = torch.complex128 if simulator.dtype == torch.float64 else torch.complex64
    spectra = torch.randn(1, n, n, dtype=complex_dtype)
    field = torch.randn(1, n, n, dtype=simulator.dtype)
    half = torch.randn(1, m, m // 2 + 1, dtype=complex_dtype)
    pairs = len(simulator.plan().sea_fields) // 2 + len(simulator.plan().sea_fields) % 2

    def work() -> None:
        for _ in range(pairs):
            torch.fft.ifft2(spectra, norm="forward")
        torch.fft.rfft2(field)
        torch.fft.irfft2(half, s=(m, m))

    return median_seconds(work, repeats)


def bench_preset(preset: str, sim: dict[str, Any], scene: Scene, repeats: int) -> dict[str, Any]:
    """Cost of one scene (every layer, all three variants) for ``preset``, and what dominates."""
    settings = {**sim, "fidelity": preset, "grid_size": None, "precision": None}
    config = SimConfig.from_mapping(settings)
    simulator = SarSimulator(config)
    seeds = iter(range(10**9))
    stage_times: dict[str, list[float]] = {}

    def one_scene() -> None:
        simulator.simulate(Scene(**{**scene.to_dict(), "seed": next(seeds)}))
        for stage, seconds in simulator.timings.items():
            stage_times.setdefault(stage, []).append(seconds)

    warm = median_seconds(one_scene, repeats)
    cold_simulator = SarSimulator({**settings, "cache_size": 0})
    cold = median_seconds(
        lambda: cold_simulator.simulate(Scene(**{**scene.to_dict(), "seed": 1})), max(3, repeats // 3)
    )
    floor = fft_floor_seconds(simulator, repeats)
    stages = {s: statistics.median(v) for s, v in stage_times.items()}
    return {
        "preset": preset,
        "grid": f"{config.resolved_grid_size}^2 @ {config.grid_spacing_m:.3f} m",
        "precision": str(config.dtype).replace("torch.", ""),
        "scene_ms": warm * 1e3,
        "scene_uncached_ms": cold * 1e3,
        "fft_floor_ms": floor * 1e3,
        "ratio_to_fft": warm / floor,
        **{f"{s}_ms": t * 1e3 for s, t in stages.items()},
    }


def render_markdown(rows: list[dict[str, Any]], machine: str) -> str:
    """The results as a markdown table, with the machine named."""
    columns = ["preset", "grid", "precision", "scene_ms", "scene_uncached_ms", "fft_floor_ms", "ratio_to_fft"]
    stage_columns = [k for k in rows[0] if k.endswith("_ms") and k not in columns]
    header = columns + stage_columns
    lines = [
        f"Machine: {machine}",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    for row in rows:
        cells = [f"{row[c]:.2f}" if isinstance(row[c], float) else str(row[c]) for c in header]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "scene_ms: one scene, every layer and all three variants, median over repeats, spectra cached "
        "(they depend on wind and incidence, not on the seed); scene_uncached_ms: the same with no cache; "
        "fft_floor_ms: the bare torch FFTs of that scene; *_ms per stage: where the time goes.",
    ]
    return "\n".join(lines) + "\n"


def run(overrides: list[str]) -> int:
    """Compose ``bench.yaml`` with ``overrides``, run, print and write the tables."""
    cfg = to_container(compose_config("bench", overrides))
    torch.set_num_threads(int(cfg["threads"]))
    scene = Scene.from_mapping(cfg["scene"])
    rows = [bench_preset(p, cfg["sim"], scene, int(cfg["repeats"])) for p in cfg["presets"]]
    machine = machine_description()
    table = render_markdown(rows, machine)
    print(table)
    out_dir = Path(cfg["out_dir"])
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "simulator.md").write_text(table)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=[*rows[0].keys(), "machine"])
    writer.writeheader()
    for row in rows:
        writer.writerow({**row, "machine": machine})
    (out_dir / "simulator.csv").write_text(buffer.getvalue())
    print(f"wrote {out_dir / 'simulator.md'} and {out_dir / 'simulator.csv'}")
    return 0
