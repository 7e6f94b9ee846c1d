"""Random linear sea surface by FFT synthesis (docs/physics.md §2.3).

Option A (S14): each Fourier bin k carries an independent complex Gaussian
amplitude Z(k) = c(k) sqrt(2 Psi(k) dk_x dk_y) and is a wave travelling along
+k, so a directional spectrum gives a definite propagation direction. A real
field is Re sum_k T(k) Z(k) exp(i k.x) for a per-bin transfer function T (S17);
elevation, slopes and orbital velocities share the one set of amplitudes.

Arrays are indexed [x, y] (azimuth, ground range); wavenumber grids follow
``torch.fft.fftfreq`` order.
"""

import math
from collections.abc import Sequence

import torch
from torch import Tensor

from wakeml.physics.dispersion import angular_frequency


def wavenumber_grid(
    n: int, spacing: float, *, dtype: torch.dtype = torch.float32, device: torch.device | str = "cpu"
) -> tuple[Tensor, Tensor]:
    """Wavenumber components (k_x, k_y) [rad/m] of an n x n grid of ``spacing`` [m].

    Returns:
        Two (n, n) tensors, k_x varying along dim 0 (azimuth), k_y along dim 1.
    """
    k1 = 2.0 * math.pi * torch.fft.fftfreq(n, d=spacing, dtype=dtype, device=device)
    return k1[:, None].expand(n, n), k1[None, :].expand(n, n)


def carried_band(n: int, spacing: float) -> tuple[float, float]:
    """Wavenumber band [k_min, k_max] [rad/m] an n x n grid carries without aliasing (S13).

    k_min = dk/2 excludes the DC bin; k_max = pi/spacing is the Nyquist wavenumber,
    applied as a circle so that the band does not depend on direction, and
    excluded itself: a Nyquist bin is its own mirror and cannot carry a travelling wave.
    """
    dk = 2.0 * math.pi / (n * spacing)
    return 0.5 * dk, math.pi / spacing


def directional_spectrum(
    kx: Tensor, ky: Tensor, omni: Tensor, spreading: Tensor, band: tuple[float, float]
) -> Tensor:
    """Directional elevation spectrum Psi(k) = S(k) D(phi) / k [m^4] on the grid (§0, S13).

    Args:
        kx, ky: wavenumber components [rad/m].
        omni: S(|k|) [m^3], broadcastable to the grid.
        spreading: D(phi - phi_w) [1/rad], broadcastable to the grid.
        band: (k_min, k_max) [rad/m]; Psi is 0 outside [k_min, k_max) (and at DC).
    """
    k = torch.hypot(kx, ky)
    # The relative margin keeps bins on the Nyquist circle out in every precision.
    inside = (k >= band[0]) & (k < band[1] * (1.0 - 1e-5))
    psi = omni * spreading / k.clamp_min(band[0])
    return torch.where(inside, psi, torch.zeros_like(psi))


def amplitude_scale(psi: Tensor, dk: float) -> Tensor:
    """Standard deviation scale sqrt(2 Psi dk^2) [m] of each Option-A bin (S14)."""
    return torch.sqrt(2.0 * psi * dk * dk)


def complex_gaussian(normals: Tensor) -> Tensor:
    """c = (xi_1 + i xi_2)/sqrt(2) from a (..., 2, n, n) block of standard normals (S14)."""
    return scaled_complex_gaussian(normals, math.sqrt(0.5))


def scaled_complex_gaussian(normals: Tensor, half_scale: Tensor | float) -> Tensor:
    """``complex_gaussian(normals) * amplitude_scale`` with the 1/sqrt(2) folded into the scale:
    (xi_1 + i xi_2) sqrt(Psi dk^2), one pass over the grid fewer.

    Args:
        normals: (..., 2, n, n) standard normals.
        half_scale: ``amplitude_scale`` / sqrt(2), broadcastable to (..., n, n) [m] (or a number).
    """
    return torch.complex(normals[..., 0, :, :], normals[..., 1, :, :]) * half_scale


def slope_transfer(kx: Tensor, ky: Tensor) -> tuple[Tensor, Tensor]:
    """Transfer functions of the slopes d zeta/dx <-> i k_x, d zeta/dy <-> i k_y (S17) [rad/m]."""
    return torch.complex(torch.zeros_like(kx), kx), torch.complex(torch.zeros_like(ky), ky)


