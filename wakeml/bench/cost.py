"""The simulator's cost per fidelity preset, side by side with its FFT floor: ``simulator.md``.

Every figure comes from one run on one machine, which the report names. The
FFT floor is the bare torch FFT work the same scene needs on the same grid
(its paired inverse transforms and the elevation's real one, the forward
transform of the intensity and the inverse transform onto the output grid),
timed alone. Beside it: the wake
solvers, a scene with a cached wake, and each installed denoiser.
"""

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from wakeml import plugins
from wakeml.bench.metrics import relative_l2
from wakeml.bench.timing import once_seconds, quickest_interleaved, quickest_seconds
from wakeml.errors import ParameterError
from wakeml.physics import (
    bunching_native,
    facet_table_native,
    median_native,
    resize_native,
    speckle_native,
    uniforms_native,
)
from wakeml.reporting.tables import Report, rows_csv, rows_markdown, write_report, write_text
from wakeml.scene import Scene
from wakeml.simulator import FIDELITY_PRESETS, SarSimulator, SimConfig
from wakeml.simulator.sea import field_pairs
from wakeml.simulator.wake import IntegralWakeSolver, RotatedWakeSolver, scene_offsets, ship_frame

Rows = list[dict[str, Any]]

FIGURE_ONE_SHIP = {"ship": "passenger_i", "ship_speed": 8.0, "heading": 45.0}
"""The seed's Figure 1 ship: Passenger Vessel I at 8 m/s, heading 45 deg."""


