import math

import numpy as np
import pytest
import torch
from scipy import optimize, special, stats
from scipy.integrate import quad

from wakeml import plugins
from wakeml.errors import ParameterError
from wakeml.physics import speckle

# docs/physics.md §8.7 (mu = 1): (L, nu) -> (E I^2, Var I, E I^3)
TABLE = {
    (1, 1): (4.0, 3.0, 36.0),
    (1, 4): (2.5, 1.5, 11.25),
    (1, 10): (2.2, 1.2, 7.92),
    (4, 4): (1.5625, 0.5625, 3.5156),
    (4, 10): (1.375, 0.375, 2.475),
}


@pytest.mark.parametrize(("looks", "nu"), list(TABLE))
def test_k_moments_formula(looks, nu):
    second, variance, third = TABLE[(looks, nu)]
    assert speckle.k_distribution_moment(2, looks, nu) == pytest.approx(second, rel=1e-4)
    assert speckle.k_noise_cv2(looks, nu) == pytest.approx(variance, rel=1e-4)
    assert speckle.k_distribution_moment(3, looks, nu) == pytest.approx(third, rel=1e-4)


@pytest.mark.parametrize(("looks", "nu"), [(1, 1), (1, 4), (4, 10)])
def test_k_samples_match_the_moments(looks, nu):
    model = speckle.KSpeckle(looks=looks, nu=nu)
    ones = torch.ones(1, 1000, 1000, dtype=torch.float64)
    sample = model(ones, [torch.Generator().manual_seed(7)])
    second, _, _ = TABLE[(looks, nu)]
    assert float(sample.mean()) == pytest.approx(1.0, abs=0.01)
    # Monte Carlo tolerance: about 5 standard errors of the second moment.
    fourth = speckle.k_distribution_moment(4, looks, nu)
    tolerance = 5.0 * math.sqrt((fourth - second**2) / sample.numel())
    assert float(sample.pow(2).mean()) == pytest.approx(second, abs=tolerance)


@pytest.mark.parametrize(("looks", "nu"), [(1.0, 1.0), (1.0, 4.5), (3.0, 2.0)])
def test_k_pdf_integrates_to_one_with_unit_mean(looks, nu):
    total = quad(lambda i: float(speckle.k_distribution_pdf(np.array(i), looks, nu)), 0, np.inf, limit=200)[0]
    mean = quad(
        lambda i: i * float(speckle.k_distribution_pdf(np.array(i), looks, nu)), 0, np.inf, limit=200
    )[0]
    assert total == pytest.approx(1.0, abs=1e-5)
    assert mean == pytest.approx(1.0, abs=1e-5)


def test_noisy_mean_equals_the_noise_free_mean():
    intensity = torch.linspace(0.1, 3.0, 400, dtype=torch.float64).reshape(1, 20, 20).repeat(1, 50, 50)
    sample = speckle.KSpeckle()(intensity, [torch.Generator().manual_seed(1)])
    ratio = sample / intensity
    assert float(ratio.mean()) == pytest.approx(1.0, abs=0.01)
    assert float(sample.mean() / intensity.mean()) == pytest.approx(1.0, abs=0.01)


def test_gamma_speckle_and_small_shapes():
    ones = torch.ones(1, 800, 800, dtype=torch.float64)
    sample = speckle.GammaSpeckle(looks=4)(ones, [torch.Generator().manual_seed(2)])
    assert float(sample.var()) == pytest.approx(0.25, rel=0.02)
    small = speckle.sample_unit_gamma((400_000,), 0.3, torch.Generator().manual_seed(3), "cpu")
    assert float(small.mean()) == pytest.approx(1.0, abs=0.02)
    assert float(small.var()) == pytest.approx(1 / 0.3, rel=0.05)
    assert (small > 0).all()


@pytest.mark.parametrize("concentration", [0.1, 0.3, 1.64, 10.0, 1000.0, 1e4])
def test_tabulated_gamma_quantile_matches_scipy_over_every_float64_uniform(concentration):
    # torch's float64 uniforms are k / 2^53: the least and greatest two thousand, and any between.
    rng = np.random.default_rng(0)
    k = np.concatenate([np.arange(1, 2000), 2**53 - np.arange(1, 2000), rng.integers(1, 2**53, 100_000)])
    u = k * 2.0**-53
    below = u <= 0.5
    exact = (
        np.where(
            below,
            special.gammaincinv(concentration, u),
            special.gammainccinv(concentration, (2**53 - k) * 2.0**-53),  # 1 - u, exactly
        )
        / concentration
    )
    tabulated = speckle.gamma_quantile_table(concentration).quantile(torch.from_numpy(u.copy())).numpy()
    assert np.abs(tabulated / exact - 1.0).max() < 1e-9
    assert speckle.gamma_quantile_table(concentration).quantile(torch.zeros(1, dtype=torch.float64)) > 0


