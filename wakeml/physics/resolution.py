"""The SAR impulse response and the resampling to the output grid (docs/physics.md §4.5)."""

import functools
import math
import warnings

import torch
from torch import Tensor


def fwhm_to_sigma(fwhm: float) -> float:
    """Standard deviation of a Gaussian of full width at half maximum ``fwhm`` (same unit)."""
    return fwhm / (2.0 * math.sqrt(2.0 * math.log(2.0)))


def gaussian_response_transfer(k: Tensor, fwhm: float) -> Tensor:
    """Fourier transform of a unit-area Gaussian impulse response: exp(-sigma^2 k^2 / 2).

    Args:
        k: wavenumber [rad/m].
        fwhm: resolution, the response's full width at half maximum [m].
    """
    sigma = fwhm_to_sigma(fwhm)
    return torch.exp(-0.5 * (sigma * k) ** 2)


def resize_images(images: Tensor, size: int) -> Tensor:
    """Interpolate (B, H, W) images to (B, size, size): bicubic with antialiasing, as image
    software resizes a picture (the seed's last step, to 227 x 227), clamped at 0 because the
    bicubic kernel overshoots next to dark pixels.

    The weights are those of ``torch.nn.functional.interpolate``; on the CPU they are applied
    as two sparse products (each output row and column is a few taps), which takes under half
    the time of interpolate's kernel and equals it to float rounding (tested). The simulator
    runs the same sums by a C kernel under ``sim.native`` (``wakeml.physics.resize_native``).
    """
    if images.shape[-1] == size and images.shape[-2] == size:
        return images
    if images.shape[0] == 0:
        return images.new_empty((0, size, size))
    if images.device.type != "cpu":
        return _interpolated(images[:, None], (size, size))[:, 0].clamp_min(0.0)
    rows = resize_weights(images.shape[-2], size, images.dtype)
    cols = resize_weights(images.shape[-1], size, images.dtype)
    # (cols (rows X)^T)^T = rows X cols^T, image by image: a batch's transposes cost more than the loop.
    out = [torch.sparse.mm(cols, torch.sparse.mm(rows, image).T.contiguous()).T for image in images]
    return torch.stack(out).clamp_min_(0.0)


@functools.cache
def resize_weights(source: int, size: int, dtype: torch.dtype) -> Tensor:
    """(size, source) sparse (CSR) weights of ``interpolate``'s antialiased bicubic resize in 1-d.

    Read off by resizing the identity along one axis (the other keeps its size, where the
    kernel's weights are exactly 0 and 1), so they are interpolate's own, normalised as it does.
    """
    dense = _interpolated(torch.eye(source, dtype=dtype)[None, None], (size, source))[0, 0]
    with warnings.catch_warnings():
        # torch calls its sparse CSR layout beta; the product used here is long established.
        warnings.filterwarnings("ignore", message="Sparse CSR tensor support", category=UserWarning)
        return dense.to_sparse_csr()


def _interpolated(images: Tensor, size: tuple[int, int]) -> Tensor:
    """(B, C, H, W) images resized as image software does: bicubic, antialiased."""
    return torch.nn.functional.interpolate(
        images, size=size, mode="bicubic", antialias=True, align_corners=False
    )


def resolve_and_resample(
    intensity: Tensor, spacing: float, resolution_az: float, resolution_rg: float, out_size: int
) -> Tensor:
    """Convolve with the impulse response, then sample on an ``out_size``^2 grid of the same extent.

    Both are done in one spectral step: the spectrum is multiplied by the
    Gaussian response and cropped to the band of the output grid, which is an
    ideal anti-alias filter for a periodic scene and keeps the mean exactly.

    Args:
        intensity: (B, N, N) intensity on the internal grid (periodic).
        spacing: internal grid spacing [m].
        resolution_az, resolution_rg: azimuth and range resolution, as FWHM [m].
        out_size: output pixels per side (<= N).

    Returns:
        (B, out_size, out_size) intensity, same unit as ``intensity``.
    """
    n = intensity.shape[-1]
    if out_size > n:
        raise ValueError(f"output size {out_size} exceeds the internal grid {n}")
    spectrum = torch.fft.rfft2(intensity)
    weights = _band_weights(
        n, out_size, spacing, resolution_az, resolution_rg, intensity.dtype, str(intensity.device)
    )
    # The output's band is the spectrum's first rows and its last ones (fftfreq order): each
    # block is weighed straight into place, one pass where a gather per axis and a product were three.
    positive = (out_size + 1) // 2
    negative = out_size - positive
    cropped = spectrum.new_empty((*spectrum.shape[:-2], out_size, weights.shape[-1]))
    columns = slice(0, weights.shape[-1])
    torch.mul(spectrum[..., :positive, columns], weights[:positive], out=cropped[..., :positive, :])
    torch.mul(spectrum[..., n - negative :, columns], weights[positive:], out=cropped[..., positive:, :])
    return torch.fft.irfft2(cropped, s=(out_size, out_size))


@functools.cache
def _band_weights(
    n: int,
    out_size: int,
    spacing: float,
    resolution_az: float,
    resolution_rg: float,
    dtype: torch.dtype,
    device: str,
) -> Tensor:
    """(out_size, out_size // 2 + 1): the Gaussian response on the output grid's band, in
    ``rfft2``'s order, times the (out_size / n)^2 that keeps the mean through the resampling."""
    extent = n * spacing
    rows = (torch.fft.fftfreq(out_size, device=device) * out_size).round().to(torch.int64)
    cols = torch.arange(out_size // 2 + 1, device=device)
    kx = 2.0 * math.pi * rows.to(dtype) / extent
    ky = 2.0 * math.pi * cols.to(dtype) / extent
    response = (
        gaussian_response_transfer(kx, resolution_az)[:, None]
        * gaussian_response_transfer(ky, resolution_rg)[None, :]
    )
    return response * (out_size / n) ** 2
