"""Cost against error per fidelity preset and wake solver (part of ``python -m wakeml bench``).

Every configuration simulates the same ship scenes, and with ``sim.sea_draws=wavenumber``
the same sea, so each can be compared with the ``reference`` preset pixel by pixel. A row
gives the cost of a scene (the quickest of the repeats, the wake cached as a stream reuses it, and
the wake itself cold), on one thread and on all, and the error against the reference:
relative L2 error of the noise-free intensity (the NRCS after velocity bunching and the
radar's response, on the common output grid) and of the normalised image, and the wake's
half-angle (the median angle of its wave energy from the track) and transverse wavelength
read off the image.
"""

import math
from pathlib import Path
from typing import Any

import numpy as np
import torch

from wakeml.bench.metrics import mean_relative_l2
from wakeml.bench.settings import FidelitySettings
from wakeml.bench.timing import once_seconds, quickest_seconds, thread_count, torch_threads
from wakeml.bench.wake_measure import transverse_wavelength_m, wake_half_angle_deg
from wakeml.physics.constants import GRAVITY
from wakeml.reporting.plots import pyplot, save_figure
from wakeml.reporting.tables import Report, rows_markdown, write_report
from wakeml.scene import Scene
from wakeml.simulator import SarSimulator

CONFIGURATIONS: tuple[tuple[str, str], ...] = (
    ("fast", "fft"),
    ("standard", "fft"),
    ("standard", "integral"),
    ("reference", "integral"),
)
"""(preset, wake solver) pairs compared; the last is the yardstick."""

SCENES: tuple[Scene, ...] = (
    Scene(ship="passenger_i", ship_speed=8.0, heading=45.0, seed=11),
    Scene(ship="cargo_i", ship_speed=10.0, heading=120.0, seed=12),
    Scene(ship="tanker_ii", ship_speed=8.0, heading=300.0, seed=13),
)
"""Ships at moderate Froude numbers and three headings, wind 3 m/s, incidence 20 deg."""

RAY_PX: tuple[float, float] = (12.0, 100.0)
"""Stretch of the image, in output pixels from the ship, that the wake is read from."""


def comparison_simulator(
    preset: str, solver: str, sim: dict[str, Any], device: str = "cpu", **wake: Any
) -> SarSimulator:
    """``sim`` at ``preset`` with the ``solver`` wake (and any other ``wake`` keys), drawing the same
    sea on every grid (``sea_draws=wavenumber``), so that configurations differ in fidelity only."""
    wake = {**sim.get("wake", {}), **wake, "solver": solver}
    return SarSimulator({**sim, "fidelity": preset, "wake": wake, "sea_draws": "wavenumber"}, device=device)


def _cost_ms(
    preset: str, solver: str, sim: dict[str, Any], repeats: int, device: str = "cpu"
) -> dict[str, float]:
    """Scene (wake cached) and cold-wake cost [ms] on ``device`` (the current thread count on a CPU)."""
    scene = SCENES[0]
    timed = comparison_simulator(preset, solver, sim, device)

    def one() -> None:
        timed.simulate([scene])
        if device.startswith("cuda"):  # kernels run asynchronously: wait for them
            torch.cuda.synchronize(device)

    cold = once_seconds(one)  # the wake is computed here, once
    warm = quickest_seconds(one, repeats)
    return {"scene_ms": 1e3 * warm, "cold_wake_scene_ms": 1e3 * cold}


def gpu_label() -> str | None:
    """``cuda`` when a CUDA device is present (its costs get a ``_gpu`` column), else None."""
    return "cuda" if torch.cuda.is_available() else None


def wake_readings(layers: dict[str, torch.Tensor]) -> tuple[list[float], list[float]]:
    """Cusp half-angles [deg] and transverse wavelengths [m] read off each scene's image."""
    pixel = float(layers["pixel_spacing_m"])
    angles, wavelengths = [], []
    for index, scene in enumerate(SCENES):
        image = layers["image"][index].double().cpu().numpy()
        angles.append(wake_half_angle_deg(image, scene.heading, RAY_PX))
        wavelengths.append(transverse_wavelength_m(image, scene.heading, pixel, RAY_PX))
    return angles, wavelengths


