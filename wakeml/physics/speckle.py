"""Multiplicative speckle: K-distributed and gamma intensity (docs/physics.md §5).

Samples are drawn in float64 from one ``torch.Generator`` per scene, then cast,
so a scene's noise is the same whatever the working precision or batch. The
classes are the built-in ``sim.speckle`` components (``wakeml.plugins.contracts.SpeckleModel``).
"""

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from scipy import special
from torch import Tensor

from wakeml.errors import ParameterError, check_range
from wakeml.physics import uniforms_native
from wakeml.plugins.contracts import NoiseStatistics


def k_distribution_moment(order: int, looks: float, nu: float, mean: float = 1.0) -> float:
    """E[I^n] = mu^n Gamma(L+n) Gamma(nu+n) / (Gamma(L) Gamma(nu) L^n nu^n) (N3)."""
    log_moment = (
        math.lgamma(looks + order)
        + math.lgamma(nu + order)
        - math.lgamma(looks)
        - math.lgamma(nu)
        - order * math.log(looks * nu)
    )
    return mean**order * math.exp(log_moment)


def k_distribution_pdf(intensity: np.ndarray, looks: float, nu: float, mean: float = 1.0) -> np.ndarray:
    """K-distribution probability density p(I) [1/unit of I] (N2)."""
    a = looks * nu / mean
    order = 0.5 * (looks + nu)
    log_norm = math.log(2.0) + order * math.log(a) - math.lgamma(looks) - math.lgamma(nu)
    x = np.asarray(intensity, dtype=np.float64)
    return np.exp(log_norm) * x ** (order - 1.0) * special.kv(nu - looks, 2.0 * np.sqrt(a * x))


def k_noise_cv2(looks: float, nu: float) -> float:
    """Var I / mu^2 = (1 + 1/L)(1 + 1/nu) - 1 of K-distributed intensity (N3)."""
    return (1.0 + 1.0 / looks) * (1.0 + 1.0 / nu) - 1.0


def log_speckle_moments(looks: float) -> tuple[float, float]:
    """Mean psi(L) - ln L and variance psi_1(L) of ln n for unit-mean gamma speckle (N4)."""
    return float(special.digamma(looks) - math.log(looks)), float(special.polygamma(1, looks))


QUANTILE_NODES = 4097
"""Nodes of the tabulated gamma quantile function (``gamma_quantile_table``): within 1e-9
(relative) of scipy's over the whole float64 range of the uniform (tested)."""

_LOGIT_LIMIT = math.log(2.0**53 - 1.0)
"""|logit(u)| at the extremes of torch's float64 uniform draws (k / 2^53, 0 < k < 2^53)."""