def orbital_velocity_transfer(kx: Tensor, ky: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Transfer functions of the surface orbital velocities (u, v, w) [1/s] (S17).

    Deep water, linear, e^{i(k.x - omega t)} at t = 0: (u, v) <-> omega k/|k| and
    w <-> -i omega, with omega = +omega(|k|) for the wind sea.
    """
    k = torch.hypot(kx, ky)
    omega = angular_frequency(k)
    k_safe = k.clamp_min(torch.finfo(k.dtype).tiny)
    zero = torch.zeros_like(k)
    u = torch.complex(omega * kx / k_safe, zero)
    v = torch.complex(omega * ky / k_safe, zero)
    w = torch.complex(zero, -omega)
    return u, v, w


def mirror(spectrum: Tensor) -> Tensor:
    """X(-k) over the last two dims of a spectrum in fftfreq order.

    Index i holds X[(-i) mod n]: the flipped array moved on by one, written straight into
    place (a roll of the flip copies it twice more; at 512^2 this is a quarter of the time).
    """
    flipped = spectrum.flip((-2, -1))
    out = torch.empty_like(spectrum)
    out[..., 1:, 1:] = flipped[..., :-1, :-1]
    out[..., :1, 1:] = flipped[..., -1:, :-1]
    out[..., 1:, :1] = flipped[..., :-1, -1:]
    out[..., :1, :1] = flipped[..., -1:, -1:]
    return out


def hermitian_part(spectrum: Tensor) -> Tensor:
    """(X(k) + conj X(-k)) / 2 over the last two dims: the spectrum of Re(ifft X)."""
    return 0.5 * (spectrum + mirror(spectrum).conj())


def real_field(amplitudes: Tensor, mirrored_conj: Tensor) -> Tensor:
    """Re(ifft2 Z) [the unit of Z] from amplitudes Z and conj(Z(-k)) = ``mirrored_conj``.

    The real part is the transform of the Hermitian part (Z + conj Z(-k)) / 2, whose
    half-spectrum a real inverse FFT takes: half the work of the complex transform, and a
    contiguous result (at 512^2 in complex64 on one thread of an AMD EPYC of x86 family 26,
    0.79 against 1.56 ms, the half-spectrum's sum included). Equal to ``ifft2(Z).real`` to
    float rounding (tested).

    Args:
        amplitudes: complex (..., n, n) spectrum in fftfreq order, ``norm="forward"`` scaling.
        mirrored_conj: conj(Z(-k)), as ``mirror(amplitudes).conj()``.
    """
    size = amplitudes.shape[-2:]
    half = size[-1] // 2 + 1
    hermitian = torch.add(amplitudes[..., :half], mirrored_conj[..., :half]).mul_(0.5)
    return torch.fft.irfft2(hermitian, s=size, norm="forward")


def pair_transfer(first: Tensor, second: Tensor) -> tuple[Tensor, Tensor]:
    """Transfer functions (P, Q) that give two real fields from one inverse FFT.

    For amplitudes Z, the fields f = Re sum Z T1 e^{ikx} and g = Re sum Z T2 e^{ikx}
    are the real and imaginary parts of ifft(Z P + conj(Z(-k)) Q), with
    P = (T1 + i T2)/2 and Q = conj((T1 - i T2)(-k))/2. P and Q depend on the
    transfer functions only, so they are computed once and reused for every scene.
    """
    return 0.5 * (first + 1j * second), 0.5 * mirror(first - 1j * second).conj()


def paired_fields(
    amplitudes: Tensor, mirrored_conj: Tensor, transfer: tuple[Tensor, Tensor]
) -> tuple[Tensor, Tensor]:
    """The two real fields of ``pair_transfer`` for amplitudes Z and conj(Z(-k)) = ``mirrored_conj``."""
    p, q = transfer
    both = torch.fft.ifft2(torch.addcmul(amplitudes * p, mirrored_conj, q), norm="forward")
    return both.real, both.imag


def real_fields(spectra: Sequence[Tensor]) -> list[Tensor]:
    """Re(sum_k X(k) e^{i k.x}) for each spectrum X, two fields per complex inverse FFT.

    The Hermitian parts H_f, H_g of two spectra give real fields, so
    ifft(H_f + i H_g) = f + i g: half the FFTs of one transform per field.

    Args:
        spectra: complex (..., n, n) tensors in fftfreq order.

    Returns:
        Real (..., n, n) fields, in the order given.
    """
    fields: list[Tensor] = []
    for i in range(0, len(spectra), 2):
        pair = spectra[i : i + 2]
        if len(pair) == 1:
            fields.append(torch.fft.ifft2(pair[0], norm="forward").real)
            continue
        f, g = pair
        # H_f + i H_g = ((f + i g) + conj of the mirror of (f - i g)) / 2
        both = torch.fft.ifft2(0.5 * (f + 1j * g + mirror(f - 1j * g).conj()), norm="forward")
        fields.extend((both.real, both.imag))
    return fields
