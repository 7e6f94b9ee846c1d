"""Binade tables of quantile functions: their layout, and their values against scipy's."""

import math

import numpy as np
import pytest
import torch
from scipy import special

from wakeml.errors import ParameterError
from wakeml.physics import binade_quantile as bq
from wakeml.physics import speckle
from wakeml.physics.speckle import QuantileLaw


def _uniforms(count: int = 200_000, seed: int = 0) -> torch.Tensor:
    """torch's float64 uniforms, with both tails' binades down to 2^-53 and 1/2 itself."""
    drawn = torch.rand(count, dtype=torch.float64, generator=torch.Generator().manual_seed(seed))
    powers = 2.0 ** -torch.arange(1, 54, dtype=torch.float64)
    tails = torch.cat([powers, 1.37 * powers, 1.0 - powers, 1.0 - 1.37 * powers])
    tails = (tails * 2.0**53).round().clamp(1.0, 2.0**53 - 1.0) / 2.0**53  # on torch's lattice
    every = torch.cat([drawn, tails, torch.tensor([0.5, 2.0**-53, 1.0 - 2.0**-53], dtype=torch.float64)])
    assert bool(((every > 0.0) & (every < 1.0)).all())
    return every


def _exact(law: QuantileLaw, uniform: torch.Tensor) -> np.ndarray:
    u = uniform.numpy()
    log_q, _ = law.log_quantile(np.log(u) - np.log1p(-u))
    return np.exp(log_q)


def _worst(law: QuantileLaw, uniform: torch.Tensor) -> float:
    got = bq.quantile_by_binades(bq.binade_table(law), uniform).numpy()
    return float(np.max(np.abs(got / _exact(law, uniform) - 1.0)))


def test_the_intervals_start_at_2_to_the_minus_53_and_halve_their_width_a_binade_down():
    starts = bq.interval_starts()
    per_binade = 1 << bq.SUB_BITS
    assert starts.shape == (bq.PER_SIDE,)
    assert starts[0] == bq.SMALLEST and starts[-1] == 0.5
    assert np.all(np.diff(starts) > 0)
    widths = np.diff(starts)
    for binade in range(bq.BINADES):
        within = widths[binade * per_binade : (binade + 1) * per_binade]
        assert np.all(within == 2.0 ** (binade - 53) / per_binade)
    assert bq.binade_table(QuantileLaw("gamma", 1.0)).shape == (4, 2 * bq.PER_SIDE)


@pytest.mark.parametrize("concentration", [0.5, 1.0, 1.64, 10.0, 1000.0])
def test_a_gamma_table_is_within_2e_10_of_scipys_quantiles(concentration):
    assert _worst(QuantileLaw("gamma", concentration), _uniforms()) < 2e-10


@pytest.mark.parametrize("nu", [1.5, 10.0])
def test_a_one_look_k_table_is_within_2e_10_of_its_exact_quantiles(nu):
    assert _worst(QuantileLaw("k_one_look", nu), _uniforms(50_000)) < 2e-10


def test_a_small_gamma_shape_costs_accuracy_in_its_lower_tail_as_the_docstring_says():
    # Q ~ u^(1/a) below: the cubic's error grows with the power, about 5e-8 at a = 0.1.
    worst = _worst(QuantileLaw("gamma", 0.1), _uniforms(50_000))
    assert 1e-9 < worst < 1e-7


def test_the_table_passes_through_the_exact_values_at_its_nodes():
    law = QuantileLaw("gamma", 1.64)
    starts = torch.from_numpy(bq.interval_starts())
    lower = bq.quantile_by_binades(bq.binade_table(law), starts).numpy()
    np.testing.assert_allclose(lower, special.gammaincinv(1.64, starts.numpy()) / 1.64, rtol=1e-14)
    # Above 1/2, the nodes whose u = 1 - x is a float64 number (x a multiple of 2^-53).
    exact = starts[(1.0 - (1.0 - starts)) == starts]
    upper = bq.quantile_by_binades(bq.binade_table(law), 1.0 - exact).numpy()
    np.testing.assert_allclose(upper, special.gammainccinv(1.64, exact.numpy()) / 1.64, rtol=1e-14)


def test_the_ends_read_the_least_and_greatest_nodes_as_the_logit_table_does():
    law = QuantileLaw("gamma", 1.0)
    table = bq.binade_table(law)
    ends = torch.tensor([0.0, 2.0**-53, 0.5, 1.0 - 2.0**-53], dtype=torch.float64)
    got = bq.quantile_by_binades(table, ends).numpy()
    # Q(u) = -ln(1 - u) for the exponential; u = 0 reads as 2^-53.
    expected = [2.0**-53, 2.0**-53, math.log(2.0), 53.0 * math.log(2.0)]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    logit = speckle.Inversion().in_place(ends.clone()).numpy()
    np.testing.assert_allclose(got[1:], logit[1:], rtol=1e-9)


def test_the_cubics_meet_at_every_interval_boundary():
    table = bq.binade_table(QuantileLaw("k_one_look", 10.0)).numpy()
    for side in (0, 1):
        cubics = table[:, side * bq.PER_SIDE : (side + 1) * bq.PER_SIDE]
        ends = cubics[:, :-1].sum(axis=0)  # each cubic at r = 1
        np.testing.assert_allclose(ends, cubics[0, 1:], rtol=1e-12)


def test_the_quantile_rises_with_the_uniform():
    u = torch.sort(_uniforms(20_000)).values
    for law in (QuantileLaw("gamma", 1.64), QuantileLaw("k_one_look", 10.0)):
        q = bq.quantile_by_binades(bq.binade_table(law), u)
        assert bool((q[1:] >= q[:-1]).all())


@pytest.mark.parametrize("law", [QuantileLaw("gamma", 10.0), QuantileLaw("k_one_look", 10.0)])
def test_the_binade_table_agrees_with_the_logit_table_within_their_errors(law):
    logit = (
        speckle.gamma_quantile_table(law.parameter)
        if law.name == "gamma"
        else speckle.k_quantile_table(law.parameter)
    )
    u = _uniforms(100_000, seed=3)
    got = bq.quantile_by_binades(bq.binade_table(law), u)
    expected = logit.quantile(u.clone())
    assert float((got / expected - 1.0).abs().max()) < 1.2e-9


def test_values_off_the_uniforms_range_still_read_a_node_of_the_table():
    table = bq.binade_table(QuantileLaw("gamma", 1.64))
    odd = torch.tensor([math.nan, -0.5, 1.0, 7.0, -math.inf, math.inf], dtype=torch.float64)
    assert bool(torch.isfinite(bq.quantile_by_binades(table, odd)).all())


def test_the_built_in_tables_know_their_law():
    assert speckle.gamma_quantile_table(1.64).law == QuantileLaw("gamma", 1.64)
    assert speckle.k_quantile_table(10.0).law == QuantileLaw("k_one_look", 10.0)
    assert speckle.Inversion().law == QuantileLaw("gamma", 1.0)
    assert speckle.KSpeckle(looks=1.0).inversions[0].law == QuantileLaw("k_one_look", 10.0)
    handmade = speckle.QuantileTable(0.0, 1.0, torch.zeros(4, 2))
    assert speckle.Inversion(handmade).law is None


def test_an_unknown_law_is_named():
    with pytest.raises(ParameterError, match="quantile law 'weibull'"):
        QuantileLaw("weibull", 2.0).log_quantile(np.zeros(3))