@dataclass(frozen=True)
class QuantileLaw:
    """A unit-mean law whose quantile function Q a table holds: ``"gamma"``, Gamma(shape a, rate a)
    with a = ``parameter``, or ``"k_one_look"``, K intensity of one look and texture nu = ``parameter``.

    It evaluates ln Q exactly (to float64 rounding) wherever a table needs nodes: the logit
    table here and the binade table of ``wakeml.physics.binade_quantile``.
    """

    name: str
    parameter: float

    def log_quantile(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ln Q(u) and ln(Q p(Q)) at s = logit(u) = ln u - ln(1 - u), p the law's density."""
        if self.name == "gamma":
            return gamma_log_quantile(self.parameter, s)
        if self.name == "k_one_look":
            return k_one_look_log_quantile(self.parameter, s)
        raise ParameterError(f"quantile law {self.name!r}: expected 'gamma' or 'k_one_look'")


@dataclass(frozen=True)
class QuantileTable:
    """ln Q(u) of a positive variable, as a cubic per interval in s = logit(u) = ln u - ln(1 - u).

    For the unit-mean gamma and K variables here, ln Q is smooth in s everywhere and tends to
    straight lines or logarithms at both ends (for the gamma, ln Q ~ (ln u)/a near u = 0 and
    ln Q ~ ln(-ln(1 - u)) near u = 1), so a cubic Hermite interpolant on evenly spaced nodes,
    through the exact values and slopes, holds it to about 1e-10 over the whole float64 range of u.

    Attributes:
        start: s at the first node.
        step: spacing of the nodes in s.
        coefficients: (4, nodes - 1) float64, the cubic c0 + c1 r + c2 r^2 + c3 r^3, r in [0, 1),
            of each interval, a row per power: four gathers from contiguous rows, and the
            evaluation then takes 0.7 times as long as with one gather of a sample's four
            and strided arithmetic after it (measured at 294^2).
        law: the law tabulated, where known (the tables built here know theirs).
    """

    start: float
    step: float
    coefficients: Tensor
    law: QuantileLaw | None = field(default=None, compare=False)
    _on_device: dict[str, Tensor] = field(default_factory=dict, init=False, repr=False, compare=False)

    def coefficients_on(self, device: torch.device) -> Tensor:
        """``coefficients`` on ``device``, copied there once: a scene's draw on a GPU would
        otherwise copy the 128 kB table there at every call."""
        if device.type == "cpu":
            return self.coefficients
        key = str(device)
        if key not in self._on_device:
            self._on_device[key] = self.coefficients.to(device)
        return self._on_device[key]

    def quantile(self, uniform: Tensor) -> Tensor:
        """Q(u) for float64 ``uniform`` in [0, 1) (consumed: its storage is reused)."""
        intervals = self.coefficients.shape[1]
        # s = ln(u / (1 - u)): one vectorised log instead of two (1 - u is exact, see ``_one_minus``).
        position = (
            uniform.div_(torch.rsub(uniform, 1.0))
            .log_()
            .sub_(self.start)
            .mul_(1.0 / self.step)
            .clamp_(0.0, intervals * (1.0 - 1e-15))
        )
        index = position.long()
        r = position.sub_(index)
        flat = index.reshape(-1)
        c0, c1, c2, c3 = (row.index_select(0, flat) for row in self.coefficients_on(uniform.device))
        r = r.reshape(-1)
        log_q = c3.mul(r).add_(c2).mul_(r).add_(c1).mul_(r).add_(c0)
        return log_q.exp_().reshape(index.shape)

    def quantile_out_of_place(self, uniform: Tensor) -> Tensor:
        """``quantile`` written out of place, ``uniform`` left as it is: the form ``torch.compile``
        fuses into one loop, the gathers from the table included (``sim.compile``: 0.29 against
        0.62 ms for ``quantile`` at 294^2 on one thread). The same values to float64 rounding."""
        intervals = self.coefficients.shape[1]
        position = torch.log(uniform / (1.0 - uniform)).sub(self.start).mul(1.0 / self.step)
        position = position.clamp(0.0, intervals * (1.0 - 1e-15))
        index = position.long()
        r = position - index
        c0, c1, c2, c3 = self.coefficients_on(uniform.device)
        return torch.exp(((c3[index] * r + c2[index]) * r + c1[index]) * r + c0[index])


def _logit_nodes(nodes: int) -> np.ndarray:
    """s at the nodes of a ``QuantileTable``: evenly spaced over every float64 uniform torch draws."""
    return np.linspace(-_LOGIT_LIMIT, _LOGIT_LIMIT, nodes)


def hermite_cubics(values: np.ndarray, start_slopes: np.ndarray, end_slopes: np.ndarray) -> np.ndarray:
    """(4, intervals) coefficients c0..c3 of the cubic Hermite interpolant c0 + c1 r + c2 r^2 + c3 r^3,
    r in [0, 1) across each interval, through ``values`` at the nodes, with the slopes per unit
    of r at each interval's start and end."""
    f0, f1, d0, d1 = values[:-1], values[1:], start_slopes, end_slopes
    return np.stack((f0, d0, 3.0 * (f1 - f0) - 2.0 * d0 - d1, 2.0 * (f0 - f1) + d0 + d1))


def _hermite_table(law: QuantileLaw, nodes: int) -> QuantileTable:
    """The ``QuantileTable`` of ``law`` through ln Q at ``nodes`` evenly spaced s, with the exact
    slopes d ln Q / ds = u (1 - u) / (Q p(Q)) from ln(Q p(Q))."""
    s = _logit_nodes(nodes)
    log_q, log_q_density = law.log_quantile(s)
    step = float(s[1] - s[0])
    slope = np.exp(special.log_expit(s) + special.log_expit(-s) - log_q_density) * step
    return QuantileTable(
        float(s[0]), step, torch.from_numpy(hermite_cubics(log_q, slope[:-1], slope[1:])), law
    )


def gamma_log_quantile(concentration: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ln Q and ln(Q p(Q)) of Gamma(shape a, rate a), a = ``concentration``, at s = logit(u), from
    scipy's inverse incomplete gamma functions; p(x) = a^a x^(a-1) e^(-a x) / Gamma(a)."""
    a = concentration
    q = np.empty_like(s)
    lower = s <= 0
    q[lower] = special.gammaincinv(a, special.expit(s[lower])) / a
    q[~lower] = special.gammainccinv(a, special.expit(-s[~lower])) / a
    log_q = np.log(q)
    return log_q, a * math.log(a) + a * log_q - a * q - math.lgamma(a)


@functools.cache
def gamma_quantile_table(concentration: float, nodes: int = QUANTILE_NODES) -> QuantileTable:
    """The ``QuantileTable`` of Gamma(shape a, rate a), a = ``concentration``, built once per shape
    (``gamma_log_quantile``)."""
    return _hermite_table(QuantileLaw("gamma", concentration), nodes)


SINGLE_DRAW_NU = (1.0, 30.0)
"""The textures nu (above the first, up to the second) whose one-look K intensity is drawn in one
inversion (``k_quantile_table``); elsewhere texture and speckle are drawn apart. Below 1 the
density diverges at 0, and the distribution below the table's least node is no longer
I E[1/tau]; up to 30 the table is tested against scipy's quadrature of the density (whose
Bessel function overflows beyond, at the least uniforms). Sea clutter has nu ~ 0.5-20."""

_GAUSS_LEGENDRE = np.polynomial.legendre.leggauss(8)


def log_bessel_k(order: float, z: np.ndarray) -> np.ndarray:
    """ln K_a(z) of the modified Bessel function of the second kind, z > 0, also where K_a(z)
    overflows float64: there z is so small that K_a(z) = Gamma(|a|) (z / 2)^-|a| / 2 to float
    rounding (Abramowitz & Stegun 1964, 9.6.9; the next term is (z / 2)^2 / (|a| - 1) of it,
    below 1e-18 for |a| <= 30)."""
    a = abs(order)
    with np.errstate(over="ignore"):
        scaled = special.kve(a, z)
    finite = np.isfinite(scaled)
    out = np.empty_like(z)
    out[finite] = np.log(scaled[finite]) - z[finite]
    out[~finite] = math.lgamma(a) - math.log(2.0) - a * np.log(0.5 * z[~finite])
    return out


def k_one_look_log_density(intensity: np.ndarray, nu: float) -> np.ndarray:
    """ln p(I) of unit-mean K intensity of one look (N2 with L = 1):
    p(I) = 2 nu^((1 + nu)/2) I^((nu - 1)/2) K_(nu-1)(2 sqrt(nu I)) / Gamma(nu) [1/unit of I]."""
    z = 2.0 * np.sqrt(nu * intensity)
    return (
        math.log(2.0)
        - math.lgamma(nu)
        + 0.5 * (1.0 + nu) * math.log(nu)
        + 0.5 * (nu - 1.0) * np.log(intensity)
        + log_bessel_k(nu - 1.0, z)
    )


def k_one_look_log_survival(intensity: np.ndarray, nu: float) -> np.ndarray:
    """ln P(I' > I) of unit-mean K intensity of one look: E over the texture of e^(-I / tau), which is
    2 (nu I)^(nu/2) K_nu(2 sqrt(nu I)) / Gamma(nu) (Jakeman & Pusey 1976)."""
    z = 2.0 * np.sqrt(nu * intensity)
    return math.log(2.0) - math.lgamma(nu) + 0.5 * nu * np.log(nu * intensity) + log_bessel_k(nu, z)


def _density_integral(low: np.ndarray, high: np.ndarray, nu: float) -> np.ndarray:
    """The integral of p(I) dI = I p(I) dt from t = ``low`` to ``high``, t = ln I, elementwise (8-point
    Gauss-Legendre: I p(I) is smooth in t)."""
    nodes, weights = _GAUSS_LEGENDRE
    mid, half = 0.5 * (low + high), 0.5 * (high - low)
    t = mid[..., None] + half[..., None] * nodes
    return half * np.sum(weights * np.exp(t + k_one_look_log_density(np.exp(t), nu)), axis=-1)


@functools.cache
def k_quantile_table(nu: float, nodes: int = QUANTILE_NODES) -> QuantileTable:
    """The ``QuantileTable`` of unit-mean K intensity of one look and texture ``nu``, built once per nu
    (``k_one_look_log_quantile``).

    Raises:
        ParameterError: ``nu`` outside ``SINGLE_DRAW_NU``.
    """
    _check_single_draw_nu(nu)
    return _hermite_table(QuantileLaw("k_one_look", nu), nodes)


def _check_single_draw_nu(nu: float) -> None:
    low_nu, high_nu = SINGLE_DRAW_NU
    if not low_nu < nu <= high_nu:
        raise ParameterError(f"nu = {nu!r}: the one-look K quantile table is for {low_nu} < nu <= {high_nu}")


def k_one_look_log_quantile(nu: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ln Q and ln(Q p(Q)) of unit-mean K intensity of one look and texture ``nu`` at s = logit(u).

    Above the median, ln Q solves ln P(I > Q) = ln(1 - u) from its closed form; below, the
    distribution function is the density integrated in ln I, panel by panel from far below the
    least node (where it is I E[1/tau] = I nu / (nu - 1)), with no cancellation however small u
    is. Both by bisection in ln Q to float64 rounding.

    Raises:
        ParameterError: ``nu`` outside ``SINGLE_DRAW_NU``.
    """
    _check_single_draw_nu(nu)
    lower = s <= 0
    log_q = np.empty_like(s)
    target = special.log_expit(-s[~lower])
    below, above = np.full(target.shape, -8.0), np.full(target.shape, 8.0)
    for _ in range(60):
        mid = 0.5 * (below + above)
        short = k_one_look_log_survival(np.exp(mid), nu) > target
        below, above = np.where(short, mid, below), np.where(short, above, mid)
    log_q[~lower] = 0.5 * (below + above)
    width = 1.0 / 16.0  # in ln I; the least node is near ln u = -36.7
    edges = -_LOGIT_LIMIT - 45.0 + width * np.arange(int((_LOGIT_LIMIT + 48.0) / width) + 1)
    cdf = math.exp(edges[0]) * nu / (nu - 1.0) + np.concatenate(
        ([0.0], np.cumsum(_density_integral(edges[:-1], edges[1:], nu)))
    )
    target = special.log_expit(s[lower])
    panel = np.clip(np.searchsorted(np.log(cdf), target) - 1, 0, edges.size - 2)
    start = edges[panel]
    below, above = start, edges[panel + 1]
    for _ in range(50):
        mid = 0.5 * (below + above)
        short = np.log(cdf[panel] + _density_integral(start, mid, nu)) < target
        below, above = np.where(short, mid, below), np.where(short, above, mid)
    log_q[lower] = 0.5 * (below + above)
    return log_q, log_q + k_one_look_log_density(np.exp(log_q), nu)


def _one_minus(uniform: Tensor) -> Tensor:
    """1 - U in place. Exact for torch's float64 uniforms, multiples of 2^-53 on [0, 1), so that
    ln(1 - U) by the vectorised log equals log1p(-U) to an ulp, in under half its time."""
    return uniform.neg_().add_(1.0)


def sample_unit_gamma(
    shape: tuple[int, ...], concentration: float, generator: torch.Generator, device: torch.device | str
) -> Tensor:
    """Gamma(shape=concentration, rate=concentration) samples (unit mean), float64, by inversion.

    One uniform U on [0, 1) per sample, mapped through the quantile function: exactly,
    -ln(1 - U), for a concentration of 1 (single-look speckle, the exponential distribution);
    otherwise through ``gamma_quantile_table``. Vectorised, either takes a fraction of the
    time of torch's samplers (``exponential_``, and ``_standard_gamma``'s rejection loop per
    element), and small shapes keep their small values, down to the least U (§5).
    """
    uniform = torch.rand(shape, dtype=torch.float64, device=device, generator=generator)
    return gamma_inversion(concentration).in_place(uniform)


def sample_unit_k_one_look(
    shape: tuple[int, ...], nu: float, generator: torch.Generator, device: torch.device | str
) -> Tensor:
    """Unit-mean K intensity of one look and texture ``nu`` (N1 with L = 1), float64, in one inversion:
    one uniform per sample through ``k_quantile_table``, where texture times speckle takes two."""
    uniform = torch.rand(shape, dtype=torch.float64, device=device, generator=generator)
    return k_quantile_table(float(nu)).quantile(uniform)


@dataclass(frozen=True)
class Inversion:
    """Unit-mean samples from uniforms U on [0, 1), one each, by inversion: -ln(1 - U), the
    exponential distribution, where ``table`` is None, else ``table``'s quantile function.

    A model whose factor is a product of such draws (``KSpeckle.inversions``) can be drawn
    by ``draw_uniforms`` and ``unit_factors``, which ``torch.compile`` fuses, to the values
    of its eager sampler within float64 rounding.
    """

    table: QuantileTable | None = None

    @property
    def law(self) -> QuantileLaw | None:
        """The law drawn: the exponential (Gamma(1, 1)) without a table, else the table's, if known."""
        return QuantileLaw("gamma", 1.0) if self.table is None else self.table.law

    def __call__(self, uniform: Tensor) -> Tensor:
        """The samples of float64 ``uniform`` (left as it is), out of place for ``torch.compile``."""
        if self.table is None:
            return torch.log(1.0 - uniform).neg()
        return self.table.quantile_out_of_place(uniform)

    def in_place(self, uniform: Tensor) -> Tensor:
        """The same samples, eagerly, in the storage of ``uniform`` (consumed)."""
        if self.table is None:
            return _one_minus(uniform).log_().neg_()
        return self.table.quantile(uniform)


def gamma_inversion(concentration: float) -> Inversion:
    """The ``Inversion`` of Gamma(shape = rate = ``concentration``), the samplers' own
    (``sample_unit_gamma``): the exponential's closed form for a concentration of 1."""
    return Inversion(None if concentration == 1.0 else gamma_quantile_table(float(concentration)))


def draw_uniforms(
    shape: tuple[int, ...],
    generators: Sequence[torch.Generator],
    count: int,
    device: torch.device | str,
    native: bool = False,
) -> Tensor:
    """(B, count, *shape) float64 uniforms, ``count`` planes per scene from its own generator in
    turn: the numbers the eager samplers of ``count`` draws take from it, in their order.

    With ``native``, a CPU generator's planes are drawn by a C kernel (``wakeml.physics.uniforms_native``),
    which gives torch's numbers bit for bit in 0.07 times torch's time (docs/simulator.md).
    """
    uniforms = torch.empty((len(generators), count, *shape), dtype=torch.float64, device=device)
    for scene, generator in zip(uniforms, generators, strict=True):
        if native and uniforms_native.applies(scene, generator):
            # The scene's planes in one call: the stream runs on from one plane into the next.
            uniforms_native.uniform_(scene, generator)
            continue
        # A plane per call, as torch.rand fills each draw's new tensor: on a GPU the numbers
        # of one call depend on how many it fills.
        for plane in scene:
            plane.uniform_(0.0, 1.0, generator=generator)
    return uniforms


def unit_factors(uniforms: Tensor, inversions: Sequence[Inversion]) -> Tensor:
    """The product over j of ``inversions[j](uniforms[:, j])``, float64, (B, *shape)."""
    factor = inversions[0](uniforms[:, 0])
    for j in range(1, len(inversions)):
        factor = factor * inversions[j](uniforms[:, j])
    return factor


def speckled_intensity(
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle: Sequence[Inversion],
    noise_mean: Tensor | None = None,
    noise_uniforms: Tensor | None = None,
    noise: Sequence[Inversion] = (),
) -> Tensor:
    """intensity x speckle factor (N1) + thermal noise about ``noise_mean`` (N5), in the dtype of
    ``intensity``: the model's ``__call__`` plus ``thermal_noise`` as one expression of
    uniforms drawn beforehand (``draw_uniforms``), which ``torch.compile`` fuses into one
    loop (``sim.compile``).

    Args:
        intensity: (B, H, W).
        speckle_uniforms: (B, len(speckle), H, W), from each scene's speckle stream.
        speckle: the speckle model's ``inversions``.
        noise_mean: the thermal noise's mean per scene, (B, 1, 1), or None for none.
        noise_uniforms: (B, len(noise), H, W), from each scene's thermal-noise stream.
        noise: ``thermal_inversions`` of the noise's looks.
    """
    noisy = intensity * unit_factors(speckle_uniforms, speckle).to(intensity.dtype)
    if noise_mean is not None and noise_uniforms is not None:
        noisy = noisy + noise_mean * unit_factors(noise_uniforms, noise).to(noise_mean.dtype)
    return noisy


@functools.cache
def thermal_inversions(looks: float) -> tuple[Inversion, ...]:
    """The draws of ``thermal_noise`` with ``looks`` looks, as ``Inversion``s (the same objects
    for the same looks)."""
    return (gamma_inversion(looks),)


Draw = Callable[[tuple[int, ...], torch.Generator, torch.device], Tensor]
"""Unit-mean noise factors of one scene: (shape, generator, device) -> float64 samples."""


def _gamma_product(concentrations: Sequence[float]) -> Draw:
    def draw(shape: tuple[int, ...], generator: torch.Generator, device: torch.device) -> Tensor:
        draws = [sample_unit_gamma(shape, c, generator, device) for c in concentrations]
        return functools.reduce(torch.Tensor.mul_, draws)

    return draw


def _per_scene(intensity: Tensor, generators: Sequence[torch.Generator], draw: Draw) -> Tensor:
    if len(generators) != intensity.shape[0]:
        raise ValueError(f"{len(generators)} generators for a batch of {intensity.shape[0]} scenes")
    factors = [draw(intensity.shape[1:], generator, intensity.device) for generator in generators]
    joined = factors[0][None] if len(factors) == 1 else torch.stack(factors)
    return intensity * joined.to(intensity.dtype)


def thermal_noise(
    shape: tuple[int, ...], mean: Tensor, looks: float, generators: Sequence[torch.Generator]
) -> Tensor:
    """The receiver's thermal noise in intensity (N5): per scene, gamma-distributed with ``looks``
    looks (exponential for one) about ``mean`` (B, 1, 1), the NESZ on the image's scale.

    Args:
        shape: (B, H, W) of the image.
        mean: the noise's mean intensity per scene, (B, 1, 1).
        looks: independent looks per pixel (those of the speckle).
        generators: one per scene, its own stream (``wakeml.seeds.THERMAL_NOISE_STREAM``).
    """
    return _per_scene(mean.expand(shape), generators, _gamma_product((looks,)))


@dataclass(frozen=True)
class KSpeckle:
    """K-distributed intensity I tau n (N1): gamma texture tau (nu) times gamma speckle n (L looks).

    ``looks`` None: the simulator sets the sensor's looks per output pixel (N6; the seed's
    3.3 m single-look resolution averaged into 4.23 m pixels gives 1.64), or one look when
    the model is built on its own. nu = 10, a weak texture,
    because the resolved modulation of the sea is already in the noise-free
    image and the texture stands only for what the simulation leaves unresolved
    (sea clutter at X band has nu ~ 0.5-20).
    """

    looks: float | None = None
    nu: float = 10.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "looks", 1.0 if self.looks is None else self.looks)
        check_range("looks", self.looks, 1.0, 1000.0)
        check_range("nu", self.nu, 0.1, 1e4)
        if self.single_draw:
            # Built here (a few tenths of a second, once per nu and process), not by the first
            # scene, which a batch may run in several threads at once.
            k_quantile_table(float(self.nu))

    @property
    def statistics(self) -> NoiseStatistics:
        """Texture and speckle are independent, so their log moments add (N4)."""
        speckle_mean, speckle_var = log_speckle_moments(self.looks)
        texture_mean, texture_var = log_speckle_moments(self.nu)
        return NoiseStatistics(
            k_noise_cv2(self.looks, self.nu), speckle_mean + texture_mean, speckle_var + texture_var
        )

    @property
    def inversions(self) -> tuple[Inversion, ...]:
        """The draws whose product is a sample's factor, each from the next uniforms of the
        scene's stream, as ``__call__`` draws them (``speckled_intensity``)."""
        if self.single_draw:
            return (Inversion(k_quantile_table(float(self.nu))),)
        return (gamma_inversion(self.nu), gamma_inversion(self.looks))

    @property
    def single_draw(self) -> bool:
        """Whether a sample is one inversion of the K quantile function (one look, nu in
        ``SINGLE_DRAW_NU``) rather than texture and speckle drawn apart: the same distribution
        for a third less of the stage's time."""
        low, high = SINGLE_DRAW_NU
        return self.looks == 1.0 and low < self.nu <= high

    def __call__(self, intensity: Tensor, generators: Sequence[torch.Generator]) -> Tensor:
        if self.single_draw:
            nu = self.nu

            def one_inversion(
                shape: tuple[int, ...], generator: torch.Generator, device: torch.device
            ) -> Tensor:
                return sample_unit_k_one_look(shape, nu, generator, device)

            return _per_scene(intensity, generators, one_inversion)
        return _per_scene(intensity, generators, _gamma_product((self.nu, self.looks)))


@dataclass(frozen=True)
class GammaSpeckle:
    """Gamma speckle alone (N1 with nu -> infinity): I n, n ~ Gamma(L, 1/L).

    ``looks`` None: the sensor's, as for ``KSpeckle``.
    """

    looks: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "looks", 1.0 if self.looks is None else self.looks)
        check_range("looks", self.looks, 1.0, 1000.0)

    @property
    def statistics(self) -> NoiseStatistics:
        return NoiseStatistics(1.0 / self.looks, *log_speckle_moments(self.looks))

    @property
    def inversions(self) -> tuple[Inversion, ...]:
        """The one draw of a sample's factor, as ``__call__`` draws it (``speckled_intensity``)."""
        return (gamma_inversion(self.looks),)

    def __call__(self, intensity: Tensor, generators: Sequence[torch.Generator]) -> Tensor:
        return _per_scene(intensity, generators, _gamma_product((self.looks,)))
