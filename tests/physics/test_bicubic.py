import math

import pytest
import torch

from wakeml.physics.bicubic import bicubic_sampling_matrix, keys_cubic_weights


def _grid_sample(fields: torch.Tensor, rows: torch.Tensor, cols: torch.Tensor) -> torch.Tensor:
    """(C, P) reads of (C, H, W) fields by grid_sample, bicubic, align_corners, zero padding."""
    height, width = fields.shape[-2:]
    where = torch.stack((cols * (2.0 / (width - 1)) - 1.0, rows * (2.0 / (height - 1)) - 1.0), dim=-1)
    read = torch.nn.functional.grid_sample(
        fields[None], where[None, None], mode="bicubic", padding_mode="zeros", align_corners=True
    )
    return read[0, :, 0]


def test_the_weights_are_keys_kernel_at_each_tap_and_sum_to_one():
    fraction = torch.linspace(0.0, 1.0, 101, dtype=torch.float64)[:-1]
    weights = keys_cubic_weights(fraction)
    a = -0.75

    def kernel(x: torch.Tensor) -> torch.Tensor:
        x = x.abs()
        near = (a + 2) * x**3 - (a + 3) * x**2 + 1
        far = a * (x**3 - 5 * x**2 + 8 * x - 4)
        return torch.where(x <= 1, near, torch.where(x < 2, far, 0.0))

    for tap, offset in enumerate((-1, 0, 1, 2)):
        assert torch.allclose(weights[tap], kernel(fraction - offset), rtol=0, atol=1e-14)
    assert torch.allclose(weights.sum(0), torch.ones_like(fraction), rtol=0, atol=1e-15)


@pytest.mark.parametrize("spread", [0.5, 1.6])  # inside the field, then reaching past its edges
def test_the_matrix_reads_as_grid_sample_does(spread):
    generator = torch.Generator().manual_seed(3)
    fields = torch.randn(5, 40, 56, generator=generator, dtype=torch.float64)
    rows = 19.5 + spread * 19.5 * (2 * torch.rand(300, generator=generator, dtype=torch.float64) - 1)
    cols = 27.5 + spread * 27.5 * (2 * torch.rand(300, generator=generator, dtype=torch.float64) - 1)
    matrix = bicubic_sampling_matrix(rows, cols, (40, 56), torch.float64)
    read = torch.sparse.mm(matrix, fields.reshape(5, -1).T).T
    assert torch.allclose(read, _grid_sample(fields, rows, cols), rtol=0, atol=1e-12)


def test_float32_weights_from_float64_positions_are_as_near_as_float32_allows():
    # Far from the origin a float32 position is ~1e-5 cells off; the weights are taken from the
    # float64 fraction, so the read is as good as float32 values make it.
    generator = torch.Generator().manual_seed(4)
    size = 800
    k = 2 * math.pi / 2.3  # waves of 2.3 cells, near the shortest a grid carries
    y, x = torch.meshgrid(*(torch.arange(size, dtype=torch.float64),) * 2, indexing="ij")
    field = torch.cos(k * (0.6 * x + 0.8 * y))
    rows = 400.0 + 390.0 * (2 * torch.rand(2000, generator=generator, dtype=torch.float64) - 1)
    cols = 400.0 + 390.0 * (2 * torch.rand(2000, generator=generator, dtype=torch.float64) - 1)
    exact = torch.sparse.mm(
        bicubic_sampling_matrix(rows, cols, (size, size), torch.float64), field.reshape(-1, 1)
    )
    single = torch.sparse.mm(
        bicubic_sampling_matrix(rows, cols, (size, size), torch.float32), field.reshape(-1, 1).float()
    )
    assert float((single.double() - exact).abs().max()) < 2e-6
    positions = _grid_sample(field[None].float(), rows.float(), cols.float())[0].double()
    assert float((positions - exact[:, 0]).abs().max()) > 1e-5  # what float32 positions cost


def test_a_field_past_int32_indices_is_refused():
    point = torch.zeros(1, dtype=torch.float64)
    with pytest.raises(ValueError, match="int32"):
        bicubic_sampling_matrix(point, point, (50_000, 50_000), torch.float32)
