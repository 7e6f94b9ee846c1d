from collections import Counter

import pytest

from wakeml.data import GridSelection, SynthWakeGrid
from wakeml.data.grid import HEADINGS, INCIDENCES, WIND_DIRECTIONS, WIND_SPEEDS
from wakeml.errors import ParameterError
from wakeml.ships import SHIPS


@pytest.fixture(scope="module")
def grid():
    return SynthWakeGrid()


def test_the_paper_grid_has_46080_scenes_4608_per_class(grid):
    assert len(grid) == 46_080
    counts = Counter(grid.label(i) for i in range(len(grid)))
    assert sorted(counts) == list(range(10)) and set(counts.values()) == {4608}


def test_every_combination_once_with_table_one_speeds(grid):
    seen = set()
    for i in range(0, len(grid), 7):  # a sample of the grid; the axes are checked exactly below
        s = grid[i]
        assert s.ship_speed in SHIPS[s.ship].speeds
        seen.add((s.ship, s.ship_speed, s.heading, s.wind_speed, s.wind_dir, s.incidence))
    assert len(seen) == len(range(0, len(grid), 7))
    assert {grid[i].heading for i in range(0, 3 * 8 * 2 * 16, 48)} == set(HEADINGS)
    assert {grid[i].wind_dir for i in range(0, 24, 3)} == set(WIND_DIRECTIONS)
    assert {grid[i].incidence for i in range(3)} == set(INCIDENCES)
    assert {grid[i].wind_speed for i in (0, 24)} == set(WIND_SPEEDS)
    assert [grid[i * 768].ship_speed for i in range(6)] == list(SHIPS["cargo_i"].speeds)


def test_each_scene_has_its_own_seed(grid):
    seeds = {grid[i].seed for i in range(0, len(grid), 5)}
    assert len(seeds) == len(range(0, len(grid), 5))


def test_splits_are_60_20_20_per_class_within_one_scene(grid):
    for label in range(10):
        counts = Counter(grid.split_of(i) for i in range(label * 4608, (label + 1) * 4608))
        for split, share in (("train", 0.6), ("val", 0.2), ("test", 0.2)):
            assert abs(counts[split] - share * 4608) <= 1.0, (label, split)
    assert sum(len(grid.indices(s)) for s in ("train", "val", "test")) == 46_080


def test_splits_are_the_same_across_runs_and_subsets_but_not_split_seeds(grid):
    again = SynthWakeGrid()
    assert grid.indices("test") == again.indices("test")
    subset = SynthWakeGrid(GridSelection(ships=["tanker_ii"], incidences=[32.5]))
    assert len(subset) == 6 * 16 * 2 * 8
    for i in range(len(subset)):
        full = subset.full_index(i)
        assert subset.split_of(i) == grid.split_of(full) and subset[i] == grid[full]
    assert SynthWakeGrid(split_seed=1).indices("test") != grid.indices("test")


def test_limit_and_bad_selections():
    assert len(SynthWakeGrid(GridSelection(limit=10))) == 10
    with pytest.raises(ParameterError, match=r"data\.incidences has 30\.0, which is not on the grid"):
        SynthWakeGrid(GridSelection(incidences=[30.0]))
    with pytest.raises(ParameterError, match=r"data\.ships has 'ferry'"):
        SynthWakeGrid(GridSelection(ships=["ferry"]))
