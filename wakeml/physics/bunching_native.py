"""Velocity bunching run by the C kernel ``wakeml/native/bunching.c``, a row of cells at a time.

``wakeml.physics.bunching.velocity_bunching`` works out each cell's displaced interval and
its four shares as about twenty whole-grid tensor passes, then deposits them with four
scatter-adds and one running sum; compiled, inductor fuses the passes but not the scatters,
which it leaves to ATen. The C kernel works out one row of cells (a vectorised loop) and
deposits it (a scalar one) before the next row, and the deposits land within a few tens of
rows of it, so the grid stays in the core's cache. Its elementwise steps are the tensor
version's in the same order and precision; the deposits and the running sum add in another
order, and each range line's totals are summed in float64, so the two agree to float
rounding (tested: in float64 within 1e-12 of the mean return; in float32 within twice the
tensor version's own distance from float64).

A shift that is not finite, or that moves a cell's edge 2^40 cells or more, is refused with a
``ValueError`` (the tensor version refuses the first too, and would try to allocate a buffer
spanning every edge for the second). The kernel is a ``torch.library`` operator, so a compiled
caller keeps it in its graph, and its gradient is the tensor version's, recomputed in the
backward pass. It runs on the calling thread, on float32 and float64 CPU tensors; anything else
takes the tensor version. Once built it is checked against the tensor version on small grids
(shifts within a cell, folds, wraps past the period) and a far edge before it is used.
"""

import ctypes
import functools
from collections.abc import Callable
from typing import Any

import torch
from torch import Tensor

from wakeml import native
from wakeml.physics.bunching import MIN_WIDTH_CELLS, velocity_bunching

_DONE, _NO_MEMORY, _FAR = 0, 1, 2

MAX_COLUMNS = 2**22
"""The widest grid the kernel takes: its flat indices (an edge below 2^40 times the columns)
then stay below 2^62; wider ones take the tensor version."""


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    signatures = {
        dtype: (f"wakeml_bunching_{suffix}", [pointer, pointer, pointer, count, count, count, real, real])
        for dtype, suffix, real in (
            (torch.float32, "f32", ctypes.c_float),
            (torch.float64, "f64", ctypes.c_double),
        )
    }
    return native.checked_functions("bunching", signatures, _self_test, "velocity bunching's C kernel")


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel gets wrong on small grids, with shifts within a cell (most rows then
    deposit without wrapping) and shifts that fold cells over and carry them past the period, if
    anything, or that it misses an edge beyond 2^40 cells."""
    generator = torch.Generator().manual_seed(0)
    sigma = torch.rand(2, 23, 7, generator=generator, dtype=torch.float64)
    normals = torch.randn(2, 23, 7, generator=generator, dtype=torch.float64)
    cases = [(shift, velocity_bunching(sigma, shift, 1.5)) for shift in (0.4 * normals, 40.0 * normals)]
    for dtype, kernel in kernels.items():
        for shift, expected in cases:
            status, out = _run(kernel, sigma.to(dtype), shift.to(dtype), 1.5)
            tolerance = 1e-4 if dtype == torch.float32 else 1e-10
            if status != _DONE or not torch.allclose(out.double(), expected, rtol=0.0, atol=tolerance):
                return f"gives other values than the tensor version in {str(dtype).replace('torch.', '')}"
        far = (40.0 * normals).to(dtype)
        far[1, 4, 3] = 2.0**42
        if _run(kernel, sigma.to(dtype), far, 1.5)[0] != _FAR:
            return "does not see an edge beyond 2^40 cells"
    return None


def _run(kernel: Callable[..., int], sigma: Tensor, shift: Tensor, spacing: float) -> tuple[int, Tensor]:
    out = torch.empty_like(sigma, memory_format=torch.contiguous_format)
    images, rows, columns = sigma.shape
    status = kernel(
        sigma.data_ptr(),
        shift.data_ptr(),
        out.data_ptr(),
        images,
        rows,
        columns,
        0.5 / spacing,
        MIN_WIDTH_CELLS,
    )
    return status, out


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call)."""
    return _kernels() is not None