def bench_fidelity(
    sim: dict[str, Any], repeats: int, threads: list[int | None], gpu: str | None = None
) -> list[dict[str, Any]]:
    """One row per (preset, solver): costs on each thread count (and on ``gpu``), errors against the reference.

    Args:
        sim: simulator settings the configurations override.
        repeats: timed repeats per cost (the quickest is kept).
        threads: CPU thread counts timed (None: all of torch's).
        gpu: a CUDA device to time as well (``gpu_label()``), or None.
    """
    outputs = {}
    for preset, solver in CONFIGURATIONS:
        outputs[(preset, solver)] = comparison_simulator(preset, solver, sim).simulate(list(SCENES))
    reference = outputs[CONFIGURATIONS[-1]]
    ref_angles, ref_wavelengths = wake_readings(reference)
    # Deep-water transverse wavelength 2 pi U^2 / g [m]: the wave whose phase speed is U (S1, k << k_m).
    kelvin = [2.0 * math.pi * s.ship_speed**2 / GRAVITY for s in SCENES]
    rows = []
    for preset, solver in CONFIGURATIONS:
        row: dict[str, Any] = {"preset": preset, "solver": solver}
        for count in threads:
            label = "1t" if count == 1 else f"{thread_count(count)}t"
            with torch_threads(count):
                for key, value in _cost_ms(preset, solver, sim, repeats).items():
                    row[f"{key}_{label}"] = value
        if gpu:
            for key, value in _cost_ms(preset, solver, sim, repeats, gpu).items():
                row[f"{key}_gpu"] = value
        layers = outputs[(preset, solver)]
        angles, wavelengths = wake_readings(layers)
        row["intensity_error"] = mean_relative_l2(layers["intensity"], reference["intensity"])
        row["image_error"] = mean_relative_l2(layers["image"], reference["image"])
        row["half_angle_deg"] = float(np.mean(angles))
        row["half_angle_error_deg"] = float(np.mean(np.abs(np.subtract(angles, ref_angles))))
        row["wavelength_error"] = float(
            np.mean(np.abs(np.subtract(wavelengths, ref_wavelengths)) / np.asarray(ref_wavelengths))
        )
        row["wavelength_vs_kelvin"] = float(np.mean(np.asarray(wavelengths) / np.asarray(kelvin)))
        rows.append(row)
    return rows


def write_fidelity(settings: FidelitySettings, sim: dict[str, Any], out_dir: Path, machine: str) -> Report:
    """Cost against error per preset and solver: fidelity.md, fidelity.csv and fidelity.png.

    Args:
        settings: the section.
        sim: simulator settings the configurations override.
        out_dir: the folder written.
        machine: what the measurements run on.
    """
    gpu = gpu_label() if settings.gpu else None
    rows = bench_fidelity(sim, settings.repeats, list(settings.threads), gpu)
    report = write_report(out_dir / "fidelity", fidelity_lines(rows, machine), rows, machine)
    note = "fidelity: no CUDA device here, so no _gpu columns" if settings.gpu and gpu is None else ""
    return report.with_files(plot_cost_error(rows, out_dir / "fidelity.png", machine), note=note)


def fidelity_lines(rows: list[dict[str, Any]], machine: str) -> list[str]:
    """The markdown report of the fidelity rows."""
    ships = ", ".join(f"{s.ship} {s.ship_speed:g} m/s heading {s.heading:g} deg" for s in SCENES)
    return [
        f"Machine: {machine}",
        "",
        f"Cost against error, the same {len(SCENES)} scenes and seas in every configuration ({ships}; "
        "wind 3 m/s, incidence 20 deg):",
        "",
        *rows_markdown(rows),
        "",
        "scene_ms_*: one scene with every layer, its wake cached (the quickest of the repeats); cold_wake_scene_ms_*: "
        "the first scene, wake computed; 1t: one thread, Nt: all N, gpu: on the CUDA device when present. intensity_error, image_error: relative L2 "
        "error against reference/integral of the noise-free intensity (the NRCS after velocity bunching and "
        "the response, on the output grid) and of the normalised image, mean over scenes. half_angle_deg: the "
        "wake's half-angle read off the image, the median angle of its wave energy from the track (Kelvin's "
        "cusps: 19.47 deg in deep water; velocity bunching shears the imaged wedge); "
        "half_angle_error_deg and wavelength_error: the readings' distance from the reference's; "
        "wavelength_vs_kelvin: the transverse wavelength read off the image over 2 pi U^2 / g.",
    ]


def plot_cost_error(rows: list[dict[str, Any]], path: Path, machine: str) -> Path:
    """Scene cost (one thread) against image error, one point per preset and solver."""
    plt = pyplot()
    cost_key = next(k for k in rows[0] if k.startswith("scene_ms_"))
    reference = rows[-1]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    for number, row in enumerate(rows[:-1]):  # the reference is the yardstick: its error is 0
        cost, error = float(row[cost_key]), float(row["image_error"])
        ax.scatter(cost, error, s=40)
        ax.annotate(
            f"{row['preset']} / {row['solver']}",
            (cost, error),
            textcoords="offset points",
            xytext=(6, 6 if number % 2 == 0 else -12),
            fontsize=8,
        )
    ax.axvline(float(reference[cost_key]), color="0.5", linestyle="--", linewidth=1)
    ax.annotate(
        f"{reference['preset']} / {reference['solver']}: the yardstick",
        (float(reference[cost_key]), ax.get_ylim()[0]),
        textcoords="offset points",
        xytext=(-4, 8),
        rotation=90,
        fontsize=8,
        ha="right",
        va="bottom",
    )
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_xlabel(f"cost of a scene, wake cached [ms] ({cost_key.rsplit('_', 1)[-1]})")
    ax.set_ylabel("relative error of the image against reference")
    ax.set_title("Cost against error per preset and wake solver", fontsize=10)
    ax.text(0.99, 0.99, machine, transform=ax.transAxes, fontsize=6, color="0.4", ha="right", va="top")
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path, dpi=120)
