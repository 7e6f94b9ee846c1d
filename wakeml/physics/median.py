"""The k x k median filter as a comparator network with shared column sorts (docs/physics.md §6).

Each pixel's window is k columns of k values. The columns are sorted once
(a network over the k row-shifted planes), adjacent sorted columns are merged
into sorted pairs, pairs into sorted fours and so on (Batcher's odd-even
merge; Batcher 1968, "Sorting networks and their applications", AFIPS SJCC
32, 307-314). Every one of these sorted groups serves all the windows that
contain its columns, so it is computed once per position, not once per
window. A window then takes the groups of its binary decomposition (5 = 4 + 1,
7 = 4 + 2 + 1), merges them and keeps only the comparisons its median depends
on; the last two groups meet in the closed form

    k-th of (a ∪ c) = min over i of max(a[k - i], c[i - 1]),

when that needs fewer operations than a merge. The plan is a list of
elementwise minimum and maximum operations, built once per window size; at
5 x 5 it holds 90 operations where Batcher's network over the window's 25
values, pruned to the middle one, holds 202. ``wakeml.physics.median_native``
runs the same plan in C, a block of rows at a time.
"""

import functools
import math
import time
from dataclasses import dataclass
from typing import Any

import torch
from torch import Tensor

_Value = int | float  # a node of the plan, or a constant (±inf) known while planning


@dataclass(frozen=True)
class MedianPlan:
    """Elementwise operations that compute a k x k median.

    Attributes:
        size: the window's side k [pixels].
        steps: (operation, first, second) in the order they run, one per node.
            ``("rows", i, 0)``: the padded image's rows i .. i + H;
            ``("cols", node, start)``: columns start .. start + W + excess of a node;
            ``("min" | "max", node, node)``: elementwise minimum or maximum.
        excess: each node's columns beyond the output's width.
        free_after: for each step, the nodes no later step reads.
        result: the node that holds the median.
    """

    size: int
    steps: tuple[tuple[str, int, int], ...]
    excess: tuple[int, ...]
    free_after: tuple[tuple[int, ...], ...]
    result: int

    @property
    def operations(self) -> int:
        """How many elementwise minimum and maximum passes the plan makes."""
        return sum(op in ("min", "max") for op, _, _ in self.steps)


class _Builder:
    """Nodes of a comparator network over planes, with constants folded as it is built."""

    def __init__(self) -> None:
        self.nodes: list[tuple[str, int, int, int]] = []  # (op, a, b, excess)

    def add(self, op: str, a: int, b: int, excess: int) -> int:
        self.nodes.append((op, a, b, excess))
        return len(self.nodes) - 1

    def compare(self, x: _Value, y: _Value) -> tuple[_Value, _Value]:
        if isinstance(x, float) and isinstance(y, float):
            return min(x, y), max(x, y)
        if isinstance(x, float):  # -inf stays below a plane, +inf goes above it
            return (x, y) if x < 0 else (y, x)
        if isinstance(y, float):
            return (x, y) if y > 0 else (y, x)
        excess = self.nodes[x][3]
        return self.add("min", x, y, excess), self.add("max", x, y, excess)

    def minimum(self, x: _Value, y: _Value) -> _Value:
        return self.compare(x, y)[0]

    def maximum(self, x: _Value, y: _Value) -> _Value:
        return self.compare(x, y)[1]

    def merge(self, a: list[_Value], b: list[_Value]) -> list[_Value]:
        """Batcher's odd-even merge of two sorted lists, padded with +inf to a power of two."""
        width = 1 << (max(len(a), len(b)) - 1).bit_length()
        merged = self._merge(a + [math.inf] * (width - len(a)), b + [math.inf] * (width - len(b)))
        return merged[: len(a) + len(b)]

    def _merge(self, a: list[_Value], b: list[_Value]) -> list[_Value]:
        if len(a) == 1:
            return list(self.compare(a[0], b[0]))
        even = self._merge(a[0::2], b[0::2])
        odd = self._merge(a[1::2], b[1::2])
        merged = [even[0]]
        for i in range(1, len(even)):
            merged += self.compare(odd[i - 1], even[i])
        return [*merged, odd[-1]]

    def sort(self, values: list[_Value]) -> list[_Value]:
        if len(values) <= 1:
            return list(values)
        half = len(values) // 2
        return self.merge(self.sort(values[:half]), self.sort(values[half:]))

    def kth_of_two(self, a: list[_Value], c: list[_Value], k: int) -> _Value:
        """The k-th smallest (from 0) of two sorted lists: min over i of max(a[k - i], c[i - 1])."""
        best: _Value | None = None
        for i in range(max(0, k - len(a) + 1), min(len(c), k) + 1):
            candidate = self.maximum(a[k - i], c[i - 1] if i else -math.inf)
            best = candidate if best is None else self.minimum(best, candidate)
        assert best is not None
        return best

    def needed(self, result: int) -> list[int]:
        """The nodes the result depends on, in the order they were built."""
        wanted = {result}
        for node in range(len(self.nodes) - 1, -1, -1):
            if node in wanted:
                op, a, b, _ = self.nodes[node]
                if op in ("min", "max"):
                    wanted |= {a, b}
                elif op == "cols":
                    wanted.add(a)
        return sorted(wanted)


