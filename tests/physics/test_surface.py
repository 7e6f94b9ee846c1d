import math

import pytest
import torch
from scipy.integrate import quad

from wakeml import SarSimulator, Scene
from wakeml.physics import surface
from wakeml.physics.counter_normals import wavenumber_normals
from wakeml.physics.spectra import Jonswap
from wakeml.physics.spreading import Cos2s

N, L = 256, 960.0
SPACING = L / N
DK = 2.0 * math.pi / L


def _psi(wind: float = 6.0, wind_dir_deg: float = 30.0, dtype=torch.float64):
    kx, ky = surface.wavenumber_grid(N, SPACING, dtype=dtype)
    k = torch.hypot(kx, ky)
    u, fetch = torch.tensor(wind, dtype=dtype), torch.tensor(2e4, dtype=dtype)
    spectrum = Jonswap()
    omni = spectrum(k, u, fetch)
    spread = Cos2s(8.0)(
        torch.atan2(ky, kx) - math.radians(wind_dir_deg), k, spectrum.peak_wavenumber(u, fetch), u
    )
    band = surface.carried_band(N, SPACING)
    return kx, ky, surface.directional_spectrum(kx, ky, omni, spread, band), band


def test_grid_variance_matches_the_band_integral():
    _, _, psi, band = _psi()
    grid_variance = float(psi.sum() * DK * DK)
    u, fetch = torch.tensor(6.0, dtype=torch.float64), torch.tensor(2e4, dtype=torch.float64)
    integral = quad(
        lambda k: float(Jonswap()(torch.tensor(k, dtype=torch.float64), u, fetch)), *band, limit=400
    )[0]
    assert grid_variance == pytest.approx(integral, rel=0.02)


def test_mean_elevation_variance_over_realisations_equals_sum_psi_dk2():
    _, _, psi, _ = _psi()
    target = float(psi.sum() * DK * DK)
    scale = surface.amplitude_scale(psi, DK)
    generator = torch.Generator().manual_seed(3)
    variances = []
    for _ in range(40):
        normals = torch.randn((2, N, N), generator=generator, dtype=torch.float64)
        (zeta,) = surface.real_fields([surface.complex_gaussian(normals) * scale])
        variances.append(float(zeta.pow(2).mean()))
    mean = sum(variances) / len(variances)
    spread = (sum((v - mean) ** 2 for v in variances) / (len(variances) - 1)) ** 0.5
    assert abs(mean - target) < 3.0 * spread / math.sqrt(len(variances))
    assert mean == pytest.approx(target, rel=0.05)


def test_paired_inverse_ffts_equal_single_ones():
    generator = torch.Generator().manual_seed(0)
    spectra = [torch.randn(2, 64, 64, dtype=torch.complex128, generator=generator) for _ in range(3)]
    paired = surface.real_fields(spectra)
    for field, spectrum in zip(paired, spectra, strict=True):
        assert torch.allclose(field, torch.fft.ifft2(spectrum, norm="forward").real, atol=1e-12)


def test_factorised_pairs_equal_the_general_pairing():
    generator = torch.Generator().manual_seed(4)
    z = torch.randn(2, 48, 48, dtype=torch.complex128, generator=generator)
    t1, t2 = (torch.randn(48, 48, dtype=torch.complex128, generator=generator) for _ in range(2))
    f, g = surface.paired_fields(z, surface.mirror(z).conj(), surface.pair_transfer(t1, t2))
    ef, eg = surface.real_fields([z * t1, z * t2])
    assert torch.allclose(f, ef, atol=1e-12) and torch.allclose(g, eg, atol=1e-12)


@pytest.mark.parametrize("shape", [(2, 8, 8), (3, 7, 10), (1, 1, 5)])
def test_mirror_holds_x_at_minus_k(shape):
    x = torch.randn(shape, dtype=torch.complex128, generator=torch.Generator().manual_seed(1))
    rows = (-torch.arange(shape[-2])) % shape[-2]
    cols = (-torch.arange(shape[-1])) % shape[-1]
    assert torch.equal(surface.mirror(x), x[:, rows][:, :, cols])


def test_hermitian_part_gives_the_same_real_field():
    x = torch.randn(32, 32, dtype=torch.complex128)
    assert torch.allclose(
        torch.fft.ifft2(surface.hermitian_part(x)).imag, torch.zeros(32, 32, dtype=torch.float64), atol=1e-14
    )
    assert torch.allclose(
        torch.fft.ifft2(surface.hermitian_part(x)).real, torch.fft.ifft2(x).real, atol=1e-14
    )


@pytest.mark.parametrize(
    ("shape", "dtype", "tolerance"),
    [
        ((2, 32, 32), torch.complex128, 1e-14),
        ((1, 33, 33), torch.complex128, 1e-14),
        ((1, 64, 64), torch.complex64, 1e-6),
    ],
)
def test_real_field_is_the_real_part_of_the_inverse_transform(shape, dtype, tolerance):
    z = torch.randn(shape, dtype=dtype, generator=torch.Generator().manual_seed(3))
    field = surface.real_field(z, surface.mirror(z).conj())
    expected = torch.fft.ifft2(z, norm="forward").real
    assert field.shape == expected.shape and field.dtype == expected.dtype and field.is_contiguous()
    assert (field - expected).abs().max() <= tolerance * expected.abs().max()