@pytest.mark.parametrize("concentration", [0.3, 1.64, 10.0])
def test_gamma_samples_follow_the_gamma_distribution(concentration):
    sample = speckle.sample_unit_gamma((200_000,), concentration, torch.Generator().manual_seed(5), "cpu")
    assert sample.dtype == torch.float64 and bool((sample > 0).all())
    # Kolmogorov-Smirnov distance: 1.36 / sqrt(n) is its 5 % critical value.
    values = np.sort(sample.numpy())
    empirical = np.arange(1, values.size + 1) / values.size
    cdf = special.gammainc(concentration, concentration * values)
    assert np.abs(empirical - cdf).max() < 1.36 / math.sqrt(values.size)


def test_single_look_speckle_is_exponential():
    sample = speckle.sample_unit_gamma((200_000,), 1.0, torch.Generator().manual_seed(4), "cpu")
    assert sample.dtype == torch.float64 and bool((sample >= 0).all()) and bool(torch.isfinite(sample).all())
    # Kolmogorov-Smirnov distance from 1 - exp(-x): 1.36 / sqrt(n) is its 5 % critical value.
    values = np.sort(sample.numpy())
    empirical = np.arange(1, values.size + 1) / values.size
    assert np.abs(empirical - (1.0 - np.exp(-values))).max() < 1.36 / math.sqrt(values.size)


def test_log_speckle_moments():
    for looks, (mean, variance) in ((1, (-0.57722, 1.64493)), (4, (-0.13018, 0.28382))):
        m, v = speckle.log_speckle_moments(looks)
        assert m == pytest.approx(mean, abs=1e-5) and v == pytest.approx(variance, abs=1e-5)


def test_speckle_is_reproducible_per_generator_and_keeps_dtype():
    image = torch.ones(2, 8, 8, dtype=torch.float32)
    a = speckle.KSpeckle()(image, [torch.Generator().manual_seed(s) for s in (1, 2)])
    b = speckle.KSpeckle()(image, [torch.Generator().manual_seed(s) for s in (1, 2)])
    assert a.dtype == torch.float32 and torch.equal(a, b) and not torch.equal(a[0], a[1])
    with pytest.raises(ValueError, match="generators"):
        speckle.KSpeckle()(image, [torch.Generator()])


def test_noise_statistics_of_the_models():
    k = speckle.KSpeckle(looks=1.0, nu=4.0).statistics
    assert k.cv2 == pytest.approx(1.5)
    assert k.log_mean == pytest.approx(-0.57722 + speckle.log_speckle_moments(4.0)[0], abs=1e-5)
    assert k.log_variance == pytest.approx(1.64493 + speckle.log_speckle_moments(4.0)[1], abs=1e-5)
    sample = speckle.KSpeckle(looks=1.0, nu=4.0)(
        torch.ones(1, 800, 800, dtype=torch.float64), [torch.Generator().manual_seed(9)]
    )
    assert float(sample.log().mean()) == pytest.approx(k.log_mean, abs=0.01)
    assert float(sample.log().var()) == pytest.approx(k.log_variance, rel=0.02)
    assert speckle.GammaSpeckle(looks=4).statistics.log_variance == pytest.approx(0.28382, abs=1e-5)


def test_speckle_parameters_are_validated_by_their_own_name():
    with pytest.raises(ParameterError, match=r"^looks = 0\.5 is outside its valid range \[1, 1000\]$"):
        speckle.KSpeckle(looks=0.5)
    # built as sim.speckle, the registry names the full key
    with pytest.raises(ParameterError, match=r"^sim\.components\.k\.looks = 0\.5 is outside"):
        plugins.build("speckle", "k", {"looks": 0.5})


def test_exponential_draws_equal_minus_log1p_of_minus_u_to_an_ulp():
    uniform = torch.rand(100_000, dtype=torch.float64, generator=torch.Generator().manual_seed(7))
    draws = speckle.sample_unit_gamma((100_000,), 1.0, torch.Generator().manual_seed(7), "cpu")
    expected = -torch.log1p(-uniform)
    assert float(((draws - expected).abs() / expected.clamp_min(1e-300)).max()) <= 4.5e-16


