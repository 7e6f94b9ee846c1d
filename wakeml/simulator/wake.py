"""Kelvin-wake solvers: the ship's wave field on the simulator's grid (docs/physics.md §3.3-3.6).

Both solvers return, on the scene grid (ship at the centre), the wake's
elevation, slopes, hydrodynamic modulation and the two orbital velocities the
radar needs (vertical, and horizontal along ground range). All are band-limited
to what the grid carries with the same cosine roll-off in k from 0.8 to 1.0 of
the Nyquist wavenumber, and tapered to zero over the hull, where thin-ship
theory is singular and SynthWakeSAR images show no ship.

- ``fft``: the full linear solution (K5-K6) on a periodic grid ``pad`` times the
  scene, heading applied by rotating wavevectors, Rayleigh damping epsilon to
  resolve the dispersion pole (which also damps the wake as exp(-eps sec(theta) p)
  downstream) and to keep what wraps around the periodic domain small.
- ``integral``: the far-field free-wave integral (K7-K9) evaluated pixel by
  pixel inside the Kelvin wedge (with a margin for the Airy caustic), sampled
  by the phase-derivative rule with float64 phases, heading applied by
  rotating coordinates. No wrap and, by default, no damping.
"""

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal, Protocol

import torch
from torch import Tensor

from wakeml.physics import radar
from wakeml.physics.bicubic import bicubic_sampling_matrix
from wakeml.physics.kelvin import (
    KELVIN_HALF_ANGLE,
    Hull,
    free_wave_amplitude,
    kelvin_wavenumber,
)
from wakeml.simulator.cache import LruCache
from wakeml.simulator.config import WakeConfig

WAKE_FIELDS: tuple[str, ...] = (  # each (rows, n) on the wake grid
    "elevation",
    "slope_x",
    "slope_y",
    "hydrodynamic",
    "vertical_velocity",
    "range_velocity",
)
"""The fields every solver returns [m, -, -, -, m/s, m/s]."""

SHIP_FRAME_FIELDS: tuple[str, ...] = (
    "elevation",
    "slope_x",
    "slope_y",
    "vertical_velocity",
    "azimuth_velocity",
    "range_velocity",
    "hydrodynamic_xx",
    "hydrodynamic_xy",
    "hydrodynamic",
)
"""What a wake solved once at heading 0 needs to be turned to any heading: the elevation, both
components of each vector and the three parts of the hydrodynamic modulation (see
``RotatedWakeSolver``)."""

TAPER_START = 0.8
"""Fraction of the Nyquist wavenumber where the band-limiting roll-off starts."""


@dataclass(frozen=True)
class WakeGrid:
    """The grid a wake is computed on: the n x n scene (ship at its centre), extended in
    azimuth by ``margin`` rows on each side, cells of ``spacing`` [m].
    """

    size: int
    spacing: float
    dtype: torch.dtype = torch.float32
    device: str = "cpu"
    margin: int = 0

    @property
    def rows(self) -> int:
        """Azimuth rows, margins included."""
        return self.size + 2 * self.margin

    @property
    def nyquist(self) -> float:
        """pi / spacing [rad/m]."""
        return math.pi / self.spacing


class WakeSolver(Protocol):
    """What the simulator needs from a wake solver."""

    def solve(
        self,
        hull: Hull,
        speed: float,
        heading_deg: float,
        grid: WakeGrid,
        relaxation_rate: float,
        fields: tuple[str, ...] = WAKE_FIELDS,
    ) -> dict[str, Tensor]:
        """The ``fields`` (``WAKE_FIELDS`` or any of ``SHIP_FRAME_FIELDS``) of a ship of ``hull``
        at ``speed`` [m/s] and ``heading_deg``."""
        ...


def band_taper(k: Tensor, nyquist: float) -> Tensor:
    """Cosine roll-off from 1 at TAPER_START * k_N to 0 at k_N (§3.6)."""
    start = TAPER_START * nyquist
    x = ((k - start) / (nyquist - start)).clamp(0.0, 1.0)
    return 0.5 * (1.0 + torch.cos(math.pi * x))