def fft_floor_work(simulator: SarSimulator) -> Callable[[], None]:
    """The FFTs one all-layer scene needs, on the simulator's grid and dtype, as a call to time:
    a complex inverse FFT per pair of sea fields (or lone field other than the elevation), a
    real one for the elevation, and the impulse response's forward and inverse transforms."""
    n, m = simulator.config.resolved_grid_size, simulator.config.output_size
    complex_dtype = torch.complex128 if simulator.dtype == torch.float64 else torch.complex64
    spectra = torch.randn(1, n, n, dtype=complex_dtype)
    field = torch.randn(1, n, n, dtype=simulator.dtype)
    half = torch.randn(1, m, m // 2 + 1, dtype=complex_dtype)
    sea_half = torch.randn(1, n, n // 2 + 1, dtype=complex_dtype)
    wanted = set(simulator.plan().sea_fields)
    synthesised = [p for p in field_pairs(simulator.config.radar) if set(p) <= wanted]
    complex_transforms = sum(p != ("elevation",) for p in synthesised)
    real_transforms = len(synthesised) - complex_transforms

    def work() -> None:
        for _ in range(complex_transforms):
            torch.fft.ifft2(spectra, norm="forward")
        for _ in range(real_transforms):
            torch.fft.irfft2(sea_half, s=(n, n), norm="forward")
        torch.fft.rfft2(field)
        torch.fft.irfft2(half, s=(m, m))

    return work


BATCH = 8
"""Scenes per call of the batched cost."""


def _is_heavy(config: SimConfig) -> bool:
    """A grid finer than ``standard``'s: a scene there costs ten of the others, and the quick
    bench times it over fewer repeats."""
    return config.resolved_grid_size > FIDELITY_PRESETS["standard"].grid_size


def bench_preset(
    preset: str, sim: dict[str, Any], scene: Scene, repeats: int, compiled: bool = True
) -> dict[str, Any]:
    """Cost of one scene (every layer, all three variants) for ``preset``, eager and (``compiled``)
    fused by ``sim.compile`` side by side, a batch's cost per scene, and where the time goes."""
    settings = {**sim, "fidelity": preset, "grid_size": None, "precision": None, "compile": False}
    config = SimConfig.from_mapping(settings)
    simulator = SarSimulator(config)
    seeds = iter(range(10**9))
    stage_times: dict[str, list[float]] = {}

    def one_scene(simulator: SarSimulator = simulator, record: bool = True) -> None:
        simulator.simulate(dataclasses.replace(scene, seed=next(seeds)))
        for stage, seconds in simulator.timings.items():
            if record:
                stage_times.setdefault(stage, []).append(seconds)

    heavy = _is_heavy(config)
    repeats = max(3, repeats // 5) if heavy else repeats
    cold_simulator = SarSimulator({**settings, "cache_size": 0})
    # Every column timed in turn: the scene, a batch, as many scenes a call each, the scene
    # uncached, its every-facet, native-off and compiled twins and the FFT floor.
    timed: dict[str, Callable[[], Any]] = {
        "warm": one_scene,
        "batch": lambda: simulator.simulate(
            [dataclasses.replace(scene, seed=next(seeds)) for _ in range(BATCH)]
        ),
        # The batch's fair baseline: the quickest of sums of BATCH calls, as long a time exposed
        # to the host's bursts as the batch, where a single call's quickest is its luckiest.
        "singles": lambda: [one_scene(record=False) for _ in range(BATCH)],
        "cold": lambda: cold_simulator.simulate(dataclasses.replace(scene, seed=1)),
        "floor": fft_floor_work(simulator),
    }
    if config.resolved_facet_table:
        direct_simulator = SarSimulator({**settings, "facet_table": 0})
        timed["every_facet"] = lambda: one_scene(direct_simulator, record=False)
    if config.native and (
        (config.radar.bunches and bunching_native.kernel_available())
        or speckle_native.kernel_available()
        or (config.resolved_facet_table and facet_table_native.kernel_available())
        or resize_native.kernel_available()
        or uniforms_native.kernel_available()
    ):
        tensor_simulator = SarSimulator({**settings, "native": False})
        timed["native_off"] = lambda: one_scene(tensor_simulator, record=False)
    first_call = math.nan
    if compiled:
        fused_simulator = SarSimulator({**settings, "compile": True})
        first_call = once_seconds(lambda: one_scene(fused_simulator, record=False))
        timed["fused"] = lambda: one_scene(fused_simulator, record=False)
        # A compiled stream simulates its batches so (its first one compiles the batch's kernels).
        timed["fused_batch"] = lambda: fused_simulator.simulate(
            [dataclasses.replace(scene, seed=next(seeds)) for _ in range(BATCH)]
        )
    quickest = quickest_interleaved(timed, repeats)
    warm, batch, cold, floor = (quickest[name] for name in ("warm", "batch", "cold", "floor"))
    singles = quickest["singles"]
    every_facet, fused = quickest.get("every_facet", math.nan), quickest.get("fused", math.nan)
    fused_batch = quickest.get("fused_batch", math.nan)
    native_off = quickest.get("native_off", math.nan)
    stages = {s: min(v) for s, v in stage_times.items()}
    return {
        "preset": preset,
        "grid": f"{config.resolved_grid_size}^2 @ {config.grid_spacing_m:.3f} m",
        "precision": str(config.dtype).replace("torch.", ""),
        "scene_ms": warm * 1e3,
        "every_facet_scene_ms": every_facet * 1e3,
        "native_off_scene_ms": native_off * 1e3,
        "compiled_scene_ms": fused * 1e3,
        "compile_first_call_s": first_call,
        f"batch_{BATCH}_ms_per_scene": batch / BATCH * 1e3,
        f"singles_{BATCH}_ms_per_scene": singles / BATCH * 1e3,
        f"compiled_batch_{BATCH}_ms_per_scene": fused_batch / BATCH * 1e3,
        "scene_uncached_ms": cold * 1e3,
        "fft_floor_ms": floor * 1e3,
        "ratio_to_fft": warm / floor,
        "compiled_ratio_to_fft": fused / floor,
        **{f"{s}_ms": t * 1e3 for s, t in stages.items()},
    }


def far_field_error(candidate: Tensor, exact: Tensor, simulator: SarSimulator, heading_deg: float) -> float:
    """Relative L2 (RMS) distance of two wake elevations 200-460 m behind the ship, inside the wedge."""
    dx, dy = scene_offsets(simulator.wake_grid, torch.float64)
    x_s, y_s = ship_frame(dx, dy, math.radians(heading_deg))
    r, angle = torch.hypot(x_s, y_s), torch.atan2(y_s.abs(), x_s)
    far = (r > 200.0) & (r < 460.0) & (angle < math.asin(1.0 / 3.0)) & (x_s > 0)
    return relative_l2(candidate.double()[far], exact.double()[far])


def bench_wake(
    preset: str, solver: str, sim: dict[str, Any], scene: Scene, repeats: int, **wake: Any
) -> dict[str, Any]:
    """One wake with ``solver`` on ``preset``'s grid: its cost cold and at a heading not seen before,
    its distance from the undamped integral, and full scenes with a cached wake and with a wake of
    a new heading, against the same scene with no ship."""
    settings = {**sim, "fidelity": preset, "grid_size": None, "precision": None}
    settings["wake"] = {**dict(sim.get("wake") or {}), "solver": solver, **wake}
    simulator = SarSimulator(settings)
    ship_scene = dataclasses.replace(scene, **FIGURE_ONE_SHIP)
    hull, speed = simulator.hull(ship_scene), ship_scene.ship_speed
    relax = simulator.config.radar.relaxation_rate
    headings = iter(ship_scene.heading + 0.37 * (i + 1) for i in range(10**6))
    rotated = isinstance(simulator.wake_solver, RotatedWakeSolver)

    def one_wake(heading: float = ship_scene.heading) -> dict[str, Tensor]:
        return simulator.wake_solver.solve(hull, speed, heading, simulator.wake_grid, relax)

    # The simulator's own solve, so the scenes below find it cached rather than solve it again
    # (for a rotated wake: the heading-0 solve and one rotation).
    start = time.perf_counter()
    cold_wake = simulator.wake(ship_scene)
    wake_s = time.perf_counter() - start
    # A direct solve costs the same at any heading: its new-heading cost is its cold cost.
    new_heading_s = (
        quickest_seconds(lambda: one_wake(next(headings)), max(1, repeats // 5)) if rotated else wake_s
    )
    if solver == "integral" and not rotated:
        error = 0.0  # it is the yardstick itself
    else:
        exact_solver = IntegralWakeSolver(oversampling=simulator.config.wake.integral_oversampling)
        exact = exact_solver.solve(hull, speed, ship_scene.heading, simulator.wake_grid, relax)["elevation"]
        error = far_field_error(cold_wake["elevation"], exact, simulator, ship_scene.heading)
    if _is_heavy(simulator.config):
        repeats = max(3, repeats // 5)
    seeds = iter(range(10**9))
    # The scenes timed in turn, so their ratio is measured side by side.
    timed: dict[str, Callable[[], Any]] = {
        "with_wake": lambda: simulator.simulate(dataclasses.replace(ship_scene, seed=next(seeds))),
        "without": lambda: simulator.simulate(dataclasses.replace(scene, seed=next(seeds))),
    }
    if rotated:
        timed["new_wake"] = lambda: simulator.simulate(
            dataclasses.replace(ship_scene, seed=next(seeds), heading=next(headings) % 360.0)
        )
    quickest = quickest_interleaved(timed, repeats)
    with_wake, without = quickest["with_wake"], quickest["without"]
    new_wake = quickest["new_wake"] if rotated else without + wake_s
    label = solver + (f" (pad {simulator.config.wake.fft_pad})" if solver == "fft" else "")
    return {
        "preset": preset,
        "solver": label + (", rotated" if rotated else ""),
        "wake_ms": wake_s * 1e3,
        "new_heading_ms": new_heading_s * 1e3,
        "far_field_error": error,
        "scene_with_cached_wake_ms": with_wake * 1e3,
        "scene_with_new_heading_ms": new_wake * 1e3,
        "scene_without_ship_ms": without * 1e3,
        "new_to_cached": new_wake / with_wake,
    }


def bench_wakes(presets: Sequence[str], sim: dict[str, Any], scene: Scene, repeats: int) -> Rows:
    """``bench_wake`` for each preset's own solver, and on the standard grid (when it is among
    ``presets``) the FFT solver solved per heading, with twice the padding, and the integral solver."""
    rows = []
    for preset in presets:
        solver = SimConfig.from_mapping({**sim, "fidelity": preset}).wake_solver
        rows.append(bench_wake(preset, solver, sim, scene, repeats))
    if "standard" in presets:
        rows.append(bench_wake("standard", "fft", sim, scene, repeats, rotate=False))
        rows.append(bench_wake("standard", "fft", sim, scene, repeats, rotate=False, fft_pad=8))
        rows.append(bench_wake("standard", "integral", sim, scene, repeats))
    return rows


def bench_denoisers(sim: dict[str, Any], scene: Scene, repeats: int, names: Sequence[str]) -> Rows:
    """The denoise stage per denoiser on the standard preset, and what resolving it by name costs.

    Components are resolved once, when a simulator is built, never per scene or pixel. The
    median is timed twice, side by side in the same rounds: with its C kernel (where this
    machine built it, ``wakeml.native``) and with ``native: false``, its tensor operations.
    """
    rows = []
    for name in names:
        try:
            plugins.resolve("denoiser", name)
        except ParameterError:
            continue  # not installed here (e.g. the wakeml-bm3d plugin)
        lookup = quickest_seconds(lambda n=name: plugins.build("denoiser", n), 50)
        package = plugins.resolve("denoiser", name).package
        variants = {name: {}}
        if name == "median":
            kernel = "C kernel" if median_native.kernel_available() else "tensors: no C kernel built"
            variants = {f"median ({kernel})": {}, "median (native: false)": {"native": False}}
        stages: dict[str, list[float]] = {label: [] for label in variants}
        timed = {}
        given = sim.get("components", {})
        for label, params in variants.items():
            components = {**given, name: {**given.get(name, {}), **params}}
            simulator = SarSimulator(
                {**sim, "fidelity": "standard", "denoiser": name, "components": components}
            )
            seeds = iter(range(10**9))

            def one(
                simulator: SarSimulator = simulator, stage: list[float] = stages[label], seeds: Any = seeds
            ) -> None:
                simulator.simulate(dataclasses.replace(scene, seed=next(seeds)), outputs=["denoised"])
                stage.append(simulator.timings["denoise"])

            timed[label] = one
        quickest_interleaved(timed, 2 if package != plugins.OWN_PACKAGE else repeats)
        rows += [
            {
                "denoiser": label,
                "package": package,
                "denoise_ms_per_scene": min(stage) * 1e3,
                "resolve_and_build_us": lookup * 1e6,
            }
            for label, stage in stages.items()
        ]
    return rows


def write_simulator(out_dir: Path, machine: str, presets: Rows, wakes: Rows, denoisers: Rows) -> Report:
    """The simulator section: simulator.md (every table), simulator.csv (the presets) and, when
    measured, wake.csv."""
    lines = simulator_lines(machine, presets, wakes, denoisers)
    report = write_report(out_dir / "simulator", lines, presets, machine)
    if not wakes:
        return report
    return report.with_files(write_text(out_dir / "wake.csv", rows_csv(wakes, machine=machine)))


def simulator_lines(machine: str, presets: Rows, wakes: Rows, denoisers: Rows) -> list[str]:
    """The simulator section as markdown tables, with the machine named."""
    lines = [f"Machine: {machine}", "", "Scenes without a ship:", "", *rows_markdown(presets)]
    lines += [
        "",
        "Every timed column of a row is timed in turn, a call of each per round, so a burst from another "
        "tenant falls on all of them alike and their ratios are side by side. "
        "scene_ms: one scene, every layer and all three variants, the quickest of the repeats (on a shared "
        "machine, the call its other tenants disturbed least), spectra cached "
        "(they depend on wind and incidence, not on the seed), every stage eager; every_facet_scene_ms: the "
        "same with sim.facet_table=0 (every pixel's facet evaluated, not read from the table); "
        "native_off_scene_ms: the same with sim.native=false (velocity bunching, the resize to the output "
        "and, in float32, the speckle's draws, their uniforms and the facet table's reads by torch, not "
        "their C kernels); "
        "compiled_scene_ms: the "
        "same with sim.compile=true (the per-pixel work fused by torch.compile), once compile_first_call_s "
        f"(compilation included, from the on-disk cache if an earlier process filled it) is paid; "
        f"batch_{BATCH}_ms_per_scene: {BATCH} scenes in one call, per scene (eager), and "
        f"compiled_batch_{BATCH}_ms_per_scene the same compiled; singles_{BATCH}_ms_per_scene: {BATCH} "
        "scenes a call each, timed together, per scene (the batch's baseline: the quickest of sums "
        f"of {BATCH}, as exposed to the host's bursts as the batch, where scene_ms is the luckiest "
        "single call); scene_uncached_ms: one "
        "scene with no cache; fft_floor_ms: the bare torch FFTs of that scene; *_ms per stage: where the "
        "eager time goes.",
    ]
    if wakes:
        lines += [
            "",
            "The seed's Figure 1 ship (Passenger Vessel I, 8 m/s, heading 45 deg):",
            "",
            *rows_markdown(wakes),
        ]
        lines += [
            "",
            "wake_ms: one wake, computed cold (rotated: the heading-0 solve, once per ship and speed, and one "
            "rotation); new_heading_ms: the wake of a heading not seen before (rotated: the heading-0 wake "
            "cached); far_field_error: relative RMS distance of its elevation from the undamped far-field "
            "integral on the same grid, 200-460 m behind the ship inside the wedge; scene_with_cached_wake_ms, "
            "scene_with_new_heading_ms and scene_without_ship_ms: full scenes (eager) with the wake cached, with "
            "a new heading each time (a direct solver: its scene without a ship plus one solve), and with no "
            "ship; new_to_cached: the ratio of the first two.",
        ]
    if denoisers:
        lines += ["", "Denoisers (standard preset, one 227 x 227 scene):", "", *rows_markdown(denoisers)]
        lines += [
            "",
            "denoise_ms_per_scene: the denoise stage (the filter and the resize to the output), the quickest of the "
            "repeats; the median's two rows timed in turn, its C kernel and its tensor operations (native: false); "
            "resolve_and_build_us: looking the "
            "component up by name in the registry and building it, which happens once per simulator.",
        ]
    return lines
