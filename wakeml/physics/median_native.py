"""The median plan run by the C kernel ``wakeml/native/median.c``, a block of rows at a time.

``wakeml.physics.median`` runs its plan as whole-image tensor operations: each of its 90
minimum and maximum steps (5 x 5) writes a plane of the image, about twenty planes are in
flight at once, and past the core's cache every one is a trip to memory. The C kernel runs
the same steps on 8 output rows before moving to the next 8, so its planes are 17 blocks of
8 rows that stay in the cache. It computes the same network, so its values are those of the
tensor plan (equal; a zero's sign may differ), NaN included: an image with a NaN is handed to
the tensor plan.

On the 294 x 294 image of the ``fast`` preset, one thread, AMD EPYC (Zen 5): 0.35 ms against
inductor's 0.43 ms with the caches warm, and 0.44 against 0.79 ms after a 64 MB pass over
memory, as in a scene; eager tensor operations take 1.2 and 1.5 ms. Blocks of 4, 16 and 32
rows took 0.38, 0.49 and 0.51 ms warm.

The kernel is a ``torch.library`` operator, so ``torch.compile`` (``sim.compile``) calls it
from its graph rather than breaking the graph around it. It runs on the calling thread, on
float32 and float64 CPU tensors that need no gradient; anything else takes the tensor plan.
Each thread that calls it keeps its scratch rows (17 blocks of 8 padded rows) until it ends.
Once built, the kernel is checked against the tensor plan on a small image with ties,
infinities and a NaN before it is used (a compiler whose defaults drop IEEE rules fails it).
"""

import ctypes
import functools
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from wakeml import native
from wakeml.physics.median import MedianPlan, median_plan, run_median_plan, window_radius

BLOCK_ROWS = 8
"""Output rows each step covers before the next step runs (quickest of 4, 8, 16 and 32)."""

_OPS = {"rows": 0, "cols": 1, "min": 2, "max": 3}
_DONE, _NO_MEMORY, _HAS_NAN = 0, 1, 2


@dataclass(frozen=True)
class NativeSchedule:
    """A plan as the C kernel reads it: one int32 entry per step, and the scratch blocks.

    Attributes:
        ops: 0 rows, 1 cols, 2 min, 3 max.
        first: the row offset (rows) or the node read (cols, min, max).
        second: the column offset (cols) or the second node (min, max).
        excess: each node's columns beyond the output's width.
        slots: the scratch block each min or max step writes (-1 for a view).
        slot_count: how many scratch blocks the plan needs at once.
        result: the step that holds the median.
    """

    ops: np.ndarray
    first: np.ndarray
    second: np.ndarray
    excess: np.ndarray
    slots: np.ndarray
    slot_count: int
    result: int


def native_schedule(plan: MedianPlan) -> NativeSchedule:
    """Give each min or max step a scratch block, reusing one once no later step reads it.

    A cols step is a view of the node it reads, so that node's block stays in use until
    every view of it has been read for the last time (the plan's ``free_after``).
    """
    block_of: dict[int, int] = {}
    users: dict[int, int] = {}  # live nodes (steps and their views) per block
    free: list[int] = []
    count = 0
    slots = []
    for i, (op, a, _) in enumerate(plan.steps):
        block: int | None
        if op == "rows":
            block = None
        elif op == "cols":
            block = block_of.get(a)
        else:
            if free:
                block = free.pop()
            else:
                block, count = count, count + 1
        if block is not None:
            block_of[i] = block
            users[block] = users.get(block, 0) + 1
        slots.append(-1 if block is None else block)
        for node in plan.free_after[i]:  # freed after the step's block was taken: no aliasing
            held = block_of.get(node)
            if held is not None:
                users[held] -= 1
                if users[held] == 0:
                    free.append(held)

    def int32(values: list[int] | tuple[int, ...]) -> np.ndarray:
        return np.ascontiguousarray(np.asarray(values, dtype=np.int32))

    return NativeSchedule(
        ops=int32([_OPS[op] for op, _, _ in plan.steps]),
        first=int32([a for _, a, _ in plan.steps]),
        second=int32([b for _, _, b in plan.steps]),
        excess=int32(plan.excess),
        slots=int32(slots),
        slot_count=count,
        result=plan.result,
    )