def _build(size: int, closed_form_last: bool) -> tuple[_Builder, int]:
    radius = size // 2
    builder = _Builder()
    rows: list[_Value] = [builder.add("rows", i, 0, 2 * radius) for i in range(size)]
    groups = [builder.sort(rows)]  # groups[l]: 2^l adjacent sorted columns, merged
    excess = [2 * radius]
    for level in range(size.bit_length() - 1):
        span = 1 << level
        narrower = excess[-1] - span
        left = [builder.add("cols", int(g), 0, narrower) for g in groups[-1]]
        right = [builder.add("cols", int(g), span, narrower) for g in groups[-1]]
        groups.append(builder.merge(left, right))
        excess.append(narrower)
    parts, start = [], 0
    for level in reversed(range(len(groups))):
        if size >> level & 1:
            parts.append([builder.add("cols", int(g), start, 0) for g in groups[level]])
            start += 1 << level
    median_rank = size * size // 2
    merged = parts[0]
    for part in parts[1:-1]:
        merged = builder.merge(merged, part)
    if len(parts) == 1:
        result = merged[median_rank]
    elif closed_form_last:
        result = builder.kth_of_two(merged, parts[-1], median_rank)
    else:
        result = builder.merge(merged, parts[-1])[median_rank]
    assert isinstance(result, int)
    return builder, result


def window_radius(size: int) -> int:
    """The radius of a size x size filter window [pixels], size // 2.

    Raises:
        ValueError: ``size`` is not a positive odd number (a window centred on its pixel).
    """
    if size < 1 or size % 2 == 0:
        raise ValueError(f"filter size must be a positive odd number of pixels, got size = {size}")
    return size // 2


@functools.cache
def median_plan(size: int) -> MedianPlan:
    """The shortest of the plans tried for a size x size median (size odd)."""
    best: MedianPlan | None = None
    for closed_form_last in (False, True):
        builder, result = _build(size, closed_form_last)
        order = builder.needed(result)
        index = {node: i for i, node in enumerate(order)}
        last_read: dict[int, int] = {}
        steps = []
        for i, node in enumerate(order):
            op, a, b, _ = builder.nodes[node]
            if op == "rows":
                steps.append((op, a, 0))
            elif op == "cols":
                steps.append((op, index[a], b))
                last_read[index[a]] = i
            else:
                steps.append((op, index[a], index[b]))
                last_read[index[a]] = last_read[index[b]] = i
        free_after: list[list[int]] = [[] for _ in order]
        for node, step in last_read.items():
            free_after[step].append(node)
        plan = MedianPlan(
            size=size,
            steps=tuple(steps),
            excess=tuple(builder.nodes[node][3] for node in order),
            free_after=tuple(tuple(f) for f in free_after),
            result=index[result],
        )
        if best is None or plan.operations < best.operations:
            best = plan
    assert best is not None
    return best


@torch.compiler.disable
def _plan_outside_compilation(size: int) -> MedianPlan:
    # Under torch.compile (sim.compile) the cache is looked up eagerly, not traced through.
    return median_plan(size)


