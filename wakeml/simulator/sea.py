"""The ``sea`` stage: FFT synthesis of the sea fields, and the wake added to them (docs/physics.md §2.3).

One set of random amplitudes per scene gives every field; two real fields come
from one complex inverse FFT. The per-wind amplitude scales and the per-incidence
transfer functions do not depend on the seed and are cached.
"""

import math
from typing import Any

import torch
from torch import Tensor

from wakeml.physics import radar, surface
from wakeml.physics.counter_normals import wavenumber_normals
from wakeml.plugins.contracts import OmnidirectionalSpectrum, Spreading
from wakeml.scene import Scene
from wakeml.seeds import SEA_STREAM, derive_seed
from wakeml.simulator.batch import SceneBatch, generator, stack
from wakeml.simulator.cache import LruCache
from wakeml.simulator.config import RadarConfig, SimConfig
from wakeml.simulator.grid import SimGrid


def field_pairs(radar_cfg: RadarConfig) -> tuple[tuple[str, ...], ...]:
    """The sea fields synthesised together, one inverse FFT each; only those the radar uses.

    The pairs are fixed by the settings, so a field is bitwise the same whatever
    else is requested with it.
    """
    dynamic = tuple(
        name
        for name, on in (
            ("hydrodynamic", radar_cfg.hydrodynamic_modulation),
            ("radial_velocity", radar_cfg.bunches),
        )
        if on
    )
    return tuple(p for p in (("slope_x", "slope_y"), dynamic, ("elevation",)) if p)


