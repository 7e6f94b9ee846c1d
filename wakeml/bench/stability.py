"""Numerical stability at the corners of the parameter ranges, in float32 against float64.

Every combination of the extremes (lowest and highest wind, ship speed, incidence and
fetch; a ship heading along ground range and along azimuth; the smallest and the largest
ship) is simulated in both precisions. A row says whether every layer is finite and
non-negative, and how far float32 is from float64 (relative L2 distance, worst layer).
"""

import itertools
from pathlib import Path
from typing import Any

import torch

from wakeml.bench.metrics import relative_l2
from wakeml.reporting.tables import Report, rows_markdown, write_report
from wakeml.scene import SCENE_RANGES, Scene
from wakeml.ships import SHIPS
from wakeml.simulator import LAYERS, SarSimulator

FETCHES_M: tuple[float, float] = (1e3, 2e5)
"""The ends of ``sim.fetch_m``'s range [m]."""
HEADINGS_DEG: tuple[float, float] = (0.0, 90.0)
"""Grazing headings: along ground range (+x) and along azimuth (+y)."""
FLOAT32_TOLERANCE = 5e-4
"""Relative L2 distance float32 may have from float64, per layer. Measured: the NRCS within 1e-6;
the intensity up to 2e-4 where velocity bunching moves a 30 m/s tanker's wake return on a 1 m/s
sea (float32 positions), and 3.9e-4 for a 17 m/s fishing vessel's rotated wake at 50 deg, whose
fields agree to 1e-7 but whose displaced returns, 44 cells at R/V = 110 s, land on float32
positions; 3e-5 elsewhere. Also what two float32 computations of a layer (compiled or not, CPU
or GPU) may differ by."""

SMALLEST_SHIP = min(SHIPS.values(), key=lambda ship: ship.length).key
LARGEST_SHIP = max(SHIPS.values(), key=lambda ship: ship.length).key
COMPARED_LAYERS = tuple(name for name in LAYERS if name != "sea_elevation")
"""Layers whose float32 distance from float64 is reported (a flat sea's elevation can flush to 0 in float32)."""


def corner_scenes() -> list[Scene]:
    """Every combination of the extremes except fetch (a simulator setting)."""
    return [
        Scene(ship=ship, ship_speed=speed, heading=heading, wind_speed=wind, incidence=incidence, seed=7)
        for ship, speed, heading, wind, incidence in itertools.product(
            (SMALLEST_SHIP, LARGEST_SHIP),
            (1.0, SCENE_RANGES["ship_speed"][1]),
            HEADINGS_DEG,
            SCENE_RANGES["wind_speed"][:2],
            SCENE_RANGES["incidence"][:2],
        )
    ]


def stability_rows(sim: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per corner: its values, whether all is finite, the worst float32 distance."""
    rows = []
    scenes = corner_scenes()
    for fetch in FETCHES_M:
        layers = {
            precision: SarSimulator({**sim, "precision": precision, "fetch_m": fetch}).simulate(scenes)
            for precision in ("float32", "float64")
        }
        for index, scene in enumerate(scenes):
            finite = all(
                bool(torch.isfinite(out[name][index]).all())
                and (name.endswith("elevation") or bool((out[name][index] >= 0).all()))
                for out in layers.values()
                for name in COMPARED_LAYERS
            )
            distances = {
                name: relative_l2(layers["float32"][name][index], layers["float64"][name][index])
                for name in COMPARED_LAYERS
            }
            worst = max(distances, key=distances.__getitem__)
            rows.append(
                {
                    "ship": scene.ship,
                    "ship_speed": scene.ship_speed,
                    "heading": scene.heading,
                    "wind_speed": scene.wind_speed,
                    "incidence": scene.incidence,
                    "fetch_m": fetch,
                    "finite_and_non_negative": finite,
                    "float32_distance": distances[worst],
                    "worst_layer": worst,
                    "image_distance": distances["image"],
                }
            )
    return rows


def write_stability(rows: list[dict[str, Any]], out_dir: Path, machine: str, fidelity: str) -> Report:
    """The corner table as stability.md (worst corners first) and stability.csv; its text is the summary."""
    ordered = sorted(rows, key=lambda row: -row["float32_distance"])
    failed = sum(not row["finite_and_non_negative"] for row in rows)
    lines = [
        f"Machine: {machine}",
        "",
        f"Every corner of the parameter ranges ({len(rows)} scenes, `{fidelity}` preset), float32 against "
        f"float64: {len(rows) - failed} of {len(rows)} finite and non-negative in both; worst relative L2 "
        f"distance of float32 from float64 {ordered[0]['float32_distance']:.2g} "
        f"({ordered[0]['worst_layer']}). Worst first:",
        "",
        *rows_markdown(ordered),
    ]
    return write_report(out_dir / "stability", lines, rows, machine, echo=3)
