import math

import torch

from wakeml.physics.interpolate import UniformTable


def test_linear_interpolation_is_exact_for_lines_and_clamped():
    table = UniformTable.sample(lambda x: 3.0 * x - 1.0, 0.0, 2.0, 5, torch.zeros(1, dtype=torch.float64))
    x = torch.tensor([[-1.0, 0.0, 0.3, 1.999, 2.0, 5.0]], dtype=torch.float64)
    assert torch.allclose(table(x), 3.0 * x.clamp(0.0, 2.0) - 1.0)


def test_smooth_functions_are_read_back_accurately():
    like = torch.zeros(1, dtype=torch.float64)
    table = UniformTable.sample(torch.cos, 0.0, math.pi / 2, 2048, like)
    x = torch.rand(10_000, dtype=torch.float64) * math.pi / 2
    assert float((table(x) - torch.cos(x)).abs().max()) < 1e-7


def test_batched_rows_and_shared_row():
    rows = torch.stack([torch.linspace(0, 1, 11), torch.linspace(0, 2, 11)])
    table = UniformTable(0.0, 0.1, rows)
    x = torch.full((2, 3, 3), 0.55)
    out = table(x)
    assert torch.allclose(out[0], torch.full((3, 3), 0.55)) and torch.allclose(
        out[1], torch.full((3, 3), 1.1)
    )
    shared = UniformTable(0.0, 0.1, rows[:1])
    assert torch.allclose(shared(x), torch.full((2, 3, 3), 0.55))


def test_columns_share_one_index():
    rows = torch.stack([torch.linspace(0, 1, 11), torch.linspace(1, 0, 11)])
    a, b = UniformTable(0.0, 0.1, rows).columns(torch.tensor([0.25, 0.95]))
    assert torch.allclose(a, torch.tensor([0.25, 0.95])) and torch.allclose(b, torch.tensor([0.75, 0.05]))
