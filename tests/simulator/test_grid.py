import pytest
import torch

from tests.conftest import SMALL_SIM
from wakeml.simulator import SimConfig
from wakeml.simulator.grid import SimGrid


def _grid(margin_m: float) -> SimGrid:
    config = SimConfig.from_mapping({**SMALL_SIM, "radar": {"bunching_margin_m": margin_m}})
    return SimGrid(config, torch.device("cpu"))


@pytest.mark.parametrize("margin_m", [0.0, 30.0, 2000.0])  # none, a few rows, more than the scene
def test_a_field_given_scene_by_scene_extends_as_the_whole_batch(margin_m):
    grid = _grid(margin_m)
    n = grid.size
    field = torch.rand(3, n, n, dtype=grid.dtype)
    whole = grid.extend(field)
    assert torch.equal(grid.extend([field[:1], field[1:]]), whole)
    assert whole.shape == (3, n + 2 * grid.margin, n)
    # Periodic in azimuth: row i of the extension is row (i - margin) mod n of the scene.
    rows = (torch.arange(n + 2 * grid.margin) - grid.margin) % n
    assert torch.equal(whole, field[:, rows])
    assert torch.equal(grid.crop(whole), field)