class SeaSynthesis:
    """Sea fields of a batch of scenes on the internal grid (S13-S17).

    Args:
        config: simulator settings.
        grid: the internal grid.
        spectrum, spreading: the sea's components.
        cache: where the seed-independent spectra and transfer functions are kept.
    """

    def __init__(
        self,
        config: SimConfig,
        grid: SimGrid,
        spectrum: OmnidirectionalSpectrum,
        spreading: Spreading,
        cache: LruCache[Any],
    ):
        self.grid = grid
        self.spectrum = spectrum
        self.spreading = spreading
        self.cache = cache
        self.sea_draws = config.sea_draws
        self.dtype, self.device = grid.dtype, grid.device
        self.fetch = torch.tensor(config.fetch_m, dtype=self.dtype, device=self.device)
        self.field_pairs = field_pairs(config.radar)
        self._slope_tf = surface.slope_transfer(grid.kx, grid.ky)
        self._hydro_tf = radar.hydrodynamic_mtf(grid.kx, grid.ky, grid.omega, config.radar.relaxation_rate)

    def __call__(self, batch: SceneBatch, fields: tuple[str, ...]) -> list[dict[str, Tensor]]:
        """The requested ``fields`` of each scene, each (1, n, n), a dict per scene.

        Synthesised one scene at a time, like ``wakeml.simulator.kernels.scene_by_scene``: a
        batch's complex grids stream through memory where one scene's mostly stay in cache
        (at ``standard``, a batch of 8 cost 1.3 times a single scene per scene). The caller
        joins them, so that continuing them over the margins is the one copy into the batch.
        """
        if not fields:
            return [{} for _ in batch.scenes]
        return [self._synthesised([scene], fields) for scene in batch.scenes]

    def _synthesised(self, scenes: list[Scene], fields: tuple[str, ...]) -> dict[str, Tensor]:
        """The requested ``fields`` of ``scenes``, each (len(scenes), n, n)."""
        n = self.grid.size
        half_scale = stack([self._half_amplitude_scale(s) for s in scenes])
        # float32 normals in every precision: the same seed gives the same sea in float32 and float64.
        if self.sea_draws == "wavenumber":
            draws = [wavenumber_normals(derive_seed(s.seed, SEA_STREAM), 2, n, self.device) for s in scenes]
        else:
            draws = [
                torch.randn(
                    (2, n, n),
                    generator=generator(s.seed, SEA_STREAM, self.device),
                    dtype=torch.float32,
                    device=self.device,
                )
                for s in scenes
            ]
        normals = (draws[0][None] if len(draws) == 1 else torch.stack(draws)).to(self.dtype)
        amplitudes = surface.scaled_complex_gaussian(normals, half_scale)
        requested = [pair for pair in self.field_pairs if set(pair) <= set(fields)]
        # conj(Z(-k)), resolved once here for every pair's product and the elevation's transform.
        mirrored_conj = (
            surface.mirror(amplitudes).conj_physical_() if any(map(_uses_mirror, requested)) else None
        )
        out: dict[str, Tensor] = {}
        for pair in requested:
            if not _uses_mirror(pair):
                transfer = stack([self._transfer(pair[0], s.incidence) for s in scenes])
                out[pair[0]] = torch.fft.ifft2(amplitudes * transfer, norm="forward").real
                continue
            assert mirrored_conj is not None
            if pair == ("elevation",):
                out["elevation"] = surface.real_field(amplitudes, mirrored_conj)
                continue
            parts = [self._pair_transfer(pair, s.incidence) for s in scenes]
            pair_transfer = (stack([p for p, _ in parts]), stack([q for _, q in parts]))
            out.update(
                zip(pair, surface.paired_fields(amplitudes, mirrored_conj, pair_transfer), strict=True)
            )
        return out

    def _transfer(self, name: str, incidence_deg: float) -> Tensor:
        """Per-bin transfer function of sea field ``name`` (S17, R8, R10)."""
        if name == "elevation":
            return torch.ones_like(self._slope_tf[0])
        if name == "slope_x":
            return self._slope_tf[0]
        if name == "slope_y":
            return self._slope_tf[1]
        if name == "hydrodynamic":
            return self._hydro_tf
        theta = torch.tensor(math.radians(incidence_deg), dtype=self.dtype, device=self.device)
        return radar.radial_velocity_transfer(self.grid.kx, self.grid.ky, self.grid.omega, theta)

    def _pair_transfer(self, pair: tuple[str, ...], incidence_deg: float) -> tuple[Tensor, Tensor]:
        def build() -> tuple[Tensor, Tensor]:
            first, second = (self._transfer(name, incidence_deg) for name in pair)
            return surface.pair_transfer(first, second)

        depends_on_incidence = "radial_velocity" in pair
        return self.cache.get(("pair", *pair, incidence_deg if depends_on_incidence else None), build)

    def _half_amplitude_scale(self, scene: Scene) -> Tensor:
        """``amplitude_scale`` / sqrt(2), the factor of the complex normals, cached per wind."""
        key = ("half_scale", scene.wind_speed, scene.wind_dir)
        return self.cache.get(key, lambda: self.amplitude_scale(scene) * math.sqrt(0.5))

    def amplitude_scale(self, scene: Scene) -> Tensor:
        """sqrt(2 Psi dk^2) [m] of every bin for the scene's wind (S14), cached per wind."""

        def build() -> Tensor:
            grid = self.grid
            wind = torch.tensor(scene.wind_speed, dtype=self.dtype, device=self.device)
            k_peak = self.spectrum.peak_wavenumber(wind, self.fetch)
            omni = self.spectrum(grid.k, wind, self.fetch)
            spread = self.spreading(grid.phi - math.radians(scene.wind_dir), grid.k, k_peak, wind)
            psi = surface.directional_spectrum(grid.kx, grid.ky, omni, spread, grid.band)
            return surface.amplitude_scale(psi, grid.dk)

        return self.cache.get(("spectrum", scene.wind_speed, scene.wind_dir), build)


def _uses_mirror(pair: tuple[str, ...]) -> bool:
    """Whether a synthesis reads conj(Z(-k)): a pair's product, or the elevation's real transform
    (a lone field other than the elevation takes a complex transform of Z alone)."""
    return len(pair) == 2 or pair == ("elevation",)


def add_wake(sea: dict[str, Tensor], wake: dict[str, Tensor], incidence: Tensor) -> dict[str, Tensor]:
    """Linear superposition of the wake on the sea fields the radar reads (docs/physics.md §3.6).

    Args:
        sea: the sea's fields on the margin-extended grid.
        wake: the wake's fields (``wakeml.simulator.wake.WAKE_FIELDS``), same grid.
        incidence: theta [rad], (B, 1, 1).
    """
    out = dict(sea)
    for name in ("slope_x", "slope_y", "hydrodynamic"):
        if name in out:
            out[name] = out[name] + wake[name]
    if "radial_velocity" in out:
        # u_r = w cos(theta) - u_y sin(theta) (R10), with the wake's own orbital velocities.
        radial = wake["vertical_velocity"] * torch.cos(incidence) - wake["range_velocity"] * torch.sin(
            incidence
        )
        out["radial_velocity"] = out["radial_velocity"] + radial
    return out
