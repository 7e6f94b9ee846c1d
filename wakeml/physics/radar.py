"""SAR geometry, Bragg scattering, the facet model and the hydrodynamic MTF (docs/physics.md §4.1-4.3).

Look geometry: the radar looks along +y (ground range away from the radar),
with unit look vector l = (0, sin theta, -cos theta) from radar to surface.
Angles are in radians.
"""

import math
from collections.abc import Callable
from typing import Literal

import torch
from torch import Tensor

from wakeml.physics.breaking_zones import breaking_zone_nrcs
from wakeml.physics.constants import SPEED_OF_LIGHT

Polarisation = Literal["HH", "VV"]


def radar_wavenumber(frequency_hz: float) -> float:
    """Electromagnetic wavenumber k_e = 2 pi f / c [rad/m] (R2); 202.25 rad/m at 9.65 GHz."""
    return 2.0 * math.pi * frequency_hz / SPEED_OF_LIGHT


def slant_range(altitude_m: Tensor | float, incidence: Tensor | float) -> Tensor:
    """Flat-earth slant range R = H / cos(theta) [m] (R1)."""
    return torch.as_tensor(altitude_m) / torch.cos(torch.as_tensor(incidence))


def range_to_velocity_ratio(
    altitude_m: Tensor | float, platform_velocity: float, incidence: Tensor | float
) -> Tensor:
    """beta = R / V [s] from the flat-earth geometry (R1): 71.97 / 80.19 / 95.65 s at 20 / 32.5 / 45 deg."""
    return slant_range(altitude_m, incidence) / platform_velocity


def bragg_wavenumber(k_e: float, incidence: Tensor) -> Tensor:
    """Resonant Bragg wavenumber k_B = 2 k_e sin(theta) [rad/m] (R3)."""
    return 2.0 * k_e * torch.sin(incidence)


def scattering_coefficient(incidence: Tensor, permittivity: complex, polarisation: Polarisation) -> Tensor:
    """First-order SPM scattering coefficient g_pp(theta) (R5), complex and dimensionless.

    g_HH = (eps - 1) / (cos t + sqrt(eps - sin^2 t))^2;
    g_VV = (eps - 1)(eps (1 + sin^2 t) - sin^2 t) / (eps cos t + sqrt(eps - sin^2 t))^2.
    """
    cdtype = torch.complex128 if incidence.dtype == torch.float64 else torch.complex64
    eps = torch.tensor(permittivity, dtype=cdtype, device=incidence.device)
    cos_t = torch.cos(incidence).to(cdtype)
    sin2 = (torch.sin(incidence) ** 2).to(cdtype)
    root = torch.sqrt(eps - sin2)
    if polarisation == "HH":
        return (eps - 1.0) / (cos_t + root) ** 2
    if polarisation == "VV":
        return (eps - 1.0) * (eps * (1.0 + sin2) - sin2) / (eps * cos_t + root) ** 2
    raise ValueError(f"polarisation {polarisation!r} is not one of 'HH', 'VV'")


def bragg_nrcs(k_e: float, cos_incidence: Tensor, coefficient_sq: Tensor, psi_pair: Tensor) -> Tensor:
    """Bragg NRCS sigma0 = 8 pi k_e^4 cos^4(theta) |g|^2 [Psi(k_B, phi) + Psi(k_B, phi + pi)] (R4), linear.

    Args:
        k_e: radar wavenumber [rad/m].
        cos_incidence: cosine of the (local) incidence.
        coefficient_sq: |g_pp|^2 at that incidence.
        psi_pair: Psi(k_B, phi_r) + Psi(k_B, phi_r + pi) [m^4].
    """
    return 8.0 * math.pi * k_e**4 * cos_incidence**4 * coefficient_sq * psi_pair


def local_incidence_cosine(incidence: Tensor, slope_x: Tensor, slope_y: Tensor) -> Tensor:
    """cos(theta_l) = (cos theta + s_y sin theta) / sqrt(1 + s_x^2 + s_y^2) (R6).

    A facet rising away from the radar (s_y > 0) faces it: theta_l < theta.
    """
    norm = torch.sqrt(1.0 + slope_x**2 + slope_y**2)
    return (torch.cos(incidence) + slope_y * torch.sin(incidence)) / norm