def _k_one_look_quantile_by_quadrature(k: int, nu: float) -> float:
    """ln Q(k / 2^53) of one-look K intensity from scipy's quadrature of the density (N2), by root finding."""
    u = k * 2.0**-53

    def density(x: float) -> float:
        return float(speckle.k_distribution_pdf(np.array(x), 1.0, nu))

    if u <= 0.5:

        def gap(log_x: float) -> float:
            mass = quad(density, 0.0, math.exp(log_x), epsabs=0.0, epsrel=1e-12, limit=400)[0]
            return math.log(mass) - math.log(u)
    else:
        tail = (2**53 - k) * 2.0**-53  # 1 - u, exactly

        def gap(log_x: float) -> float:
            mass = quad(density, math.exp(log_x), np.inf, epsabs=0.0, epsrel=1e-12, limit=400)[0]
            return math.log(mass) - math.log(tail)

    return optimize.brentq(gap, -38.0 if u < 1e-6 else -25.0, 6.0, xtol=1e-13)


@pytest.mark.parametrize("nu", [1.5, 10.0, 30.0])
def test_k_quantile_table_matches_the_quadrature_of_the_density(nu):
    rng = np.random.default_rng(int(nu))
    k = np.concatenate([[1, 2, 1000], 2**53 - np.array([1, 2, 1000]), rng.integers(1, 2**53, 6)])
    table = speckle.k_quantile_table(nu).quantile(torch.from_numpy(k * 2.0**-53)).numpy()
    expected = np.array([_k_one_look_quantile_by_quadrature(int(i), nu) for i in k])
    # ln Q within 1e-10: the table's interpolation and the quadrature's own tolerance.
    assert np.abs(np.log(table) - expected).max() < 1e-10


def test_one_draw_of_k_intensity_follows_texture_times_speckle():
    shape = (400, 500)
    one = speckle.sample_unit_k_one_look(shape, 10.0, torch.Generator().manual_seed(11), "cpu")
    texture = speckle.sample_unit_gamma(shape, 10.0, torch.Generator().manual_seed(12), "cpu")
    product = texture * speckle.sample_unit_gamma(shape, 1.0, torch.Generator().manual_seed(13), "cpu")
    assert one.dtype == torch.float64 and bool((one > 0).all()) and bool(torch.isfinite(one).all())
    assert stats.ks_2samp(one.flatten().numpy(), product.flatten().numpy()).pvalue > 1e-3
    second = speckle.k_distribution_moment(2, 1.0, 10.0)
    tolerance = 5.0 * math.sqrt((speckle.k_distribution_moment(4, 1.0, 10.0) - second**2) / one.numel())
    assert float(one.mean()) == pytest.approx(1.0, abs=0.01)
    assert float(one.pow(2).mean()) == pytest.approx(second, abs=tolerance)


@pytest.mark.parametrize(
    ("looks", "nu", "single"),
    [(1.0, 10.0, True), (1.0, 30.0, True), (1.0, 1.0, False), (1.0, 40.0, False), (2.0, 10.0, False)],
)
def test_k_speckle_draws_once_where_its_table_holds(looks, nu, single):
    model = speckle.KSpeckle(looks=looks, nu=nu)
    assert model.single_draw is single
    image = torch.ones(1, 30, 40, dtype=torch.float64)
    drawn = model(image, [torch.Generator().manual_seed(3)])
    if single:
        expected = speckle.sample_unit_k_one_look((30, 40), nu, torch.Generator().manual_seed(3), "cpu")
        assert torch.equal(drawn[0], expected)
    else:
        generator = torch.Generator().manual_seed(3)
        texture = speckle.sample_unit_gamma((30, 40), nu, generator, "cpu")
        assert torch.equal(drawn[0], texture * speckle.sample_unit_gamma((30, 40), looks, generator, "cpu"))


@pytest.mark.parametrize("nu", [1.0, 0.5, 30.5])
def test_k_quantile_table_refuses_a_texture_it_is_not_made_for(nu):
    with pytest.raises(ParameterError, match=r"nu = .*1.0 < nu <= 30.0"):
        speckle.k_quantile_table(nu)