def run_median_plan(padded: Tensor, plan: MedianPlan, height: int, width: int) -> Tensor:
    """Run a plan on an image padded by size // 2 on each side of its last two dims."""
    return _median_planes(padded, plan, height, width).contiguous()


def _median_planes(padded: Tensor, plan: MedianPlan, height: int, width: int) -> Tensor:
    values: dict[int, Tensor] = {}
    for i, (op, a, b) in enumerate(plan.steps):
        if op == "rows":
            values[i] = padded[..., a : a + height, :]
        elif op == "cols":
            values[i] = values[a][..., b : b + width + plan.excess[i]]
        elif op == "min":
            values[i] = torch.minimum(values[a], values[b])
        else:
            values[i] = torch.maximum(values[a], values[b])
        for node in plan.free_after[i]:
            del values[node]  # lets the allocator reuse the plane's memory at once
    return values[plan.result]


STRIP_PLANE_BYTES = 96 * 1024
"""About the size of one plane of a strip, the other way to run a plan than the whole image:
a strip's few tens of live planes then stay in a core's cache. Which is quicker depends on
the machine (``strip_rows``): at 291 x 291, 83-row strips took 0.7 times the whole image's time
on an Intel Xeon, and the whole image 0.62 times the strips' on an AMD EPYC (1.6 against
2.6 ms, and 2.4 against 5.5 ms with two threads filtering at once)."""

TIMING_RUNS = 3
"""Runs of each way timed by ``strip_rows`` (the quickest counts)."""

_STRIP_ROWS: dict[tuple[Any, ...], int] = {}


def strip_rows(padded: Tensor, size: int, height: int, width: int) -> int:
    """The rows per strip that filter images shaped as ``padded`` quickest here: the whole
    image's height, or strips of planes of about ``STRIP_PLANE_BYTES``.

    Both give the same values (the plan is per pixel), so the choice is made once per shape,
    dtype, device and thread count by timing both on ``padded``, as FFT libraries plan a
    transform's size, and is kept for the process. It is timed where it is first needed, so
    under the load it runs under: two threads filtering at once favour fewer, larger passes.
    """
    key = (tuple(padded.shape), padded.dtype, padded.device.type, torch.get_num_threads(), size)
    rows = _STRIP_ROWS.get(key)
    if rows is not None:
        return rows
    plane_row = padded[..., 0, :].numel() * padded.element_size()
    strips = max(16, STRIP_PLANE_BYTES // max(1, plane_row))
    rows = height
    if strips < height:
        plan = _plan_outside_compilation(size)
        quickest = {
            candidate: min(_timed(padded, plan, height, width, candidate) for _ in range(TIMING_RUNS))
            for candidate in (height, strips)
        }
        rows = min(quickest, key=quickest.__getitem__)
    return _STRIP_ROWS.setdefault(key, rows)


def _timed(padded: Tensor, plan: MedianPlan, height: int, width: int, rows: int) -> float:
    start = time.perf_counter()
    _in_strips(padded, plan, height, width, rows)
    return time.perf_counter() - start


def median_of_padded(padded: Tensor, size: int, height: int, width: int) -> Tensor:
    """The size x size median of each window of an already padded image, whole or in strips of
    rows, whichever is quicker on this machine (``strip_rows``).

    Under ``torch.compile`` the image is one strip: inductor fuses the plan into one loop.
    """
    plan = _plan_outside_compilation(size)
    if torch.compiler.is_compiling():
        return run_median_plan(padded, plan, height, width)
    return _in_strips(padded, plan, height, width, strip_rows(padded, size, height, width))


def _in_strips(padded: Tensor, plan: MedianPlan, height: int, width: int, rows: int) -> Tensor:
    if rows >= height:
        return run_median_plan(padded, plan, height, width)
    out = padded.new_empty((*padded.shape[:-2], height, width))
    for top in range(0, height, rows):
        count = min(rows, height - top)
        strip = padded[..., top : top + count + plan.size - 1, :]
        out[..., top : top + count, :] = _median_planes(strip, plan, count, width)
    return out


__all__ = ["MedianPlan", "median_of_padded", "median_plan", "run_median_plan", "strip_rows", "window_radius"]