def coefficient_terms(
    local_incidence: Tensor, permittivity: complex, polarisation: Polarisation
) -> tuple[Tensor, Tensor, Tensor]:
    """Terms (a, b, c) of the polarisation-mixed |(1 - w) g_co + w g_cross|^2 = a + w (b + w c) (R6).

    a = |g_co|^2, b = 2 Re(conj(g_co) (g_cross - g_co)), c = |g_cross - g_co|^2, at
    ``local_incidence`` [rad]; co is ``polarisation`` and cross the other one.
    """
    other: Polarisation = "VV" if polarisation == "HH" else "HH"
    g_co = scattering_coefficient(local_incidence, permittivity, polarisation)
    delta = scattering_coefficient(local_incidence, permittivity, other) - g_co
    return g_co.abs() ** 2, 2.0 * (g_co.conj() * delta).real, delta.abs() ** 2


def slope_variances(k: Tensor, phi: Tensor, psi: Tensor) -> tuple[Tensor, Tensor]:
    """<s_x^2> and <s_y^2> of the waves in a band: the integrals of k_x^2 Psi and k_y^2 Psi over d^2k (R14).

    In polar form d^2k = k dk dphi, so <s_x^2> = int int k^3 cos^2(phi) Psi(k, phi) dphi dk,
    evaluated by the trapezoidal rule over ln k and over phi.

    Args:
        k: (K,) wavenumbers [rad/m], increasing (log-spaced is best).
        phi: (P,) directions [rad] covering a full turn, uniformly spaced, endpoint excluded.
        psi: (..., K, P) the directional spectrum Psi(k, phi) [m^4].

    Returns:
        The two variances (dimensionless), shaped as ``psi`` without its last two dimensions.
    """
    dphi = 2.0 * math.pi / phi.shape[0]
    weight = (k**4)[:, None]  # k^3 Psi dk = k^4 Psi d(ln k)
    log_k = torch.log(k)
    along = torch.trapezoid((weight * torch.cos(phi) ** 2 * psi).sum(-1) * dphi, log_k, dim=-1)
    across = torch.trapezoid((weight * torch.sin(phi) ** 2 * psi).sum(-1) * dphi, log_k, dim=-1)
    return along, across


def facet_nrcs(
    incidence: Tensor,
    slope_x: Tensor,
    slope_y: Tensor,
    k_e: float,
    psi_pair: Callable[[Tensor, Tensor], Tensor],
    coefficients: Callable[[Tensor], tuple[Tensor, Tensor, Tensor]],
    min_local_incidence: float,
    breaking: tuple[Tensor, Tensor] | None = None,
) -> Tensor:
    """Two-scale (composite) NRCS of resolved facets (R6), linear.

    Each facet scatters as Bragg (R4) at its local incidence theta_l, from the
    Bragg waves along the facet-tangent projection of the look vector, with the
    polarisation mixing of Romeiser & Alpers (1997) and the area weighting
    cos(theta - s_p) / (cos theta cos s_p) = 1 + s_y tan(theta). Shadowed facets
    (cos theta_l <= 0) return 0; near-specular facets are evaluated at
    ``min_local_incidence``, below which first-order Bragg scattering is not valid.

    Args:
        incidence: nominal incidence theta [rad], broadcastable to the slopes.
        slope_x, slope_y: resolved surface slopes along azimuth and ground range.
        k_e: radar wavenumber [rad/m].
        psi_pair: Psi(k, phi) + Psi(k, phi + pi) [m^4] for k [rad/m], phi [rad]
            (only defined modulo pi, which is all Bragg scattering needs).
        coefficients: cos(theta_l) -> the terms (a, b, c) of ``coefficient_terms``.
        min_local_incidence: lower bound on theta_l [rad].
        breaking: the breaking zones (R16) as (q, r), broadcastable to the slopes: each facet
            then returns (1 - q) sigma_Bragg + q r sigma_wb(theta_l), r the factor of their
            mean lean (``breaking_zone_tilt_factor``); None for Bragg alone.
    """
    bragg, zones = facet_scattering(
        incidence, slope_x, slope_y, k_e, psi_pair, coefficients, min_local_incidence, breaking is not None
    )
    if breaking is None or zones is None:
        return bragg
    fraction, tilt_factor = breaking
    return torch.lerp(bragg, tilt_factor * zones, fraction)


