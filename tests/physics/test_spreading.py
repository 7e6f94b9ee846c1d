import math

import pytest
import torch
from scipy.integrate import quad

from wakeml.physics import spreading

# docs/physics.md §8.1
C_OF_S = {1: 0.318310, 2: 0.424413, 4: 0.582052, 8: 0.810441, 16: 1.137228, 50: 1.999704}


@pytest.mark.parametrize("s", list(C_OF_S))
def test_cos2s_normalisation(s):
    assert float(spreading.cos2s_normalisation(float(s))) == pytest.approx(C_OF_S[s], abs=1e-6)


def test_normalisation_survives_large_s_in_float32():
    c = spreading.cos2s_normalisation(torch.tensor(400.0, dtype=torch.float32))
    assert torch.isfinite(c) and float(c) == pytest.approx(math.sqrt(400.0 / (4.0 * math.pi)), rel=2e-3)


def _integral(model, k: float, k_peak: float = 0.5, wind: float = 6.0) -> float:
    def d(phi: float) -> float:
        t = torch.tensor(phi, dtype=torch.float64)
        return float(model(t, torch.tensor(k, dtype=torch.float64), torch.tensor(k_peak), torch.tensor(wind)))

    # Small s makes a cusp at phi = +-pi: integrate over (-pi, pi) with its ends as breakpoints.
    return quad(d, -math.pi, math.pi, limit=400, epsabs=1e-10)[0]


@pytest.mark.parametrize("s", [1.0, 8.0, 50.0])
def test_cos2s_integrates_to_one(s):
    assert _integral(spreading.Cos2s(s), 1.0) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("k", [0.1, 0.5, 2.0, 200.0])
def test_mitsuyasu_integrates_to_one(k):
    assert _integral(spreading.Mitsuyasu(), k) == pytest.approx(1.0, abs=1e-6)


def test_cos2s_uses_the_half_angle():
    d = spreading.cos2s_spreading(torch.tensor([0.0, math.pi / 2, math.pi]), 8.0)
    assert float(d[1] / d[0]) == pytest.approx(2.0**-8, rel=1e-5)
    assert float(d[2]) == pytest.approx(0.0, abs=1e-12)


def test_mitsuyasu_s_max_reference_values():
    from wakeml.physics.spectra import Jonswap

    model = Jonswap(peak_law="hasselmann")
    fetch = torch.tensor(2e4, dtype=torch.float64)
    for wind, s_max in ((3.0, 19.2), (6.0, 6.1)):
        u = torch.tensor(wind, dtype=torch.float64)
        k_p = model.peak_wavenumber(u, fetch)
        assert float(spreading.mitsuyasu_spreading_parameter(k_p, k_p, u)) == pytest.approx(s_max, abs=0.1)


@pytest.mark.parametrize("model", [spreading.Cos2s(8.0), spreading.Cos2s(2.5), spreading.Mitsuyasu()])
def test_opposed_sum_is_d_of_phi_plus_d_of_phi_plus_pi(model):
    phi = torch.linspace(-7.0, 7.0, 101, dtype=torch.float64)
    k, k_peak, wind = torch.full_like(phi, 150.0), torch.tensor(0.5), torch.tensor(6.0)
    expected = model(phi, k, k_peak, wind) + model(phi + math.pi, k, k_peak, wind)
    assert torch.allclose(spreading.opposed_sum(model, phi, k, k_peak, wind), expected, rtol=1e-12)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_elfouhailys_opposed_sum_shares_its_ratio_and_gives_the_same_values(dtype):
    phi = torch.linspace(-7.0, 7.0, 101, dtype=dtype)
    k = torch.logspace(-2.0, 3.0, 101, dtype=dtype)
    k_peak, wind = torch.tensor(0.3, dtype=dtype), torch.tensor(7.0, dtype=dtype)
    model = spreading.ElfouhailySpreading()
    expected = model(phi, k, k_peak, wind) + model(phi + math.pi, k, k_peak, wind)
    assert torch.equal(spreading.opposed_sum(model, phi, k, k_peak, wind), expected)

    class Narrower(spreading.ElfouhailySpreading):  # a plugin's own model: called as it is
        def __call__(self, phi, k, k_peak, wind_speed):
            return 2.0 * super().__call__(phi, k, k_peak, wind_speed)

    assert torch.equal(spreading.opposed_sum(Narrower(), phi, k, k_peak, wind), 2.0 * expected)


def test_elfouhaily_spreading_is_normalised_and_broad_at_bragg_scales():
    k_peak, wind = torch.tensor(0.5, dtype=torch.float64), torch.tensor(6.0, dtype=torch.float64)
    model = spreading.ElfouhailySpreading()
    for k in (0.5, 200.0):
        total = quad(
            lambda phi, k=k: float(
                model(
                    torch.tensor(phi, dtype=torch.float64), torch.tensor(k, dtype=torch.float64), k_peak, wind
                )
            ),
            -math.pi,
            math.pi,
        )
        assert total[0] == pytest.approx(1.0, abs=1e-9)
    delta = spreading.elfouhaily_spreading_ratio(
        torch.tensor([0.5, 2.0, 200.0], dtype=torch.float64), k_peak, wind
    )
    # Narrow near the peak, broad (0.2-0.5) at X-band Bragg wavenumbers.
    assert float(delta[0]) > 0.95 and 0.2 < float(delta[2]) < 0.5 and bool((delta.diff() < 0).all())


def test_elfouhaily_spreading_has_a0_at_the_phase_speed_minimum():
    # At c = c_m the short-wave term is a_m; far above the peak the long-wave term vanishes.
    k_m = 370.0
    wind = torch.tensor(10.0, dtype=torch.float64)
    delta = spreading.elfouhaily_spreading_ratio(
        torch.tensor(k_m, dtype=torch.float64), torch.tensor(0.05), wind
    )
    from_formula = math.tanh(math.log(2) / 4 + 0.13 * float(spreading.friction_velocity(wind)) / 0.23)
    assert float(delta) == pytest.approx(from_formula, rel=2e-3)
