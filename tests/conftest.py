"""Shared fixtures: small, fast simulator settings for the suite; how many workers run it."""

import os

import pytest
import torch

MAX_WORKERS = 4
"""pytest-xdist's worker processes at most: each holds torch and, in the end-to-end tests, a
fit of about 2 GB."""


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto``: one worker per logical CPU, at most ``MAX_WORKERS``.

    Half the suite's time is spent in Python (imports, dispatch, subprocesses starting), which
    one core runs at a time: on two cores, two workers took the suite from 19 to 12 minutes.
    """
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(MAX_WORKERS, usable or 1))


SMALL_SIM = {"scene_size_m": 240.0, "grid_size": 96, "output_size": 57}
"""A 240 m scene on a 2.5 m grid: same physics as the defaults, ~20x cheaper."""


@pytest.fixture(autouse=True)
def _deterministic_torch():
    torch.manual_seed(0)
    yield


@pytest.fixture
def small_sim() -> dict:
    return dict(SMALL_SIM)