@pytest.mark.parametrize("wind_dir", [0.0, 135.0, 270.0])
def test_sea_propagates_towards_the_wind(wind_dir):
    # Under a crest the orbital velocity points along the propagation: <zeta u_wind> > 0.
    kx, ky, psi, _ = _psi(wind_dir_deg=wind_dir)
    normals = torch.randn((2, N, N), generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    z = surface.complex_gaussian(normals) * surface.amplitude_scale(psi, DK)
    u_tf, v_tf, _ = surface.orbital_velocity_transfer(kx, ky)
    zeta, u, v = surface.real_fields([z, z * u_tf, z * v_tf])
    along = u * math.cos(math.radians(wind_dir)) + v * math.sin(math.radians(wind_dir))
    across = -u * math.sin(math.radians(wind_dir)) + v * math.cos(math.radians(wind_dir))
    correlation = float((zeta * along).mean()) / float(zeta.std() * along.std())
    assert correlation > 0.8
    assert abs(float((zeta * across).mean())) / float(zeta.std() * across.std()) < 0.2


def test_slopes_are_the_gradient_of_the_elevation():
    kx, ky, psi, _ = _psi()
    normals = torch.randn((2, N, N), generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    z = surface.complex_gaussian(normals) * surface.amplitude_scale(psi, DK)
    sx_tf, sy_tf = surface.slope_transfer(kx, ky)
    zeta, sx, _sy = surface.real_fields([z, z * sx_tf, z * sy_tf])
    # A central difference along dim 0 (x) has the exact transfer function i sin(k_x d)/d.
    dx = (torch.roll(zeta, -1, 0) - torch.roll(zeta, 1, 0)) / (2 * SPACING)
    dy = (torch.roll(zeta, -1, 1) - torch.roll(zeta, 1, 1)) / (2 * SPACING)
    cdx, cdy = surface.real_fields(
        [z * 1j * torch.sin(kx * SPACING) / SPACING, z * 1j * torch.sin(ky * SPACING) / SPACING]
    )
    assert torch.allclose(dx, cdx, atol=1e-12) and torch.allclose(dy, cdy, atol=1e-12)
    # and, for the long waves that dominate, approaches the spectral slope.
    assert float((dx - sx).norm() / sx.norm()) < 0.6
    assert float((dx * sx).sum() / (dx.norm() * sx.norm())) > 0.9


def test_carried_band():
    low, high = surface.carried_band(512, 1.875)
    assert low == pytest.approx(math.pi / 960.0)
    assert high == pytest.approx(math.pi / 1.875)


def test_wavenumber_normals_are_shared_by_every_grid_and_standard_normal():
    coarse, fine = wavenumber_normals(5, 2, 96), wavenumber_normals(5, 2, 160)
    index = {int(k): i for i, k in enumerate(torch.fft.fftfreq(160, 1 / 160).round().long())}
    pick = torch.tensor([index[int(k)] for k in torch.fft.fftfreq(96, 1 / 96).round().long()])
    assert torch.equal(coarse, fine[:, pick][:, :, pick])  # the same draw for the same wavenumber
    draws = wavenumber_normals(9, 2, 512).double()
    assert abs(float(draws.mean())) < 0.01 and abs(float(draws.std()) - 1) < 0.01
    assert abs(float((draws**4).mean()) - 3) < 0.05  # Gaussian kurtosis
    other = wavenumber_normals(10, 2, 512).double()
    assert abs(float((draws * other).mean())) < 0.01  # seeds independent
    assert not torch.equal(draws[0], draws[1])  # and channels


def test_a_coarse_preset_draws_the_reference_sea_in_the_band_they_share():
    scene = [Scene(seed=3)]
    spectra = {}
    for n in (96, 192):
        sim = SarSimulator(
            {"scene_size_m": 240.0, "grid_size": n, "output_size": 57, "sea_draws": "wavenumber"}
        )
        elevation = sim.simulate(scene, outputs=["sea_elevation"])["sea_elevation"][0].double()
        spectra[n] = torch.fft.fft2(elevation) / elevation.numel()
    index = {int(k): i for i, k in enumerate(torch.fft.fftfreq(192, 1 / 192).round().long())}
    signed = torch.fft.fftfreq(96, 1 / 96).round().long()
    pick = torch.tensor([index[int(k)] for k in signed])
    fine = spectra[192][pick][:, pick]
    inside = (signed[:, None] ** 2 + signed[None, :] ** 2).double().sqrt() < 0.9 * 48
    gap = (spectra[96] - fine)[inside].abs().norm() / fine[inside].abs().norm()
    assert float(gap) < 1e-5


def test_scaled_complex_gaussian_is_the_complex_gaussian_times_its_scale():
    normals = torch.randn(3, 2, 8, 8, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    scale = torch.rand(8, 8, dtype=torch.float64)
    expected = surface.complex_gaussian(normals) * scale
    torch.testing.assert_close(surface.scaled_complex_gaussian(normals, scale * math.sqrt(0.5)), expected)
