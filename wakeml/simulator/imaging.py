"""The ``intensity``, ``speckle`` and ``normalise`` stages: from NRCS to images (docs/physics.md §4.4-6).

``intensity`` is relative to the scene's mean noise-free NRCS of the open sea, so
that a pixel of average return is 1 and eq. (2) compresses the bright half
logarithmically, as the seed's normalisation intends (on a raw NRCS, far below 1,
it never would).
"""

import torch
from torch import Tensor

from wakeml.physics import bunching, bunching_native, radar, resolution
from wakeml.physics.normalize import normalise_image
from wakeml.scene import Scene
from wakeml.seeds import SPECKLE_STREAM, THERMAL_NOISE_STREAM
from wakeml.simulator.batch import generator
from wakeml.simulator.config import RadarConfig, SimConfig
from wakeml.simulator.grid import SimGrid
from wakeml.simulator.kernels import fused, scene_by_scene
from wakeml.simulator.plan import NORMALISED


def range_to_velocity(radar_cfg: RadarConfig, incidence: Tensor) -> Tensor:
    """beta = R/V [s] of each scene (R1), or the fixed ``sim.radar.range_to_velocity_s``."""
    fixed = radar_cfg.range_to_velocity_s
    if fixed is not None:
        return torch.full_like(incidence, fixed)
    return radar.range_to_velocity_ratio(radar_cfg.altitude_m, radar_cfg.platform_velocity, incidence)


class Imaging:
    """Velocity bunching, the impulse response and resampling to the noise grid (R12, §4.5).

    Bunching runs by its C kernel (``wakeml.physics.bunching_native``) under ``sim.native``
    where the kernel was built, else as tensor operations, fused under ``sim.compile``.

    Args:
        config: simulator settings.
        grid: the internal grid, whose margins bunching runs over.
    """

    def __init__(self, config: SimConfig, grid: SimGrid):
        self.grid = grid
        self.resolution_m = (config.radar.resolution_az_m, config.radar.resolution_rg_m)
        self.noise_size = config.noise_size
        self.native = config.native
        self._bunch = fused(bunching.velocity_bunching, config.compile)

    def __call__(
        self,
        nrcs: Tensor,
        sea: dict[str, Tensor],
        beta: Tensor,
        wake_elevation: Tensor | None,
        echo: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """Bunch on the margin-extended grid, crop the scene, apply the response and resample.

        Args:
            nrcs: sigma0 on the margin-extended grid, (B, rows, n).
            sea: the sea fields there; ``radial_velocity`` [m/s] if bunching is on.
            beta: R/V [s], (B, 1, 1).
            wake_elevation: the wake's elevation on the scene grid [m], or None without ships.
            echo: the ships' own resolved return on the noise grid (B, m, m) [NRCS], or None
                (``wakeml.simulator.ship.ShipEcho``: shifted and resolved already).

        Returns:
            The intensity (B, m, m) on the noise grid (``sim.noise_grid``) relative to
            ``reference``, and the reference NRCS (B, 1, 1).
        """
        spacing = self.grid.spacing
        bunched = nrcs
        if "radial_velocity" in sea:
            shift = bunching.azimuth_displacement(beta, sea["radial_velocity"])
            if self.native and bunching_native.applies(nrcs, shift):
                # Its own loop, row by row: nothing left for sim.compile to fuse.
                bunched = bunching_native.native_velocity_bunching(nrcs, shift, spacing)
            else:
                bunched = scene_by_scene(self._bunch, nrcs.shape[0], nrcs, shift, spacing)
        bunched = self.grid.crop(bunched)
        resolved = resolution.resolve_and_resample(bunched, spacing, *self.resolution_m, self.noise_size)
        if echo is not None:
            resolved = resolved + echo
        # The response and the band limit ring slightly below zero next to dark cells.
        resolved = resolved.clamp_min(0.0)
        reference = sea_reference(self.grid.crop(nrcs), wake_elevation)
        return resolved / reference, reference


def sea_reference(nrcs: Tensor, wake_elevation: Tensor | None) -> Tensor:
    """Mean NRCS of the open sea of each scene, (B, 1, 1), in the dtype of ``nrcs``.

    Pixels where the wake's elevation exceeds 1 % of its peak are left out, so a wake
    does not shift the background level (if that leaves under 10 % of the scene, all
    pixels count). One reduction per scene, in float64, so a scene's scale does not
    depend on its batch.
    """
    means = []
    for i, scene in enumerate(nrcs):
        values = scene.double()
        sea, count = None, 0
        if wake_elevation is not None:
            wake = wake_elevation[i].abs()
            peak = float(wake.max())
            sea = wake <= 0.01 * peak
            count = int(sea.sum())
        if sea is not None and peak > 0 and count >= 0.1 * sea.numel():
            means.append(torch.where(sea, values, 0.0).sum() / count)
        else:
            means.append(values.mean())
    reference = torch.stack(means).to(nrcs.dtype).reshape(-1, 1, 1)
    return reference.clamp_min(torch.finfo(nrcs.dtype).tiny)


def speckle_generators(scenes: list[Scene], device: torch.device) -> list[torch.Generator]:
    """One speckle generator per scene, so a scene's noise does not depend on its batch (§5)."""
    return [generator(s.seed, SPECKLE_STREAM, device) for s in scenes]


def noise_generators(scenes: list[Scene], device: torch.device) -> list[torch.Generator]:
    """One thermal-noise generator per scene, apart from its speckle's (§5)."""
    return [generator(s.seed, THERMAL_NOISE_STREAM, device) for s in scenes]


def normalise(layers: dict[str, Tensor], outputs: tuple[str, ...]) -> dict[str, Tensor]:
    """Each normalised variant in ``outputs``, by eq. (1)-(2) of its source layer in ``layers``."""
    return {
        variant: normalise_image(layers[source])
        for variant, source in NORMALISED.items()
        if variant in outputs
    }
