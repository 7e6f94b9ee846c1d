"""Directional spreading functions D(phi) [1/rad], with integral over phi of 1 (docs/physics.md §2.2).

``phi`` is the direction of wave propagation relative to the wind direction
[rad]. Spreading models receive ``k``, the peak ``k_peak`` and the wind speed
too, so that frequency-dependent models (Mitsuyasu) fit the same interface
(``wakeml.plugins.contracts.Spreading``).
"""

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from wakeml.errors import check_range
from wakeml.physics.constants import GRAVITY
from wakeml.physics.spectra import ELFOUHAILY_CM, elfouhaily_phase_speed, friction_velocity
from wakeml.plugins.contracts import Spreading


def cos2s_normalisation(s: Tensor | float) -> Tensor:
    """C(s) = Gamma(s+1) / (2 sqrt(pi) Gamma(s+1/2)) (S10), through lgamma so that large s does not overflow."""
    s = torch.as_tensor(s, dtype=torch.float64) if not isinstance(s, Tensor) else s
    return torch.exp(torch.lgamma(s + 1.0) - torch.lgamma(s + 0.5)) / (2.0 * math.sqrt(math.pi))


def cos2s_spreading(phi: Tensor, s: Tensor | float) -> Tensor:
    """Longuet-Higgins cos-2s spreading D = C(s) cos^(2s)(phi/2) (S10), on the full circle.

    cos^2(phi/2) = (1 + cos phi)/2 removes any need to wrap ``phi`` into (-pi, pi].
    """
    s_t = torch.as_tensor(s, dtype=phi.dtype, device=phi.device)
    half_cos_sq = (0.5 * (1.0 + torch.cos(phi))).clamp_min(0.0)
    return cos2s_normalisation(s_t) * half_cos_sq**s_t


def mitsuyasu_spreading_parameter(k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
    """Mitsuyasu et al. (1975) s(f) (S11), with f/f_p = sqrt(k/k_p) for deep-water gravity waves.

    s = s_max (f/f_p)^5 below the peak and s_max (f/f_p)^-2.5 above, with
    s_max = 11.5 (omega_p U10 / g)^-2.5.
    """
    omega_p = torch.sqrt(GRAVITY * k_peak)
    s_max = 11.5 * (omega_p * wind_speed / GRAVITY) ** -2.5
    ratio = torch.sqrt(k.clamp_min(1e-12) / k_peak)
    return s_max * torch.where(ratio <= 1.0, ratio**5, ratio**-2.5)


def elfouhaily_spreading_ratio(k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
    """Delta(k) = tanh[a0 + a_p (c/c_p)^2.5 + a_m (c_m/c)^2.5] of Elfouhaily et al. (1997) (S9b).

    a0 = ln 2 / 4, a_p = 4, a_m = 0.13 u*/c_m, c_m = 0.23 m/s, with Elfouhaily's
    phase speed c(k) (S9, k_m = 370 rad/m) and c_p = c(k_peak). Delta is near 1 (narrow) at the peak and
    falls to 0.2-0.5 at Bragg wavenumbers: short waves spread far more broadly than
    the dominant ones.
    """
    c = elfouhaily_phase_speed(k.clamp_min(1e-6))
    c_peak = elfouhaily_phase_speed(k_peak)
    a_m = 0.13 * friction_velocity(wind_speed) / ELFOUHAILY_CM
    exponent = math.log(2.0) / 4.0 + 4.0 * (c / c_peak) ** 2.5 + a_m * (ELFOUHAILY_CM / c) ** 2.5
    return torch.tanh(exponent)


def elfouhaily_spreading(phi: Tensor, delta: Tensor) -> Tensor:
    """D = (1 + Delta cos 2 phi) / (2 pi) (S9b): centrosymmetric, no propagation direction of its own."""
    return (1.0 + delta * torch.cos(2.0 * phi)) / (2.0 * math.pi)


def opposed_sum(spreading: Spreading, phi: Tensor, k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
    """D(phi) + D(phi + pi): the spreading Bragg scattering sees (R4), for any spreading model.

    Elfouhaily's ratio Delta (the default's) depends on k alone, so it is worked out once for both
    directions: the same values, some thirty operations fewer a facet table.
    """
    if type(spreading) is ElfouhailySpreading:
        delta = elfouhaily_spreading_ratio(k, k_peak, wind_speed)
        return elfouhaily_spreading(phi, delta) + elfouhaily_spreading(phi + math.pi, delta)
    return spreading(phi, k, k_peak, wind_speed) + spreading(phi + math.pi, k, k_peak, wind_speed)


@dataclass(frozen=True)
class Cos2s:
    """Longuet-Higgins cos-2s with a fixed s (the seed's s = 8)."""

    s: float = 8.0

    def __post_init__(self) -> None:
        check_range("s", self.s, 0.0, 1000.0)

    def __call__(self, phi: Tensor, k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
        return cos2s_spreading(phi, self.s)


@dataclass(frozen=True)
class Mitsuyasu:
    """cos-2s with Mitsuyasu's frequency-dependent s (S11)."""

    def __call__(self, phi: Tensor, k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
        s = mitsuyasu_spreading_parameter(k, k_peak, wind_speed)
        half_cos_sq = (0.5 * (1.0 + torch.cos(phi))).clamp_min(0.0)
        return cos2s_normalisation(s) * half_cos_sq**s


@dataclass(frozen=True)
class ElfouhailySpreading:
    """Elfouhaily et al. (1997)'s wavenumber-dependent spreading (S9b), right at Bragg scales.

    The default of ``sim.bragg_spreading``. As ``sim.spreading`` it gives the resolved
    sea no propagation direction (D(phi) = D(phi + pi)): waves run up- and downwind alike.
    """

    def __call__(self, phi: Tensor, k: Tensor, k_peak: Tensor, wind_speed: Tensor) -> Tensor:
        return elfouhaily_spreading(phi, elfouhaily_spreading_ratio(k, k_peak, wind_speed))