@functools.cache
def _schedule(size: int) -> NativeSchedule:
    return native_schedule(median_plan(size))


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    argtypes = [pointer, pointer, *[count] * 6, *[pointer] * 5, count, count, pointer]
    signatures = {
        torch.float32: ("wakeml_median_plan_f32", argtypes),
        torch.float64: ("wakeml_median_plan_f64", argtypes),
    }
    return native.checked_functions("median", signatures, _self_test, "the median's C kernel")


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel gets wrong on a small image with ties and infinities, if anything
    (a compiler whose defaults drop IEEE rules, such as fast math, would), or that it misses a NaN."""
    generator = torch.Generator().manual_seed(0)
    for dtype, kernel in kernels.items():
        image = torch.randint(0, 4, (2, 15, 19), generator=generator).to(dtype)
        image[0, 3, 4:9] = torch.inf
        image[1, 7:12, 2] = -torch.inf
        for size in (3, 5):
            padded = torch.nn.functional.pad(image, (size // 2,) * 4, mode="replicate")
            status, out = _run(kernel, padded, size, 15, 19)
            if status != _DONE or not torch.equal(out, run_median_plan(padded, median_plan(size), 15, 19)):
                return f"gives other values than the tensor plan in {str(dtype).replace('torch.', '')}"
        padded[1, 5, 5] = torch.nan
        if _run(kernel, padded, 5, 15, 19)[0] != _HAS_NAN:
            return "does not see a NaN"
    return None


_SCRATCH = threading.local()
"""Each thread's scratch rows, per dtype, grown as images widen; freed with the thread."""


def _scratch(values: int, dtype: torch.dtype) -> Tensor:
    held: dict[torch.dtype, Tensor] = _SCRATCH.__dict__.setdefault("by_dtype", {})
    scratch = held.get(dtype)
    if scratch is None or scratch.numel() < values:
        scratch = held[dtype] = torch.empty(max(values, 1), dtype=dtype)
    return scratch


def _run(
    kernel: Callable[..., int], padded: Tensor, size: int, height: int, width: int
) -> tuple[int, Tensor]:
    schedule = _schedule(size)
    out = padded.new_empty((*padded.shape[:-2], height, width))
    scratch = _scratch(schedule.slot_count * BLOCK_ROWS * padded.shape[-1], padded.dtype)
    status = kernel(
        padded.data_ptr(),
        out.data_ptr(),
        padded[..., 0, 0].numel(),
        padded.shape[-2],
        padded.shape[-1],
        height,
        width,
        len(schedule.ops),
        schedule.ops.ctypes.data,
        schedule.first.ctypes.data,
        schedule.second.ctypes.data,
        schedule.excess.ctypes.data,
        schedule.slots.ctypes.data,
        schedule.result,
        BLOCK_ROWS,
        scratch.data_ptr(),
    )
    return status, out


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call)."""
    return _kernels() is not None


def applies(padded: Tensor) -> bool:
    """Whether the C kernel can filter ``padded``: a dense float32 or float64 CPU tensor that
    needs no gradient (the tensor plan's minima and maxima carry one), with the kernel built."""
    return (
        padded.device.type == "cpu"
        and padded.layout == torch.strided
        and padded.dtype in (torch.float32, torch.float64)
        and not (padded.requires_grad and torch.is_grad_enabled())
        and kernel_available()
    )


def _check(padded: Tensor, size: int, height: int, width: int) -> None:
    window_radius(size)
    rows, columns = height + size - 1, width + size - 1
    if height < 0 or width < 0 or padded.dim() < 2 or tuple(padded.shape[-2:]) != (rows, columns):
        raise ValueError(
            f"a {size} x {size} median of {height} x {width} pixels reads an image padded to "
            f"{rows} x {columns}, got shape {tuple(padded.shape)}"
        )


def _tensor_plan(padded: Tensor, size: int, height: int, width: int) -> Tensor:
    out = run_median_plan(padded, median_plan(size), height, width)
    # An operator returns a tensor of its own: at size 1 the plan's result is the input itself.
    return out.clone() if out.untyped_storage().data_ptr() == padded.untyped_storage().data_ptr() else out


@torch.library.custom_op("wakeml::median_plan", mutates_args=())
def native_median(padded: Tensor, size: int, height: int, width: int) -> Tensor:
    """The size x size median of each window of an image padded by size // 2 on each side.

    Args:
        padded: (..., height + size - 1, width + size - 1); the C kernel filters float32
            and float64 CPU tensors (``applies``), the tensor plan anything else.
        size: the window's side [pixels], odd.
        height: the output's rows.
        width: the output's columns.

    Returns:
        (..., height, width), the values of ``run_median_plan``.

    Raises:
        ValueError: an even or non-positive size, or an image not padded to match.
    """
    _check(padded, size, height, width)
    kernels = _kernels() if applies(padded) else None
    if kernels is None or padded.numel() == 0:
        return _tensor_plan(padded, size, height, width)
    padded = padded.detach().contiguous()
    status, out = _run(kernels[padded.dtype], padded, size, height, width)
    if status == _DONE:
        return out
    if status == _NO_MEMORY:
        raise MemoryError(f"the median's C kernel could not allocate its list of steps ({padded.shape})")
    return _tensor_plan(padded, size, height, width)  # _HAS_NAN: torch's NaN rules


@native_median.register_fake
def _native_median_shape(padded: Tensor, size: int, height: int, width: int) -> Tensor:
    _check(padded, size, height, width)
    return padded.new_empty((*padded.shape[:-2], height, width))


__all__ = ["BLOCK_ROWS", "NativeSchedule", "applies", "kernel_available", "native_median", "native_schedule"]