def applies(sigma: Tensor, displacement: Tensor) -> bool:
    """Whether the C kernel can bunch ``sigma`` by ``displacement``: dense float32 or float64
    CPU tensors up to ``MAX_COLUMNS`` wide, the shift of a real dtype, with the kernel built."""
    return (
        sigma.device.type == "cpu"
        and displacement.device.type == "cpu"
        and sigma.layout == torch.strided
        and displacement.layout == torch.strided
        and sigma.dtype in (torch.float32, torch.float64)
        and displacement.dtype.is_floating_point
        and sigma.shape[-1] <= MAX_COLUMNS
        and kernel_available()
    )


def _check(sigma: Tensor, displacement: Tensor, spacing: float) -> None:
    if sigma.dim() != 3 or displacement.shape != sigma.shape:
        raise ValueError(
            "velocity bunching takes sigma and its azimuth shift as (B, Nx, Ny) tensors of one "
            f"shape, got {tuple(sigma.shape)} and {tuple(displacement.shape)}"
        )
    if not spacing > 0.0 or spacing == float("inf"):
        raise ValueError(f"velocity bunching: spacing = {spacing!r} m must be positive and finite")


@torch.library.custom_op("wakeml::velocity_bunching", mutates_args=())
def native_velocity_bunching(sigma: Tensor, displacement: Tensor, spacing: float) -> Tensor:
    """``wakeml.physics.bunching.velocity_bunching``, by the C kernel where it ``applies``.

    Takes and returns what the tensor version does.

    Raises:
        ValueError: tensors of other shapes, a spacing that is not positive and finite, or a
            shift that is not finite or moves an edge 2^40 cells or more.
        MemoryError: the kernel could not allocate its rows of scratch.
    """
    _check(sigma, displacement, spacing)
    if sigma.numel() == 0:
        return torch.empty_like(sigma, memory_format=torch.contiguous_format)
    kernels = _kernels() if applies(sigma, displacement) else None
    if kernels is None:
        return velocity_bunching(sigma, displacement, spacing)
    sigma = sigma.detach().contiguous()
    shift = displacement.detach().to(sigma.dtype).contiguous()
    status, out = _run(kernels[sigma.dtype], sigma, shift, spacing)
    if status == _DONE:
        return out
    if status == _NO_MEMORY:
        raise MemoryError(f"velocity bunching's C kernel could not allocate its scratch rows ({sigma.shape})")
    if not bool(torch.isfinite(shift).all()):
        raise ValueError("velocity bunching: an azimuth shift is not finite")  # the tensor version's words
    raise ValueError(
        "velocity bunching: an azimuth shift moves a cell edge 2^40 cells or more "
        f"(the largest is {float(shift.abs().max()):.4g} m, at {spacing!r} m a cell)"
    )


@native_velocity_bunching.register_fake
def _native_velocity_bunching_shape(sigma: Tensor, displacement: Tensor, spacing: float) -> Tensor:
    _check(sigma, displacement, spacing)
    return torch.empty_like(sigma, memory_format=torch.contiguous_format)


def _keep_inputs(ctx: Any, inputs: tuple[Tensor, Tensor, float], output: Tensor) -> None:
    sigma, displacement, spacing = inputs
    ctx.save_for_backward(sigma, displacement)
    ctx.spacing = spacing


def _gradients(ctx: Any, grad: Tensor) -> tuple[Tensor | None, Tensor | None, None]:
    """The tensor version's gradient (its forward run again with autograd on)."""
    sigma, displacement = ctx.saved_tensors
    wants_sigma, wants_shift = ctx.needs_input_grad[:2]
    with torch.enable_grad():
        sigma = sigma.detach().requires_grad_(wants_sigma)
        displacement = displacement.detach().requires_grad_(wants_shift)
        out = velocity_bunching(sigma, displacement, ctx.spacing)
        inputs = [t for t in (sigma, displacement) if t.requires_grad]
        found = iter(torch.autograd.grad(out, inputs, grad, allow_unused=True))
    return (next(found) if wants_sigma else None, next(found) if wants_shift else None, None)


native_velocity_bunching.register_autograd(_gradients, setup_context=_keep_inputs)


__all__ = ["MAX_COLUMNS", "applies", "kernel_available", "native_velocity_bunching"]
