"""Multiplicative speckle: K-distributed and gamma intensity (docs/physics.md §5).

Samples are drawn in float64 from one ``torch.Generator`` per scene, then cast,
so a scene's noise is the same whatever the working precision or batch. The
classes are the built-in ``sim.speckle`` components (``wakeml.plugins.contracts.SpeckleModel``).
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from scipy import special
from torch import Tensor

from wakeml.errors import check_range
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


def sample_unit_gamma(
    shape: tuple[int, ...], concentration: float, generator: torch.Generator, device: torch.device | str
) -> Tensor:
    """Gamma(shape=concentration, rate=concentration) samples (unit mean), float64.

    Concentrations below 1 use the boost Gamma(a) = Gamma(a + 1) U^(1/a), which
    keeps the small values accurate (§5); a concentration of exactly 1 (single-look
    speckle) is the exponential distribution, drawn by inversion, -ln(1 - U) with U uniform
    on [0, 1): vectorised, it takes about a third of the time of torch's ``exponential_``.
    """
    if concentration == 1.0:
        uniform = torch.rand(shape, dtype=torch.float64, device=device, generator=generator)
        return torch.log1p(uniform.neg_()).neg_()
    boosted = concentration < 1.0
    alpha = torch.full(shape, concentration + (1.0 if boosted else 0.0), dtype=torch.float64, device=device)
    draws = torch._standard_gamma(alpha, generator=generator)
    if boosted:
        uniform = torch.rand(shape, dtype=torch.float64, device=device, generator=generator)
        draws = draws * uniform.clamp_min(torch.finfo(torch.float64).tiny) ** (1.0 / concentration)
    return draws / concentration


def _per_scene(
    intensity: Tensor, generators: Sequence[torch.Generator], concentrations: Sequence[float]
) -> Tensor:
    if len(generators) != intensity.shape[0]:
        raise ValueError(f"{len(generators)} generators for a batch of {intensity.shape[0]} scenes")
    factors = []
    for generator in generators:
        factor = torch.ones(intensity.shape[1:], dtype=torch.float64, device=intensity.device)
        for concentration in concentrations:
            factor = factor * sample_unit_gamma(
                intensity.shape[1:], concentration, generator, intensity.device
            )
        factors.append(factor)
    return intensity * torch.stack(factors).to(intensity.dtype)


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
    return _per_scene(mean.expand(shape), generators, (looks,))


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

    @property
    def statistics(self) -> NoiseStatistics:
        """Texture and speckle are independent, so their log moments add (N4)."""
        speckle_mean, speckle_var = log_speckle_moments(self.looks)
        texture_mean, texture_var = log_speckle_moments(self.nu)
        return NoiseStatistics(
            k_noise_cv2(self.looks, self.nu), speckle_mean + texture_mean, speckle_var + texture_var
        )

    def __call__(self, intensity: Tensor, generators: Sequence[torch.Generator]) -> Tensor:
        return _per_scene(intensity, generators, (self.nu, self.looks))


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

    def __call__(self, intensity: Tensor, generators: Sequence[torch.Generator]) -> Tensor:
        return _per_scene(intensity, generators, (self.looks,))
