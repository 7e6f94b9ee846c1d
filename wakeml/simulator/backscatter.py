"""The ``nrcs`` stage: facet (tilt) NRCS times the hydrodynamic modulation (docs/physics.md §4.1-4.3).

The smooth per-pixel functions of the facet model (the scattering coefficients of
the local incidence, the spectrum at Bragg wavenumbers) are tabulated once and
read back by linear interpolation (errors < 1e-6 relative).
"""

import math
from collections.abc import Callable
from typing import Any

import torch
from torch import Tensor

from wakeml.physics import facet_table_native, radar
from wakeml.physics.breaking_zones import BREAKING_ZONE_TILT_RAD, breaking_zone_tilt_factor, breaking_zones
from wakeml.physics.facet_table import mixed_nrcs, nrcs_from_table
from wakeml.physics.interpolate import UniformTable
from wakeml.physics.spreading import opposed_sum
from wakeml.plugins.contracts import OmnidirectionalSpectrum, Spreading
from wakeml.scene import Scene
from wakeml.simulator.batch import SceneBatch, stack
from wakeml.simulator.cache import LruCache
from wakeml.simulator.config import SimConfig
from wakeml.simulator.kernels import fused, scene_by_scene

TABLE_POINTS = 2048
"""Samples of each interpolation table."""


