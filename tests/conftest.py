"""Shared fixtures: small, fast simulator settings for the suite."""

import pytest
import torch

SMALL_SIM = {"scene_size_m": 240.0, "grid_size": 96, "output_size": 57}
"""A 240 m scene on a 2.5 m grid: same physics as the defaults, ~20x cheaper."""


@pytest.fixture(autouse=True)
def _deterministic_torch():
    torch.manual_seed(0)
    yield


@pytest.fixture
def small_sim() -> dict:
    return dict(SMALL_SIM)