def field_transfer(
    name: str, kx: Tensor, ky: Tensor, k: Tensor, omega: Tensor, relaxation_rate: float
) -> Tensor | None:
    """What multiplies the elevation's spectrum to give field ``name`` (K6, R8, R10); None for the elevation.

    ``hydrodynamic`` is the MTF of a radar looking along +y (k_y^2 / k); ``hydrodynamic_xx`` and
    ``hydrodynamic_xy`` are the same with k_x^2 / k and k_x k_y / k, so that the MTF of any
    look direction (l_x, l_y) is l_x^2 xx + 2 l_x l_y xy + l_y^2 yy.

    Args:
        name: one of ``SHIP_FRAME_FIELDS``.
        kx, ky, k: wavevector components and magnitude [rad/m] (k > 0 where it matters).
        omega: the wake's own frequency k . V_s [rad/s].
        relaxation_rate: mu [1/s].
    """
    zero = torch.zeros_like(k)
    if name == "elevation":
        return None
    if name == "slope_x":
        return torch.complex(zero, kx.expand_as(k))
    if name == "slope_y":
        return torch.complex(zero, ky.expand_as(k))
    if name == "vertical_velocity":
        return torch.complex(zero, -omega)
    if name == "azimuth_velocity":
        return torch.complex(omega * kx / k, zero)
    if name == "range_velocity":
        return torch.complex(omega * ky / k, zero)
    kx, ky = kx.expand_as(k), ky.expand_as(k)
    if name == "hydrodynamic":
        return radar.hydrodynamic_mtf(kx, ky, omega, relaxation_rate)
    if name == "hydrodynamic_xx":  # the MTF is k-symmetric: swapping the axes looks along x
        return radar.hydrodynamic_mtf(ky, kx, omega, relaxation_rate)
    if name == "hydrodynamic_xy":  # k_x k_y = (u^2 - v^2) / 2 with u, v the 45 deg components
        u, v = (kx + ky) / math.sqrt(2.0), (ky - kx) / math.sqrt(2.0)
        return 0.5 * (
            radar.hydrodynamic_mtf(v, u, omega, relaxation_rate)
            - radar.hydrodynamic_mtf(u, v, omega, relaxation_rate)
        )
    raise ValueError(f"unknown wake field {name!r}; valid: {', '.join(SHIP_FRAME_FIELDS)}")


def ship_frame(x: Tensor, y: Tensor, heading: float) -> tuple[Tensor, Tensor]:
    """Scene offsets from the ship (x, y) [m] -> ship-frame (downstream x_s, across y_s) [m] (§3.6)."""
    c, s = math.cos(heading), math.sin(heading)
    return -(x * c + y * s), -x * s + y * c


def scene_offsets(grid: WakeGrid, dtype: torch.dtype) -> tuple[Tensor, Tensor]:
    """(X - X0, Y - Y0) [m] of every cell (rows, n), the ship at the scene centre X0 = Y0 = n spacing / 2."""
    centre = 0.5 * grid.size * grid.spacing
    rows = (torch.arange(grid.rows, dtype=dtype, device=grid.device) - grid.margin) * grid.spacing - centre
    columns = torch.arange(grid.size, dtype=dtype, device=grid.device) * grid.spacing - centre
    return rows[:, None].expand(grid.rows, grid.size), columns[None, :].expand(grid.rows, grid.size)


