"""Shared fixtures and helpers: small, fast simulator settings for the suite; how many workers
run it; a C kernel made the only way through; what a forked child returns."""

import multiprocessing
import os
import threading
from collections.abc import Callable
from typing import Any

import pytest
import torch

MAX_WORKERS = 4
"""pytest-xdist's worker processes at most: each holds torch and, in the end-to-end tests, a
fit of about 2 GB."""


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    """``-n auto``: one worker per logical CPU, at most ``MAX_WORKERS``; xdist's own
    ``PYTEST_XDIST_AUTO_NUM_WORKERS``, where set, has the last word (None defers to it).

    Half the suite's time is spent in Python (imports, dispatch, subprocesses starting), which
    one core runs at a time: on two cores, two workers took the suite from 19 to 12 minutes.
    """
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(MAX_WORKERS, usable or 1))


SMALL_SIM = {"scene_size_m": 240.0, "grid_size": 96, "output_size": 57}
"""A 240 m scene on a 2.5 m grid: same physics as the defaults, ~20x cheaper."""


PROCESS_ENVIRONMENT = ("MLFLOW_TRACKING_URI", "PL_GLOBAL_SEED", "PL_SEED_WORKERS")
"""What a fit run in the test's process writes into ``os.environ`` (MLflow's ``set_tracking_uri``,
Lightning's ``seed_everything``), which the worker's later tests and their subprocesses would
otherwise inherit: a tracking URI of a deleted temporary database among them."""


@pytest.fixture(autouse=True)
def _deterministic_torch():
    torch.manual_seed(0)
    yield


@pytest.fixture(autouse=True)
def _process_environment_restored():
    saved = {name: os.environ.get(name) for name in PROCESS_ENVIRONMENT}
    yield
    for name, value in saved.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


@pytest.fixture
def small_sim() -> dict:
    return dict(SMALL_SIM)


def refuse_fallback(monkeypatch: pytest.MonkeyPatch, module: object, fallback: str) -> None:
    """Make ``module``'s C kernel the only way through: its fallback ``fallback`` (the torch
    version it runs where the kernel does not apply) fails the test. The kernel is built and
    checked against that fallback first, while the fallback still works."""

    def refuse(*args: object) -> None:
        raise AssertionError(f"{fallback} ran in place of the C kernel")

    assert module.kernel_available()  # type: ignore[attr-defined]
    monkeypatch.setattr(module, fallback, refuse)


def run_at_once(work: Callable[[int], None], count: int) -> None:
    """Run ``work(0)``, ..., ``work(count - 1)`` each in a thread of its own, all started before any
    is joined, as a batch's scenes call a kernel at once."""
    threads = [threading.Thread(target=work, args=(i,)) for i in range(count)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


def put_by_a_forked_child(target: Callable[[Any], None]) -> Any:
    """What ``target(queue)`` puts on its queue when run in a forked child process, as a
    DataLoader forks its workers; the child must exit cleanly."""
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=target, args=(queue,))
    child.start()
    result = queue.get(timeout=60)
    child.join(timeout=60)
    assert child.exitcode == 0
    return result
