"""The internal grid: its wavenumbers, the band it carries and its azimuth margins (docs/physics.md §2.3)."""

import math
from collections.abc import Sequence

import torch
from torch import Tensor

from wakeml.physics import surface
from wakeml.physics.dispersion import angular_frequency
from wakeml.simulator.config import SimConfig
from wakeml.simulator.wake import WakeGrid


class SimGrid:
    """The n x n scene grid in the working dtype, and its extension in azimuth.

    Velocity bunching moves returns along azimuth, so when it is on the radar
    stages run on the scene continued by ``margin`` rows each side, and the layers
    are cropped back to the scene (docs/physics.md §4.4).

    Args:
        config: simulator settings.
        device: where the tensors live.

    Attributes:
        size, spacing: points per side and their spacing [m].
        dtype, device: the working precision and device.
        band: (k_min, k_max) [rad/m] carried without aliasing.
        dk: the wavenumber step 2 pi / L [rad/m].
        kx, ky, k, phi: wavenumber components, magnitude [rad/m] and direction [rad], (n, n).
        omega: deep-water angular frequency of each bin [rad/s].
        margin: azimuth rows added each side (0 without bunching).
        wake_grid: the grid wakes are solved on, margins included.
    """

    def __init__(self, config: SimConfig, device: torch.device):
        n, spacing, dtype = config.resolved_grid_size, config.grid_spacing_m, config.dtype
        self.size, self.spacing, self.dtype, self.device = n, spacing, dtype, device
        self.band = surface.carried_band(n, spacing)
        self.dk = 2.0 * math.pi / config.scene_size_m
        self.kx, self.ky = surface.wavenumber_grid(n, spacing, dtype=dtype, device=device)
        self.k = torch.hypot(self.kx, self.ky)
        self.phi = torch.atan2(self.ky, self.kx)
        self.omega = angular_frequency(self.k)
        self.margin = math.ceil(config.radar.bunching_margin_m / spacing) if config.radar.bunches else 0
        self.wake_grid = WakeGrid(n, spacing, dtype, str(device), self.margin)

    def extend(self, field: Tensor | Sequence[Tensor]) -> Tensor:
        """A periodic (B, n, n) field continued over the azimuth margins (dim 1).

        Given the field's scenes apart (a sequence of (b, n, n) parts), each is continued
        straight into the batch's extended grid: one copy, where joining them first was two.
        """
        parts = [field] if isinstance(field, Tensor) else list(field)
        m = self.margin
        if m == 0:
            return parts[0] if len(parts) == 1 else torch.cat(parts)
        rows = parts[0].shape[1]
        if m <= rows:
            first = parts[0]
            out = first.new_empty((sum(p.shape[0] for p in parts), rows + 2 * m, *first.shape[2:]))
            start = 0
            for part in parts:
                scenes = out[start : start + part.shape[0]]
                scenes[:, :m] = part[:, rows - m :]
                scenes[:, m : m + rows] = part
                scenes[:, m + rows :] = part[:, :m]
                start += part.shape[0]
            return out
        field = parts[0] if len(parts) == 1 else torch.cat(parts)
        reps = math.ceil(m / rows)
        tiled = torch.cat([field] * (2 * reps + 1), dim=1)
        start = reps * rows - m
        return tiled[:, start : start + rows + 2 * m]

    def crop(self, field: Tensor) -> Tensor:
        """The scene rows of a margin-extended field."""
        m = self.margin
        return field[:, m : field.shape[1] - m] if m else field