def hull_taper(x_s: Tensor, y_s: Tensor, hull: Hull, spacing: float) -> Tensor:
    """0 over the hull (padded by one cell), rising smoothly to 1 over three cells outside it."""
    outside = torch.maximum(
        x_s.abs() - (0.5 * hull.length + spacing), y_s.abs() - (0.5 * hull.beam + spacing)
    )
    x = (outside / (3.0 * spacing)).clamp(0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _finish(
    fields: dict[str, Tensor], grid: WakeGrid, hull: Hull, heading: float, names: tuple[str, ...]
) -> dict[str, Tensor]:
    dx, dy = scene_offsets(grid, torch.float64)
    x_s, y_s = ship_frame(dx, dy, heading)
    taper = hull_taper(x_s, y_s, hull, grid.spacing).to(grid.dtype)
    return {name: (fields[name].to(grid.dtype) * taper).contiguous() for name in names}


@dataclass(frozen=True)
class FFTWakeSolver:
    """Full linear solution (K5-K6) on a periodic grid ``pad`` times the scene.

    Attributes:
        pad: side of the periodic domain in scenes.
        damping_bins: Rayleigh damping epsilon in units of the domain's dk = 2 pi / (pad L).
        compensate_damping: multiply the wake by exp(+eps x_s) downstream, which undoes
            the damping of the transverse waves exactly (exp(-eps sec(theta) p) is
            exp(-eps x_s) at theta = 0) and most of that of the divergent ones.
    """

    pad: int = 4
    damping_bins: float = 0.5
    compensate_damping: bool = True

    def damping(self, grid: WakeGrid) -> float:
        """epsilon [1/m]."""
        return self.damping_bins * 2.0 * math.pi / (self.pad * grid.size * grid.spacing)

    def solve(
        self,
        hull: Hull,
        speed: float,
        heading_deg: float,
        grid: WakeGrid,
        relaxation_rate: float,
        fields: tuple[str, ...] = WAKE_FIELDS,
    ) -> dict[str, Tensor]:
        m, spacing, dtype = self.pad * grid.size, grid.spacing, grid.dtype
        heading = math.radians(heading_deg)
        # The spectrum is built in float64 whatever the working precision: near the dispersion
        # pole k0 k - k_x^2 cancels, and the shift phases k . X0 reach 10^3 rad.
        wide = torch.float64
        kx = 2.0 * math.pi * torch.fft.fftfreq(m, d=spacing, dtype=wide, device=grid.device)[:, None]
        ky = 2.0 * math.pi * torch.fft.rfftfreq(m, d=spacing, dtype=wide, device=grid.device)[None, :]
        k = torch.hypot(kx, ky)
        c, s = math.cos(heading), math.sin(heading)
        k_along = -(kx * c + ky * s)  # ship-frame k_x: the stream flows towards the ship's stern
        k0, eps = kelvin_wavenumber(speed), self.damping(grid)
        dk = 2.0 * math.pi / (m * spacing)
        h = hull.kochin(k_along, k)
        resolved = k >= 0.5 * dk  # the DC bin carries no wave (and 0/0 there)
        denominator = torch.complex(
            torch.where(resolved, k0 * k - k_along**2, torch.ones_like(k)), eps * k_along
        )
        # K5: zeta_hat = 2 i k_x H / D with H = i h, i.e. -2 h k_x / D.
        spectrum = torch.where(resolved, -2.0 * h * k_along, torch.zeros_like(k)) / denominator
        centre = 0.5 * grid.size * spacing
        phase = -(kx + ky) * centre  # e^{-i k . X0}, X0 = (centre, centre)
        spectrum = spectrum * torch.polar(band_taper(k, grid.nyquist), phase)
        spectrum = spectrum.to(torch.complex128 if dtype == torch.float64 else torch.complex64)
        kx, ky, k = kx.to(dtype), ky.to(dtype), k.to(dtype)
        omega = speed * (kx * c + ky * s)  # k . V_s, the wake's own frequency (K6)
        k_safe = k.clamp_min(0.5 * dk)
        transfers = {name: field_transfer(name, kx, ky, k_safe, omega, relaxation_rate) for name in fields}
        area = (m * spacing) ** 2
        # The scene's rows of the periodic domain: rows -margin..-1 are its last ones.
        scene_rows = (torch.arange(grid.rows, device=grid.device) - grid.margin) % m
        out = {}
        for name, transfer in transfers.items():
            full = spectrum if transfer is None else spectrum * transfer
            # irfft2's two passes, the second (along range) for the scene's rows only, a quarter
            # of the domain's: bitwise irfft2's values, in 0.6 of its time at pad 4.
            rows = torch.fft.ifft(full, dim=0, norm="forward").index_select(0, scene_rows)
            out[name] = torch.fft.irfft(rows, n=m, dim=1, norm="forward")[:, : grid.size] / area
        if self.compensate_damping:
            dx, dy = scene_offsets(grid, dtype)
            x_s, _ = ship_frame(dx, dy, heading)
            gain = torch.exp(eps * x_s.clamp_min(0.0))
            out = {name: field * gain for name, field in out.items()}
        return _finish(out, grid, hull, heading, fields)


@dataclass(frozen=True)
class IntegralWakeSolver:
    """Far-field free-wave integral (K7-K9) over the propagation angle theta.

    Attributes:
        oversampling: theta samples per the phase-derivative rule's minimum (>= 1).
        damping: Rayleigh damping epsilon [1/m] (0: none), as exp(-eps sec(theta) p) in K7.
        chunk: pixels evaluated together (memory: chunk x n_theta complex128).
    """

    oversampling: float = 2.0
    damping: float = 0.0
    chunk: int = 1024

    def theta_samples(
        self, speed: float, grid: WakeGrid, extent_x: float, extent_y: float
    ) -> tuple[Tensor, Tensor]:
        """Angles theta [rad] and their weights d theta for the integral (§3.6).

        Sampled uniformly in t = tan(theta), where the phase k0 sqrt(1 + t^2)(x + y t)
        grows only linearly with t, at the step the phase-derivative rule asks for
        over the evaluated pixels (|x| <= extent_x, |y| <= extent_y).
        """
        k0 = kelvin_wavenumber(speed)
        t_max = math.tan(math.acos(math.sqrt(k0 / grid.nyquist)))
        root = math.sqrt(1.0 + t_max * t_max)
        slope = k0 * (t_max / root * (extent_x + extent_y * t_max) + extent_y * root)  # max |d phase / dt|
        step = math.pi / (self.oversampling * max(slope, 1e-12))
        count = max(2, math.ceil(2.0 * t_max / step))
        edges = torch.linspace(-t_max, t_max, count + 1, dtype=torch.float64)
        t = 0.5 * (edges[1:] + edges[:-1])
        return torch.atan(t), (edges[1:] - edges[:-1]) / (1.0 + t * t)

    def solve(
        self,
        hull: Hull,
        speed: float,
        heading_deg: float,
        grid: WakeGrid,
        relaxation_rate: float,
        fields: tuple[str, ...] = WAKE_FIELDS,
    ) -> dict[str, Tensor]:
        heading = math.radians(heading_deg)
        k0 = kelvin_wavenumber(speed)
        shape = (grid.rows, grid.size)
        zeros = {name: torch.zeros(shape, dtype=torch.float64, device=grid.device) for name in fields}
        if k0 >= grid.nyquist:
            return _finish(zeros, grid, hull, heading, fields)  # even the transverse waves are below the grid
        dx, dy = scene_offsets(grid, torch.float64)
        x_s, y_s = ship_frame(dx, dy, heading)
        # The wedge, widened by three widths of the cusp's Airy caustic, (x / k0^2)^(1/3), and two cells.
        margin = 3.0 * (x_s.clamp_min(0.0) / k0**2) ** (1.0 / 3.0) + 2.0 * grid.spacing
        inside = (x_s > 0) & (y_s.abs() <= x_s * math.tan(KELVIN_HALF_ANGLE) + margin)
        index = inside.reshape(-1).nonzero().squeeze(1)
        if index.numel() == 0:
            return _finish(zeros, grid, hull, heading, fields)
        xs, ys = x_s.reshape(-1)[index], y_s.reshape(-1)[index]
        theta, weight = self.theta_samples(speed, grid, float(xs.abs().max()), float(ys.abs().max()))
        theta, weight = theta.to(grid.device), weight.to(grid.device)
        factors = self._factors(theta, weight, hull, speed, heading, grid, relaxation_rate, fields)
        sec, tan = 1.0 / torch.cos(theta), torch.tan(theta)
        values = torch.empty(index.numel(), len(fields), dtype=torch.float64, device=grid.device)
        for start in range(0, index.numel(), self.chunk):
            x = xs[start : start + self.chunk, None]
            y = ys[start : start + self.chunk, None]
            p_over_cos = x + y * tan  # p / cos(theta)
            phase = k0 * sec * p_over_cos
            magnitude = (p_over_cos > 0).to(torch.float64)
            if self.damping > 0:
                magnitude = magnitude * torch.exp(-self.damping * p_over_cos)
            waves = torch.polar(magnitude, phase)
            values[start : start + self.chunk] = (waves @ factors).real
        out = {}
        for i, name in enumerate(fields):
            flat = torch.zeros(shape[0] * shape[1], dtype=torch.float64, device=grid.device)
            flat[index] = values[:, i]
            out[name] = flat.reshape(shape)
        return _finish(out, grid, hull, heading, fields)

    def _factors(
        self,
        theta: Tensor,
        weight: Tensor,
        hull: Hull,
        speed: float,
        heading: float,
        grid: WakeGrid,
        relaxation_rate: float,
        fields: tuple[str, ...],
    ) -> Tensor:
        """Per-theta complex weights (n_theta, fields): amplitude, taper, d theta and each field's factor (K7-K9)."""
        k0 = kelvin_wavenumber(speed)
        sec, tan = 1.0 / torch.cos(theta), torch.tan(theta)
        amplitude = (
            1j * free_wave_amplitude(theta, hull, speed) * band_taper(k0 * sec * sec, grid.nyquist) * weight
        )
        k_along, k_across = k0 * sec, k0 * sec * tan  # ship-frame wavevector on the dispersion curve
        c, s = math.cos(heading), math.sin(heading)
        kx = -c * k_along - s * k_across
        ky = -s * k_along + c * k_across
        k = k0 * sec * sec
        omega = -speed * k_along
        transfers = [field_transfer(name, kx, ky, k, omega, relaxation_rate) for name in fields]
        columns = [torch.ones_like(amplitude) if t is None else t for t in transfers]
        return torch.stack([amplitude * col for col in columns], dim=1)


class RotatedWakeSolver:
    """Any solver's wake solved once per (hull, speed) at heading 0, then turned to each heading (§3.6).

    A steady wake is the heading-0 wake rotated with its ship: a scalar field at scene offset
    d is the heading-0 field at R d, R the rotation of ``ship_frame``; the slopes and the
    horizontal orbital velocity are vectors and turn with it; the hydrodynamic MTF, which
    depends on the wave's direction against the fixed look, is the combination
    s^2 M_xx + 2 s c M_xy + c^2 M_yy of three heading-0 fields (c, s: cos and sin of the
    heading). The heading-0 wake is solved on a square grid, centred on the ship, that holds
    the wake grid at every rotation, and read at R d by bicubic interpolation: the nine fields
    by one sparse product (``wakeml.physics.bicubic``), whose weights come from float64
    positions, the six scene-frame fields then formed at the points read.

    A new heading costs that read instead of a solve; the price is the
    interpolation's error on the shortest waves the grid carries (``sim.wake.rotate``;
    measured in ``python -m wakeml bench``'s wake table). The read's sampling matrix depends
    on the heading and the grid alone, not on the ship, so it is kept per heading: a
    (ship, speed) at a heading another ship has had costs the sparse product only, about 0.4
    of a read built anew (the seed's grid has 16 headings).

    Args:
        base: the solver of the heading-0 wakes.
        cache_size: heading-0 wakes kept, one per (hull, speed, grid).
        heading_cache_size: sampling matrices kept, one per (heading, grid).
    """

    def __init__(self, base: WakeSolver, cache_size: int = 64, heading_cache_size: int = 16):
        self.base = base
        self._ship_frame: LruCache[Tensor] = LruCache(cache_size)
        self._sampling: LruCache[Tensor] = LruCache(heading_cache_size)

    @staticmethod
    def ship_grid(grid: WakeGrid) -> WakeGrid:
        """The square grid, centred on the ship, that holds ``grid`` turned to any heading (with
        four cells more each side, for the bicubic kernel's reach)."""
        half_diagonal = math.hypot(0.5 * grid.rows, 0.5 * grid.size)
        size = 2 * (math.ceil(half_diagonal) + 4)
        return WakeGrid(size, grid.spacing, grid.dtype, grid.device, 0)

    def heading_zero(self, hull: Hull, speed: float, grid: WakeGrid, relaxation_rate: float) -> Tensor:
        """The ``SHIP_FRAME_FIELDS`` at heading 0 on ``ship_grid(grid)``, one field per column,
        (N N, 9) as the sampling matrix reads them, cached."""
        ship_grid = self.ship_grid(grid)
        base = self.base
        if isinstance(base, FFTWakeSolver):
            # A periodic domain at least as wide as the scene's own solve would have: the same
            # damping, and what wraps around stays as far.
            base = dataclasses.replace(base, pad=max(2, math.ceil(base.pad * grid.size / ship_grid.size)))

        def solve() -> Tensor:
            fields = base.solve(hull, speed, 0.0, ship_grid, relaxation_rate, SHIP_FRAME_FIELDS)
            return torch.stack([fields[name].reshape(-1) for name in SHIP_FRAME_FIELDS], dim=1)

        return self._ship_frame.get((hull, speed, ship_grid, relaxation_rate), solve)

    def solve(
        self,
        hull: Hull,
        speed: float,
        heading_deg: float,
        grid: WakeGrid,
        relaxation_rate: float,
        fields: tuple[str, ...] = WAKE_FIELDS,
    ) -> dict[str, Tensor]:
        if fields != WAKE_FIELDS:
            raise ValueError("a rotated wake gives the WAKE_FIELDS only")
        stacked = self.heading_zero(hull, speed, grid, relaxation_rate)
        sampling = self._sampling.get(
            (heading_deg, grid, stacked.dtype), lambda: self.sampling_matrix(heading_deg, grid, stacked.dtype)
        )
        read = torch.sparse.mm(sampling, stacked)  # (points, 9)
        heading = math.radians(heading_deg)
        c, s = math.cos(heading), math.sin(heading)
        # (6, 9) (9, points): the scene-frame fields, each one contiguous.
        combination = scene_frame_combination(c, s, stacked)
        fields = torch.mm(combination, read.T).reshape(len(WAKE_FIELDS), grid.rows, grid.size)
        return dict(zip(WAKE_FIELDS, fields, strict=True))

    def sampling_matrix(self, heading_deg: float, grid: WakeGrid, dtype: torch.dtype) -> Tensor:
        """(points, N N) sparse CSR: row p reads the heading-0 fields on ``ship_grid(grid)`` at
        cell p of ``grid`` turned to ``heading_deg`` (``wakeml.physics.bicubic``)."""
        size = self.ship_grid(grid).size
        heading = math.radians(heading_deg)
        c, s = math.cos(heading), math.sin(heading)
        dx, dy = scene_offsets(grid, torch.float64)
        # ship_frame(d, heading) = ship_frame(R d, 0) with R d = (x c + y s, -x s + y c); cell i
        # of the ship grid lies at offset (i - size / 2) spacing.
        rows = (dx * c + dy * s).mul_(1.0 / grid.spacing).add_(0.5 * size)
        cols = (dy * c - dx * s).mul_(1.0 / grid.spacing).add_(0.5 * size)
        # Positions in float64 whatever the working precision: float32 ones, ~1e-5 cells off,
        # shift the short waves enough that velocity bunching turns it into a 5e-3 difference
        # between the float32 and float64 images (seen at 50 deg and R/V = 110 s).
        return bicubic_sampling_matrix(rows, cols, (size, size), dtype)


def scene_frame_combination(c: float, s: float, like: Tensor) -> Tensor:
    """(6, 9): the ``WAKE_FIELDS`` of a heading's wake from the ``SHIP_FRAME_FIELDS`` read at R d.

    Vectors at R d turn back by R^T, v_scene = (c v_x - s v_y, s v_x + c v_y), and the
    hydrodynamic MTF is s^2 M_xx + 2 s c M_xy + c^2 M_yy. Interpolation is linear, so the
    combination may follow the read: nine fields are read by one sparse product, and the
    six formed at the read points only, fewer than the ship grid's.

    Args:
        c, s: cosine and sine of the heading.
        like: gives the dtype and device.
    """
    combinations = {
        "elevation": {"elevation": 1.0},
        "slope_x": {"slope_x": c, "slope_y": -s},
        "slope_y": {"slope_x": s, "slope_y": c},
        "hydrodynamic": {"hydrodynamic_xx": s * s, "hydrodynamic_xy": 2.0 * s * c, "hydrodynamic": c * c},
        "vertical_velocity": {"vertical_velocity": 1.0},
        "range_velocity": {"azimuth_velocity": s, "range_velocity": c},
    }
    matrix = torch.zeros(len(WAKE_FIELDS), len(SHIP_FRAME_FIELDS), dtype=torch.float64)
    for i, field in enumerate(WAKE_FIELDS):
        for name, weight in combinations[field].items():
            matrix[i, SHIP_FRAME_FIELDS.index(name)] = weight
    return matrix.to(dtype=like.dtype, device=like.device)


WakeSolverName = Literal["fft", "integral"]


def solver_of(name: str, settings: WakeConfig) -> WakeSolver:
    """The wake solver ``name`` (``fft`` or ``integral``) with its ``sim.wake`` settings, rotating
    heading-0 wakes when ``sim.wake.rotate`` says so (by default for ``fft``)."""
    base: WakeSolver
    if name == "fft":
        base = FFTWakeSolver(
            pad=settings.fft_pad,
            damping_bins=settings.fft_damping_bins,
            compensate_damping=settings.fft_compensate_damping,
        )
    else:
        base = IntegralWakeSolver(
            oversampling=settings.integral_oversampling, damping=settings.integral_damping
        )
    rotate = settings.rotate if settings.rotate is not None else name == "fft"
    if not rotate:
        return base
    return RotatedWakeSolver(base, settings.ship_frame_cache_size, settings.heading_cache_size)