def test_the_least_uniform_gives_a_small_positive_k_intensity():
    table = speckle.k_quantile_table(10.0)
    least = float(table.quantile(torch.zeros(1, dtype=torch.float64)))
    # As u -> 0, F(I) = I E[1/tau] = I nu / (nu - 1), so Q(2^-53) = 2^-53 (nu - 1) / nu.
    assert least == pytest.approx(2.0**-53 * 0.9, rel=1e-6)


def test_a_quantile_table_is_copied_to_another_device_once():
    table = speckle.gamma_quantile_table(2.5)
    assert table.coefficients_on(torch.device("cpu")) is table.coefficients
    first = table.coefficients_on(torch.device("meta"))  # stands for a GPU: no data, same shape
    assert first.device.type == "meta" and first.shape == table.coefficients.shape
    assert table.coefficients_on(torch.device("meta")) is first
    draws = table.quantile(torch.rand(3, 4, dtype=torch.float64, device="meta"))
    assert draws.shape == (3, 4) and draws.device.type == "meta"


@pytest.mark.parametrize("native", [False, True], ids=["torch", "c_kernel"])
def test_draw_uniforms_are_the_numbers_the_eager_samplers_take_in_their_order(native):
    generators = [torch.Generator().manual_seed(s) for s in (4, 5)]
    drawn = speckle.draw_uniforms((6, 7), generators, 2, "cpu", native)
    assert drawn.shape == (2, 2, 6, 7) and drawn.dtype == torch.float64
    for scene, seed in enumerate((4, 5)):
        generator = torch.Generator().manual_seed(seed)
        for j in range(2):
            assert torch.equal(drawn[scene, j], torch.rand((6, 7), dtype=torch.float64, generator=generator))
        # And each scene's generator is left where the samplers leave it.
        assert torch.equal(generators[scene].get_state(), generator.get_state())


def test_the_out_of_place_quantile_is_the_in_place_one_to_float64_rounding():
    table = speckle.k_quantile_table(10.0)
    # The extremes of torch's uniforms, 0 and 1 - 2^-53, and a plane of ordinary ones.
    extremes = torch.tensor([0.0, 2.0**-53, 0.5, 1.0 - 2.0**-53], dtype=torch.float64)
    uniform = torch.cat(
        (extremes, torch.rand(10_000, dtype=torch.float64, generator=torch.Generator().manual_seed(1)))
    )
    kept = uniform.clone()
    out_of_place = table.quantile_out_of_place(uniform)
    assert torch.equal(uniform, kept)  # left as it is
    in_place = table.quantile(uniform.clone())
    assert torch.allclose(out_of_place, in_place, rtol=1e-13, atol=0.0)


@pytest.mark.parametrize(
    "model",
    [
        speckle.KSpeckle(looks=1.0, nu=10.0),  # one draw through the K table
        speckle.KSpeckle(looks=1.64, nu=10.0),  # gamma texture times gamma speckle
        speckle.KSpeckle(looks=1.0, nu=0.5),  # gamma texture times the exponential
        speckle.GammaSpeckle(looks=1.0),
        speckle.GammaSpeckle(looks=3.0),
    ],
    ids=["k_one_draw", "k_two_gammas", "k_gamma_exponential", "exponential", "gamma"],
)
def test_the_inversions_of_a_model_give_its_samples_from_the_same_streams(model):
    intensity = torch.rand(2, 20, 30, dtype=torch.float64, generator=torch.Generator().manual_seed(9))
    mean = torch.tensor([0.05, 0.2], dtype=torch.float64).reshape(2, 1, 1)

    def streams(first):
        return [torch.Generator().manual_seed(first + s) for s in range(2)]

    expected = model(intensity, streams(10)) + speckle.thermal_noise(
        tuple(intensity.shape), mean, 1.64, streams(20)
    )
    inversions, noise = model.inversions, speckle.thermal_inversions(1.64)
    uniforms = speckle.draw_uniforms((20, 30), streams(10), len(inversions), "cpu")
    noise_uniforms = speckle.draw_uniforms((20, 30), streams(20), len(noise), "cpu")
    drawn = speckle.speckled_intensity(intensity, uniforms, inversions, mean, noise_uniforms, noise)
    assert torch.allclose(drawn, expected, rtol=1e-13, atol=0.0)
    alone = speckle.speckled_intensity(intensity, uniforms, inversions)
    assert torch.allclose(alone, model(intensity, streams(10)), rtol=1e-13, atol=0.0)
