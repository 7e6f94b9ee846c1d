import math

import pytest
import torch
from scipy.integrate import dblquad, quad

from wakeml.physics import kelvin
from wakeml.physics.constants import GRAVITY


def _quadrature_kochin(hull: kelvin.Hull, kx: float, k: float) -> float:
    """Im H from (K2) by 2-D quadrature of the hull's own offsets (its real part vanishes)."""
    a, t = hull.length / 2, hull.draft

    def dy_dx(x: float, z: float) -> float:
        section = 1.0 - z**2 / t**2 if hull.form == "wigley" else 1.0
        return -4.0 * hull.beam * x / hull.length**2 * section

    # H = int int dY/dx e^{kz} e^{-i kx x}: the imaginary part is -int int dY/dx e^{kz} sin(kx x).
    value, _ = dblquad(lambda z, x: -dy_dx(x, z) * math.exp(k * z) * math.sin(kx * x), -a, a, -t, 0.0)
    return value


@pytest.mark.parametrize("form", ["wigley", "wall_sided"])
@pytest.mark.parametrize(("kx", "k"), [(0.02, 0.03), (0.1, 0.4), (0.5, 0.9), (1e-5, 1e-5), (2.0, 3.0)])
def test_hull_integrals_equal_quadrature(form, kx, k):
    hull = kelvin.Hull(length=100.0, beam=15.0, draft=6.0, form=form)
    closed = float(hull.kochin(torch.tensor(kx, dtype=torch.float64), torch.tensor(k, dtype=torch.float64)))
    assert closed == pytest.approx(_quadrature_kochin(hull, kx, k), rel=1e-6, abs=1e-12)


def test_depth_factors_have_their_limits():
    q = torch.tensor([0.0, 1e-9], dtype=torch.float64)
    assert torch.allclose(
        kelvin.wall_sided_depth_factor(q, 6.0), torch.tensor([6.0, 6.0], dtype=torch.float64)
    )
    assert torch.allclose(kelvin.wigley_depth_factor(q, 6.0), torch.tensor([4.0, 4.0], dtype=torch.float64))
    s = torch.tensor([0.049, 0.051], dtype=torch.float64)  # both sides of the series switch
    w = kelvin.wigley_depth_factor(s / 6.0, 6.0)
    assert float(w[0] - w[1]) == pytest.approx(0.002 * 6.0 / 4.0, rel=0.05)


def test_kelvin_geometry_reference_numbers():
    assert math.degrees(kelvin.KELVIN_HALF_ANGLE) == pytest.approx(19.4712, abs=1e-4)
    assert math.degrees(kelvin.CUSP_WAVE_ANGLE) == pytest.approx(35.2644, abs=1e-4)
    for speed, wavelength, k0 in ((5.0, 16.012, 0.39240), (10.0, 64.049, 0.09810), (20.0, 256.195, 0.02453)):
        assert kelvin.transverse_wavelength(speed) == pytest.approx(wavelength, abs=1e-3)
        assert kelvin.kelvin_wavenumber(speed) == pytest.approx(k0, abs=1e-5)


def test_michell_resistance_from_the_amplitudes_matches_the_classical_integral():
    # R from the free-wave amplitudes, (pi rho U^2 / 2) int |A|^2 cos^3, against Michell's
    # (4 rho g^2 / (pi U^2)) int_1^inf (P^2 + Q^2) lambda^2 / sqrt(lambda^2 - 1) d lambda, with P, Q
    # by quadrature of the hull offsets.
    hull = kelvin.Hull(length=100.0, beam=15.0, draft=6.0)
    speed, rho = 10.0, 1025.0
    theta = torch.linspace(
        -0.5 * math.pi * (1 - 1e-7), 0.5 * math.pi * (1 - 1e-7), 400_001, dtype=torch.float64
    )
    amplitude = kelvin.free_wave_amplitude(theta, hull, speed)
    from_amplitudes = (
        0.5 * math.pi * rho * speed**2 * float(torch.trapezoid(amplitude**2 * torch.cos(theta) ** 3, theta))
    )
    k0 = kelvin.kelvin_wavenumber(speed)

    def kochin(kx: float, k: float) -> float:
        # The Wigley offsets are separable: two 1-D quadratures of the same definition (K2).
        along = quad(
            lambda x: 4.0 * hull.beam * x / hull.length**2 * math.sin(kx * x), -50.0, 50.0, limit=200
        )[0]
        down = quad(lambda z: (1.0 - z**2 / 36.0) * math.exp(k * z), -6.0, 0.0)[0]
        return along * down

    def integrand(lam: float) -> float:
        return kochin(k0 * lam, k0 * lam * lam) ** 2 * lam**2 / math.sqrt(lam * lam - 1.0)

    # Substitute lambda = 1 + s^2 to remove the endpoint singularity.
    classical = quad(lambda s: 2 * s * integrand(1.0 + s * s), 1e-9, 6.0, limit=200)[0]
    classical *= 4.0 * rho * GRAVITY**2 / (math.pi * speed**2)
    assert from_amplitudes == pytest.approx(classical, rel=2e-3)
    assert kelvin.michell_resistance(hull, speed, rho) == pytest.approx(classical, rel=2e-3)


def test_amplitude_is_linear_in_beam():
    theta = torch.linspace(-1.2, 1.2, 101, dtype=torch.float64)
    narrow = kelvin.free_wave_amplitude(theta, kelvin.Hull(100.0, 10.0, 6.0), 8.0)
    wide = kelvin.free_wave_amplitude(theta, kelvin.Hull(100.0, 20.0, 6.0), 8.0)
    assert torch.allclose(wide, 2.0 * narrow, rtol=1e-12)
