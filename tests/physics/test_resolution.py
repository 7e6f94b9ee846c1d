import math

import pytest
import torch

from wakeml.physics import resolution
from wakeml.physics.resolution import fwhm_to_sigma, gaussian_response_transfer, resolve_and_resample

N, SPACING, M = 256, 960.0 / 256, 113


def test_fwhm_convention():
    assert fwhm_to_sigma(3.3) == pytest.approx(1.4014, abs=1e-4)
    sigma = fwhm_to_sigma(3.3)
    half = math.exp(-0.5 * (1.65 / sigma) ** 2)
    assert half == pytest.approx(0.5)


def test_mean_is_kept_and_constants_stay_constant():
    field = torch.rand(2, N, N, dtype=torch.float64)
    out = resolve_and_resample(field, SPACING, 3.3, 3.3, M)
    assert out.shape == (2, M, M)
    assert torch.allclose(out.mean(dim=(1, 2)), field.mean(dim=(1, 2)), rtol=1e-12)
    flat = resolve_and_resample(torch.full((1, N, N), 2.5, dtype=torch.float64), SPACING, 3.3, 3.3, M)
    assert torch.allclose(flat, torch.full_like(flat, 2.5))


def test_a_sinusoid_is_attenuated_by_the_response_and_sampled_exactly():
    extent = N * SPACING
    cycles = 20
    k = 2 * math.pi * cycles / extent
    x = torch.arange(N, dtype=torch.float64)[:, None] * SPACING
    field = (1.0 + 0.5 * torch.cos(k * x)).expand(N, N)[None]
    out = resolve_and_resample(field, SPACING, 10.0, 3.3, M)
    x_out = torch.arange(M, dtype=torch.float64)[:, None] * (extent / M)
    gain = float(gaussian_response_transfer(torch.tensor(k, dtype=torch.float64), 10.0))
    expected = (1.0 + 0.5 * gain * torch.cos(k * x_out)).expand(M, M)
    assert torch.allclose(out[0], expected, atol=1e-10)


@pytest.mark.parametrize(("n", "size"), [(320, 294), (96, 57), (64, 64), (65, 33), (65, 32), (64, 1)])
def test_the_band_is_the_spectrums_rows_of_the_output_frequencies_weighed_by_the_response(n, size):
    field = torch.rand(2, n, n, dtype=torch.float64, generator=torch.Generator().manual_seed(n))
    spectrum = torch.fft.rfft2(field)
    rows = (torch.fft.fftfreq(size) * size).round().long()  # the output's frequencies, in cycles
    cols = torch.arange(size // 2 + 1)
    k_rows, k_cols = (2 * math.pi * index.double() / (n * SPACING) for index in (rows, cols))
    response = gaussian_response_transfer(k_rows, 3.3)[:, None] * gaussian_response_transfer(k_cols, 5.0)
    band = spectrum[:, rows.remainder(n)][:, :, cols] * (response * (size / n) ** 2)
    expected = torch.fft.irfft2(band, s=(size, size))
    assert torch.equal(resolve_and_resample(field, SPACING, 3.3, 5.0, size), expected)


def test_output_larger_than_grid_is_refused():
    with pytest.raises(ValueError, match="exceeds"):
        resolve_and_resample(torch.zeros(1, 32, 32), 1.0, 3.3, 3.3, 64)


@pytest.mark.parametrize(
    ("shape", "size", "dtype", "tolerance"),
    [
        ((2, 291, 291), 227, torch.float32, 1e-6),
        ((1, 40, 57), 31, torch.float64, 1e-14),
        ((3, 16, 16), 23, torch.float32, 1e-6),  # upsampling
    ],
)
def test_resize_equals_torch_interpolate_to_float_rounding(shape, size, dtype, tolerance):
    images = torch.rand(shape, generator=torch.Generator().manual_seed(size), dtype=dtype) - 0.05
    expected = torch.nn.functional.interpolate(
        images[:, None], size=(size, size), mode="bicubic", antialias=True, align_corners=False
    )[:, 0].clamp_min(0.0)
    resized = resolution.resize_images(images, size)
    assert resized.shape == (shape[0], size, size) and resized.dtype == dtype and resized.is_contiguous()
    assert float(resized.min()) >= 0.0
    assert float((resized - expected).abs().max()) <= tolerance * float(expected.abs().max())