def facet_scattering(
    incidence: Tensor,
    slope_x: Tensor,
    slope_y: Tensor,
    k_e: float,
    psi_pair: Callable[[Tensor, Tensor], Tensor],
    coefficients: Callable[[Tensor], tuple[Tensor, Tensor, Tensor]],
    min_local_incidence: float,
    breaking_zones: bool = False,
) -> tuple[Tensor, Tensor | None]:
    """The two returns of a facet that ``facet_nrcs`` mixes: Bragg's, and that of breaking zones.

    Both are per unit horizontal area (the area weighting applied) and 0 on shadowed facets;
    ``facet_nrcs`` is lerp(Bragg, r zones, q). The arguments are those of ``facet_nrcs``.

    Returns:
        sigma_Bragg (R4, R6) and, when ``breaking_zones``, sigma_wb(theta_l) (R16), else None.
    """
    slope_x_sq = slope_x * slope_x
    norm_sq = 1.0 + slope_x_sq + slope_y * slope_y
    inv_norm = torch.rsqrt(norm_sq)
    sin_t, cos_t = torch.sin(incidence), torch.cos(incidence)
    cos_l = (cos_t + slope_y * sin_t) * inv_norm
    cos_used = cos_l.clamp(0.0, math.cos(min_local_incidence))
    cos_sq = cos_used * cos_used
    sin_sq = 1.0 - cos_sq
    # Horizontal direction (mod pi) of the facet-tangent projection of the look vector.
    lean = cos_l * inv_norm
    tangent_y = sin_t - lean * slope_y
    tangent_y = torch.where(tangent_y == 0, torch.finfo(tangent_y.dtype).tiny, tangent_y)
    phi_bragg = 0.5 * math.pi + torch.atan(lean * slope_x / tangent_y)
    k_bragg = 2.0 * k_e * sin_sq.sqrt()
    # Out-of-plane tilt s_t: sin^2 s_t = s_x^2 / (1 + s_x^2 + s_y^2), the weight of the cross term.
    cross = (slope_x_sq / (norm_sq * sin_sq)).clamp(0.0, 1.0)
    a, b, c = coefficients(cos_used)
    coefficient_sq = a + cross * (b + cross * c)
    # The area weighting, and 0 on the facets the radar does not see.
    area = torch.where(cos_l > 0, 1.0 + slope_y * (sin_t / cos_t), 0.0)
    bragg = bragg_nrcs(k_e, cos_used, coefficient_sq, psi_pair(k_bragg, phi_bragg)) * area
    zones = breaking_zone_nrcs(cos_l) * area if breaking_zones else None
    return bragg, zones


def hydrodynamic_mtf(kx: Tensor, ky: Tensor, omega: Tensor, relaxation_rate: float = 0.5) -> Tensor:
    """Hydrodynamic modulation transfer function T^h [rad/m] (R8), look direction +y.

    T^h = 4.5 omega (k_y^2/k) (omega - i mu) / (omega^2 + mu^2), with the signed
    frequency omega of each component (sea: +sqrt(g k); wake: k . V_s).

    Args:
        kx, ky: wavenumber components [rad/m].
        omega: signed angular frequency [rad/s].
        relaxation_rate: mu [1/s] (0.5 in Hasselmann & Hasselmann 1991).
    """
    k = torch.hypot(kx, ky).clamp_min(torch.finfo(kx.dtype).tiny)
    scale = 4.5 * omega * ky**2 / k / (omega**2 + relaxation_rate**2)
    return torch.complex(scale * omega, -scale * relaxation_rate)


def radial_velocity_transfer(kx: Tensor, ky: Tensor, omega: Tensor, incidence: Tensor) -> Tensor:
    """Transfer function of the line-of-sight velocity toward the radar T^v [1/s] (R10).

    u_r = w cos theta - u_y sin theta, so T^v = -omega (sin theta k_y/k + i cos theta).
    """
    k = torch.hypot(kx, ky).clamp_min(torch.finfo(kx.dtype).tiny)
    return torch.complex(-omega * torch.sin(incidence) * ky / k, -omega * torch.cos(incidence))
