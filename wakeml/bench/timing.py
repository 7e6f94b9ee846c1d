"""Timing: the machine a measurement ran on, the wall time of a call and the threads it runs on."""

import os
import platform
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import torch


def machine_description() -> str:
    """CPU model and generation, the vector instructions torch uses, core count, torch version
    and thread count of this run.

    The generation (x86 family and model) and torch's CPU capability tell apart hosts that
    report the same model name: two "AMD EPYC" hosts of different generations ran a compiled
    ``fast`` scene of nearly the same code in 15 and 7.5 ms.
    """
    model = platform.processor() or platform.machine()
    fields: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key in ("model name", "cpu family", "model") and key not in fields:
                fields[key] = value.strip()
            if line.strip() == "":
                break  # the first processor's block is enough
    except OSError:
        pass
    model = fields.get("model name", model)
    generation = (
        [f"family {fields['cpu family']} model {fields.get('model', '?')}"] if "cpu family" in fields else []
    )
    capability = [torch.backends.cpu.get_cpu_capability()]
    model = f"{model} ({', '.join(generation + capability)})"
    gpu = f", {torch.cuda.get_device_name()}" if torch.cuda.is_available() else ""
    return f"{model}, {os.cpu_count()} logical CPUs{gpu}, torch {torch.__version__}, {torch.get_num_threads()} thread(s)"


def quickest_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """The quickest wall time [s] of ``fn`` over ``repeats`` calls, after one warm-up call.

    On a shared machine other tenants only ever add time, in bursts that last seconds to
    minutes; the quickest call is the one they disturbed least, and so the figure that
    repeats from run to run (the median of a run on a busy host came out up to three times
    that of a quiet one here).
    """
    return quickest_interleaved({"": fn}, repeats)[""]


def round_orders(count: int, rounds: int) -> list[list[int]]:
    """The order of ``count`` calls in each of ``rounds`` rounds: the rows of Williams' balanced
    Latin square (Williams 1949, Aust. J. Sci. Res. A 2(3)), repeated, in which over ``count``
    rounds (``2 count`` where ``count`` is odd) each call comes right after each other one
    equally often.

    Its first row is 0, 1, count - 1, 2, count - 2, ...: the steps between neighbours are all
    different modulo ``count``, so the rows it gives shifted by 1, 2, ... pair every two calls
    once in each order.
    """
    if count < 1:
        return [[] for _ in range(rounds)]
    first = [0] + [(k + 1) // 2 if k % 2 else count - k // 2 for k in range(1, count)]
    rows = [[(i + shift) % count for i in first] for shift in range(count)]
    if count % 2:
        rows += [row[::-1] for row in rows]
    return [rows[turn % len(rows)] for turn in range(rounds)]


def quickest_interleaved(fns: Mapping[str, Callable[[], Any]], repeats: int) -> dict[str, float]:
    """The quickest wall time [s] of each of ``fns`` over ``repeats`` rounds that call each once
    in turn, after one warm-up call of each.

    Timed in turn rather than one after the other, a burst from another tenant falls on all
    of them alike, so their ratios are measured side by side (timed one block after another,
    one scene's quickest came out a third above the same scene's in a later block of one
    run here). The rounds' orders are those of ``round_orders``, so each comes after each of
    the others alike: a call finds the caches holding the planes of the one before it, and a
    scene right after a compiled batch of 8 was the slowest (in one fixed order, the eager
    `fast` scene always came after it, and took 9.42 ms at best where one round after a single
    compiled scene gave 7.84 ms, in the same quiet half hour).
    """
    for fn in fns.values():
        fn()
    names = list(fns)
    times: dict[str, list[float]] = {name: [] for name in names}
    for order in round_orders(len(names), repeats):
        for index in order:
            start = time.perf_counter()
            fns[names[index]]()
            times[names[index]].append(time.perf_counter() - start)
    return {name: min(values) for name, values in times.items()}


def once_seconds(fn: Callable[[], Any]) -> float:
    """Wall time [s] of one cold call of ``fn`` (for work too slow to repeat, or whose first call is the point)."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def thread_count(count: int | None) -> int:
    """``count``, or all of torch's threads when None (one per physical core, torch's inter-op count)."""
    return count or torch.get_num_interop_threads()


@contextmanager
def torch_threads(count: int | None) -> Iterator[int]:
    """Run the block on ``thread_count(count)`` torch threads, restoring the previous count after it."""
    before = torch.get_num_threads()
    torch.set_num_threads(thread_count(count))
    try:
        yield torch.get_num_threads()
    finally:
        torch.set_num_threads(before)
