import math

import pytest
import torch

from wakeml.physics.bunching import azimuth_displacement, running_sum_, velocity_bunching

N, SPACING = 128, 2.0
BETA = 80.0


def test_a_scatterer_moving_toward_the_radar_shifts_toward_plus_x():
    sigma = torch.zeros(1, N, N, dtype=torch.float64)
    sigma[0, 40, 10] = 1.0
    u_r = torch.full_like(sigma, 0.1)  # toward the radar
    out = velocity_bunching(sigma, azimuth_displacement(torch.tensor(BETA), u_r), SPACING)
    x = torch.arange(N, dtype=torch.float64) * SPACING
    centroid = float((out[0, :, 10] * x).sum() / out[0, :, 10].sum())
    assert centroid - 40 * SPACING == pytest.approx(BETA * 0.1, abs=1e-9)
    assert float(out.sum()) == pytest.approx(1.0, abs=1e-12)


def test_uniform_velocity_translates_a_swell_by_beta_u_r():
    x = torch.arange(N, dtype=torch.float64)[:, None] * SPACING
    k = 2 * math.pi / (N * SPACING / 4)
    sigma = (1.0 + 0.5 * torch.cos(k * x)).expand(N, 16)[None].contiguous()
    u_r = -0.05
    out = velocity_bunching(sigma, torch.full_like(sigma, BETA * u_r), SPACING)
    # -4 m is exactly two cells, so the push is an exact shift.
    assert torch.allclose(out, torch.roll(sigma, shifts=-2, dims=1), atol=1e-12)


def test_azimuth_travelling_swell_bunches_as_the_linear_theory_says():
    # Linear limit: I = sigma (1 - d xi / dx), here with beta U k = 0.05.
    x = torch.arange(N, dtype=torch.float64)[:, None] * SPACING
    k = 2 * math.pi / (N * SPACING / 2)
    amplitude = 0.05 / (BETA * k)
    u_r = (amplitude * torch.cos(k * x)).expand(N, 8)[None].contiguous()
    sigma = torch.ones_like(u_r)
    out = velocity_bunching(sigma, azimuth_displacement(torch.tensor(BETA), u_r), SPACING)
    expected = 1.0 + BETA * amplitude * k * torch.sin(k * x)
    assert float((out[0] - expected).abs().max()) < 0.05**2 * 1.5
    # the bright bunch lies where the velocity decreases along +x
    assert int(out[0, :, 0][: N // 2].argmax()) == pytest.approx(N // 8, abs=1)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_total_intensity_is_conserved(dtype):
    generator = torch.Generator().manual_seed(0)
    sigma = torch.rand(2, N, N, generator=generator, dtype=dtype)
    shift = 30.0 * torch.randn(2, N, N, generator=generator, dtype=dtype)
    out = velocity_bunching(sigma, shift, SPACING)
    assert torch.allclose(
        out.sum(dim=(1, 2)), sigma.sum(dim=(1, 2)), rtol=1e-5 if dtype == torch.float32 else 1e-12
    )
    assert (out >= 0).all()


def test_zero_range_to_velocity_gives_no_bunching():
    sigma = torch.rand(1, N, N, dtype=torch.float64)
    u_r = torch.randn(1, N, N, dtype=torch.float64)
    out = velocity_bunching(sigma, azimuth_displacement(torch.tensor(0.0, dtype=torch.float64), u_r), SPACING)
    assert torch.allclose(out, sigma, rtol=0, atol=1e-13)


def _spread_cell_by_cell(sigma: torch.Tensor, shift_cells: torch.Tensor) -> torch.Tensor:
    """The docstring's mapping done one cell at a time: each cell's edges move by the mean shift of
    the two cells beside them, and its return spreads uniformly over the periodic bins it covers."""
    nx, ny = sigma.shape
    out = torch.zeros_like(sigma)
    for column in range(ny):
        for i in range(nx):
            lower_edge = 0.5 * float(shift_cells[i, column] + shift_cells[i - 1, column])
            upper_edge = 0.5 * float(shift_cells[(i + 1) % nx, column] + shift_cells[i, column])
            start, end = i - 0.5 + lower_edge, i + 0.5 + upper_edge
            low = min(start, end)
            width = max(abs(end - start), 0.05)
            density = float(sigma[i, column]) / width
            for j in range(math.floor(low + 0.5) - 1, math.floor(low + width + 0.5) + 2):
                overlap = min(low + width, j + 0.5) - max(low, j - 0.5)
                if overlap > 0:
                    out[j % nx, column] += density * overlap
    return out


@pytest.mark.parametrize("spread_cells", [6.0, 40.0])
def test_the_bunched_return_is_each_cells_spread_over_the_bins_it_covers(spread_cells):
    # Shifts of many cells, folds (neighbours crossing) and intervals wrapping past either end;
    # at 40 cells on 23 rows, intervals that wrap more than once.
    generator = torch.Generator().manual_seed(3)
    sigma = torch.rand(2, 23, 4, generator=generator, dtype=torch.float64)
    shift = spread_cells * torch.randn(2, 23, 4, generator=generator, dtype=torch.float64)
    out = velocity_bunching(sigma, shift * SPACING, SPACING)
    for scene in range(2):
        expected = _spread_cell_by_cell(sigma[scene], shift[scene])
        torch.testing.assert_close(out[scene], expected, rtol=0, atol=1e-12)


def test_a_shift_that_is_not_finite_is_an_error():
    sigma = torch.ones(1, 8, 3, dtype=torch.float64)
    shift = torch.zeros_like(sigma)
    shift[0, 3, 1] = math.nan
    with pytest.raises(ValueError, match="not finite"):
        velocity_bunching(sigma, shift, SPACING)


@pytest.mark.parametrize("rows", [1, 5, 8, 16, 23, 64, 400])
def test_running_sum_equals_cumsum(rows):
    values = torch.randn(2, rows, 7, generator=torch.Generator().manual_seed(rows), dtype=torch.float64)
    expected = torch.cumsum(values, dim=1)
    assert torch.allclose(running_sum_(values.clone()), expected, rtol=0, atol=1e-12)
    view = torch.randn(2, rows + 3, 7, dtype=torch.float64)[:, 2 : 2 + rows]  # a slice, as deposits are
    expected = torch.cumsum(view, dim=1)
    assert torch.allclose(running_sum_(view), expected, rtol=0, atol=1e-12)