class Backscatter:
    """NRCS of a batch of scenes from their sea (and wake) fields (R4-R8).

    Args:
        config: simulator settings.
        spectrum, spreading: the sea's components.
        cache: where the per-wind Bragg spectra are kept.
        device: where the physics runs.
        resolved_k_max: the shortest wave the grid resolves [rad/m]; the unresolved tilt
            (``sim.radar.unresolved_tilt``) is that of the waves from here to k_B / N.

    Attributes:
        k_e: the radar wavenumber [rad/m].
    """

    def __init__(
        self,
        config: SimConfig,
        spectrum: OmnidirectionalSpectrum,
        spreading: Spreading,
        cache: LruCache[Any],
        device: torch.device,
        resolved_k_max: float = math.inf,
    ):
        radar_cfg = config.radar
        self.unresolved_tilt = radar_cfg.unresolved_tilt
        self.tilt_cutoff_ratio = radar_cfg.tilt_cutoff_ratio
        self.breaking_zones = radar_cfg.breaking_zones
        self.resolved_k_max = resolved_k_max
        self.spectrum = spectrum
        self.spreading = spreading
        self.cache = cache
        self.dtype, self.device = config.dtype, device
        self.fetch = torch.tensor(config.fetch_m, dtype=self.dtype, device=device)
        self.k_e = radar.radar_wavenumber(radar_cfg.frequency_hz)
        self.min_local_incidence = math.radians(radar_cfg.min_local_incidence_deg)
        cos_high = math.cos(self.min_local_incidence)
        cos_grid = torch.linspace(0.0, cos_high, TABLE_POINTS, dtype=torch.float64)
        terms = radar.coefficient_terms(torch.acos(cos_grid), radar_cfg.permittivity, radar_cfg.polarisation)
        self._coefficients = UniformTable(
            0.0, cos_high / (TABLE_POINTS - 1), torch.stack(terms).to(self.dtype).to(device)
        )
        low = math.log(2.0 * self.k_e * math.sin(self.min_local_incidence))
        high = math.log(2.0 * self.k_e)
        self._bragg_log_k = (low, (high - low) / (TABLE_POINTS - 1))
        self.facet_table = config.resolved_facet_table
        self._pixels = fused(self._facet_pixels, config.compile)
        self._tables = fused(self._facet_tables, config.compile)
        self.native = config.native
        if self.native and self.facet_table and self.dtype == torch.float32 and device.type == "cpu":
            # Built (or loaded) and checked now, not inside the first scene's timings.
            facet_table_native.kernel_available()
        self._table_reads = fused(nrcs_from_table, config.compile)

    def __call__(
        self, batch: SceneBatch, sea: dict[str, Tensor], bragg_damping: Tensor | None = None
    ) -> Tensor:
        """sigma0 (B, rows, n), linear, on the grid of the ``sea`` fields.

        Args:
            batch: the scenes.
            sea: their fields (slopes, and the hydrodynamic modulation if it is on).
            bragg_damping: the fraction of the Bragg spectrum removed in each cell (the
                turbulent wake, ``wakeml.simulator.ship``), or None.
        """
        log_spectra = stack([self._bragg_log_spectrum(s.wind_speed) for s in batch.scenes])
        offsets = (
            (3.0 * stack([self._unresolved_slope_variances(s) for s in batch.scenes])).sqrt()
            if self.unresolved_tilt
            else None
        )
        zones = stack([self._breaking_zones(s) for s in batch.scenes]) if self.breaking_zones else None
        if self.facet_table:
            # The batch's tables in one pass of a few hundred small ops (each scene's own values:
            # the work is per node), then the reads and the rest per pixel, scene by scene.
            tables = self._tables(
                batch.incidence,
                sea["slope_x"],
                sea["slope_y"],
                batch.wind_speed,
                batch.wind_dir,
                log_spectra,
                offsets,
                zones,
            )
            reads = (sea["slope_x"], sea["slope_y"], *tables, sea.get("hydrodynamic"), zones, bragg_damping)
            if self.native and facet_table_native.applies(*reads):
                # One loop over the batch's pixels: nothing left for sim.compile to fuse.
                return facet_table_native.native_nrcs_from_table(*reads)
            return scene_by_scene(self._table_reads, len(batch.scenes), *reads)
        return scene_by_scene(
            self._pixels,
            len(batch.scenes),
            batch.incidence,
            sea["slope_x"],
            sea["slope_y"],
            sea.get("hydrodynamic"),
            batch.wind_speed,
            batch.wind_dir,
            log_spectra,
            offsets,
            zones,
            bragg_damping,
        )

    def _facet_pixels(
        self,
        incidence: Tensor,
        slope_x: Tensor,
        slope_y: Tensor,
        hydrodynamic: Tensor | None,
        wind: Tensor,
        wind_dir: Tensor,
        log_spectra: Tensor,
        offsets: Tensor | None,
        zones: Tensor | None = None,
        bragg_damping: Tensor | None = None,
    ) -> Tensor:
        """sigma0 with the facets' returns evaluated at every pixel (``sim.facet_table`` 0): tensors
        in, sigma0 out (fused by ``sim.compile``). The turbulent damping, the breaking zones'
        share and the hydrodynamic modulation then act per pixel (``wakeml.physics.facet_table.mixed_nrcs``).

        Args:
            incidence, wind, wind_dir: theta [rad], U10 [m/s], the wind's direction [rad], (B, 1, 1).
            slope_x, slope_y, hydrodynamic: the sea's fields (B, rows, n); hydrodynamic may be None.
            log_spectra: ln S(k) of each scene on the Bragg table's wavenumbers, (B, TABLE_POINTS).
            offsets: sqrt(3) times the unresolved slopes' deviations (B, 2, 1), or None.
            zones: the breaking zones' (q, r) (B, 2, 1) (R16), or None.
            bragg_damping: the fraction of the Bragg spectrum removed (B, rows, n), or None.
        """
        tilt_factor = None if zones is None else zones[:, 1:2]
        parts = self._facet_returns(
            incidence, slope_x, slope_y, wind, wind_dir, log_spectra, offsets, tilt_factor
        )
        return mixed_nrcs(parts, zones, bragg_damping, hydrodynamic)

    def _facet_tables(
        self,
        incidence: Tensor,
        slope_x: Tensor,
        slope_y: Tensor,
        wind: Tensor,
        wind_dir: Tensor,
        log_spectra: Tensor,
        offsets: Tensor | None,
        zones: Tensor | None,
    ) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """The logarithm of the facets' returns on a table over each scene's slopes (R6), and
        where its nodes lie (fused by ``sim.compile``).

        A facet's returns depend on the pixel through its two slopes only; the rest is the
        scene's (wind, look, incidence). So they are evaluated on ``sim.facet_table``^2
        nodes spanning the scene's own slope extents (no cache, so a scene does not depend on
        what came before it), and read back by bilinear interpolation of their logarithm,
        which the tilt makes nearly linear in the slope (``wakeml.physics.facet_table``, by its C
        kernel under ``sim.native``). A batch's tables are
        made in one go: each node's values are its scene's alone.

        Args: those of ``_facet_pixels``.

        Returns:
            ln of the returns (B, C, nodes, nodes), and the lowest slope and the span of each
            axis, (B, 1, 1) each: low_x, span_x, low_y, span_y.
        """
        nodes = self.facet_table
        unit = torch.linspace(0.0, 1.0, nodes, dtype=slope_x.dtype, device=slope_x.device)
        extents = []
        for slope in (slope_x, slope_y):
            low = slope.amin(dim=(1, 2), keepdim=True)
            # A flat sea spans nothing; the table then spans a little around its one slope.
            span = (slope.amax(dim=(1, 2), keepdim=True) - low).clamp_min(1e-6)
            extents.append((low, span))
        (low_x, span_x), (low_y, span_y) = extents
        node_x = (low_x + span_x * unit[:, None]).expand(-1, nodes, nodes)
        node_y = (low_y + span_y * unit[None, :]).expand(-1, nodes, nodes)
        tilt_factor = None if zones is None else zones[:, 1:2]
        returns = self._facet_returns(
            incidence, node_x, node_y, wind, wind_dir, log_spectra, offsets, tilt_factor
        )
        tiny = torch.finfo(slope_x.dtype).tiny
        log_table = torch.stack([part.clamp_min(tiny).log() for part in returns], dim=1)
        return log_table, low_x, span_x, low_y, span_y

    def _facet_returns(
        self,
        incidence: Tensor,
        slope_x: Tensor,
        slope_y: Tensor,
        wind: Tensor,
        wind_dir: Tensor,
        log_spectra: Tensor,
        offsets: Tensor | None,
        tilt_factor: Tensor | None,
    ) -> tuple[Tensor, ...]:
        """The facets' Bragg return and, with breaking zones, r sigma_wb (``radar.facet_scattering``),
        averaged over the unresolved slopes when ``offsets`` are given (R15)."""
        k_peak = self.spectrum.peak_wavenumber(wind, self.fetch)
        log_spectrum = UniformTable(self._bragg_log_k[0], self._bragg_log_k[1], log_spectra)

        def psi_pair(k: Tensor, phi: Tensor) -> Tensor:
            omni = torch.exp(log_spectrum(torch.log(k)))
            return omni * opposed_sum(self.spreading, phi - wind_dir, k, k_peak, wind) / k

        def facets(sx: Tensor, sy: Tensor) -> Tensor:
            bragg, zones = radar.facet_scattering(
                incidence,
                sx,
                sy,
                self.k_e,
                psi_pair,
                self._coefficients.columns,
                self.min_local_incidence,
                tilt_factor is not None,
            )
            return bragg[None] if zones is None else torch.stack((bragg, tilt_factor * zones))

        parts = facets(slope_x, slope_y)
        if offsets is not None:
            parts = _tilted_by_unresolved_waves(parts, facets, offsets, slope_x, slope_y)
        return tuple(parts.unbind(0))

    def _unresolved_slope_variances(self, scene: Scene) -> Tensor:
        """(<s_x^2>, <s_y^2>) (2, 1) of the waves from the grid's shortest to k_B / N, cached per scene geometry."""

        def build() -> Tensor:
            theta = math.radians(scene.incidence)
            k_high = 2.0 * self.k_e * math.sin(theta) / self.tilt_cutoff_ratio
            if not k_high > self.resolved_k_max:
                return torch.zeros(2, 1, dtype=self.dtype, device=self.device)
            k = torch.logspace(math.log10(self.resolved_k_max), math.log10(k_high), 128, dtype=torch.float64)
            phi = torch.linspace(-math.pi, math.pi, 145, dtype=torch.float64)[:-1]
            wind = torch.tensor(scene.wind_speed, dtype=torch.float64)
            fetch = self.fetch.to(torch.float64).cpu()
            k_peak = self.spectrum.peak_wavenumber(wind, fetch)
            omni = self.spectrum(k, wind, fetch)
            spread = self.spreading(phi[None, :] - math.radians(scene.wind_dir), k[:, None], k_peak, wind)
            along, across = radar.slope_variances(k, phi, omni[:, None] * spread / k[:, None])
            return torch.stack([along, across]).reshape(2, 1).to(self.dtype).to(self.device)

        return self.cache.get(("tilt", scene.wind_speed, scene.wind_dir, scene.incidence), build)

    def _breaking_zones(self, scene: Scene) -> Tensor:
        """(q, r) (2, 1) of the scene's breaking zones (R16), cached per wind, look and incidence.

        r is the factor of their lean delta = theta_wb A cos(wind, look), away from the radar
        when the wind blows away from it; the look is +y, so cos(wind, look) = sin(wind_dir).
        """

        def build() -> Tensor:
            zones = breaking_zones(scene.wind_speed, self.k_e)
            tilt = BREAKING_ZONE_TILT_RAD * zones.direction_cosine * math.sin(math.radians(scene.wind_dir))
            factor = breaking_zone_tilt_factor(math.radians(scene.incidence), tilt)
            return torch.tensor([zones.fraction, factor], dtype=self.dtype, device=self.device).reshape(2, 1)

        key = ("breaking_zones", scene.wind_speed, scene.wind_dir, scene.incidence)
        return self.cache.get(key, build)

    def _bragg_log_spectrum(self, wind_speed: float) -> Tensor:
        """ln S(k) on the Bragg table's log-spaced wavenumbers, cached per wind."""

        def build() -> Tensor:
            low, step = self._bragg_log_k
            log_k = low + step * torch.arange(TABLE_POINTS, dtype=self.dtype, device=self.device)
            wind = torch.tensor(wind_speed, dtype=self.dtype, device=self.device)
            omni = self.spectrum(torch.exp(log_k), wind, self.fetch)
            return torch.log(omni.clamp_min(torch.finfo(self.dtype).tiny))

        return self.cache.get(("bragg", wind_speed), build)


def _tilted_by_unresolved_waves(
    sigma: Tensor,
    facets: Callable[[Tensor, Tensor], Tensor],
    offsets: Tensor,
    slope_x: Tensor,
    slope_y: Tensor,
) -> Tensor:
    """sigma averaged over the slopes of the waves the grid does not resolve (R15).

    Per axis a three-point Gauss-Hermite average, nodes 0 and +-sqrt(3) s_a with weights
    2/3 and 1/6 (exact for polynomials in the slope up to degree 5); the two axes add.

    Args:
        sigma: the facets' returns at the resolved slopes.
        facets: (slope_x, slope_y) -> those returns.
        offsets: sqrt(3) s_a per scene and axis, (B, 2, 1).
        slope_x, slope_y: the resolved slopes.
    """
    out = sigma
    for axis in (0, 1):
        h = offsets[:, axis].reshape(-1, 1, 1)
        if axis == 0:
            plus, minus = facets(slope_x + h, slope_y), facets(slope_x - h, slope_y)
        else:
            plus, minus = facets(slope_x, slope_y + h), facets(slope_x, slope_y - h)
        out = out + (plus + minus - 2.0 * sigma) / 6.0
    return out
