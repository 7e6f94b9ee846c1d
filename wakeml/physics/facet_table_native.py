"""The facet NRCS read off its table by the C kernel ``wakeml/native/facet_table.c``, in one loop.

``wakeml.physics.facet_table.nrcs_from_table`` puts each pixel's slopes on the table's nodes
(two passes), reads it (``grid_sample``), takes the exponential and mixes in the wake's
damping, the breaking zones and the hydrodynamic modulation: some six passes over the
margin-extended grid, whose planes are out of the core's cache by the time they are read. The
kernel does all of it per pixel in one pass. Its places and its bilinear read are
``addcmul``'s and ``grid_sample``'s arithmetic in their order, and so is the mixing; its
exponential is its own, within two units in the last place, so the two agree to float32
rounding (tested: within 1e-6 relative). On one thread of an AMD EPYC of x86 family 26, side by
side: 0.50 against 0.83 ms on ``fast``'s 400 x 320 margin-extended grid with the breaking zones
and the modulation, 1.24 against 2.14 ms on ``standard``'s 640 x 512 (docs/simulator.md, "NRCS").

The kernel is a ``torch.library`` operator, so a compiled caller keeps it in its graph, and its
gradient is the tensor version's, recomputed in the backward pass. It takes float32 CPU tensors
only (its exponential is single precision); anything else takes the tensor version. Once built
it is checked against the tensor version on small tables, with and without each of the mixing's
terms, before it is used.
"""

import ctypes
import functools
from collections.abc import Callable
from typing import Any

import torch
from torch import Tensor

from wakeml import native
from wakeml.physics.facet_table import nrcs_from_table, table_places

_DONE = 0

MAX_NODES = 46340
"""The most nodes per axis the kernel takes: its flat indices into a table are 32-bit (gathers of
16 at once); ``sim.facet_table`` stops at 4096."""

SELF_TEST_RTOL = 1e-6
"""How far (relative) the built kernel may be from the tensor version in its self-test: float32
rounding of a few operations, the exponential's included (its tests hold it to 1e-6)."""


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    # The slopes, images, pixels, tables, channels, nodes, then the places, the three optional
    # terms and the output.
    argtypes = [pointer, pointer, count, count, pointer, count, count, *[pointer] * 5]
    signatures = {torch.float32: ("wakeml_facet_table_f32", argtypes)}
    return native.checked_functions("facet_table", signatures, _self_test, "the facet table's C kernel")


def _example(images: int, rows: int, columns: int, nodes: int, seed: int) -> dict[str, Tensor]:
    """Slopes, a table, its extents and the mixing's terms, as a scene would give them."""
    generator = torch.Generator().manual_seed(seed)

    def normal(*shape: int, scale: float = 1.0) -> Tensor:
        return scale * torch.randn(shape, generator=generator)

    slope_x, slope_y = normal(images, rows, columns, scale=0.1), normal(images, rows, columns, scale=0.1)
    # A span a little short of the slopes' own, so that some read the table's edges.
    low_x, low_y = slope_x.amin(dim=(1, 2), keepdim=True) + 0.01, slope_y.amin(dim=(1, 2), keepdim=True)
    span_x = slope_x.amax(dim=(1, 2), keepdim=True) - low_x
    span_y = slope_y.amax(dim=(1, 2), keepdim=True) - low_y - 0.01
    return {
        "slope_x": slope_x,
        "slope_y": slope_y,
        "log_table": normal(images, 2, nodes, nodes, scale=0.5) - 4.0,
        "low_x": low_x,
        "span_x": span_x,
        "low_y": low_y,
        "span_y": span_y,
        "hydrodynamic": normal(images, rows, columns, scale=0.6),  # some below -1: clamped
        # Shares below 1/2 in even images, above in odd ones: torch.lerp's two forms.
        "zones": 0.5 * torch.rand(images, 2, 1, generator=generator)
        + 0.5 * (torch.arange(images) % 2).reshape(images, 1, 1),
        "bragg_damping": torch.rand(images, rows, columns, generator=generator),
    }


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel gets wrong against the tensor version, with and without each of the
    mixing's terms, if anything."""
    example = _example(2, 19, 23, 16, seed=0)
    for zones in (False, True):
        for hydrodynamic in (False, True):
            for damping in (False, True):
                case = _case(example, zones, hydrodynamic, damping)
                expected = nrcs_from_table(**case)
                status, out = _run(kernels[torch.float32], **case)
                if status != _DONE or not torch.allclose(out, expected, rtol=SELF_TEST_RTOL, atol=0.0):
                    return "gives other values than the tensor version"
    return None


def _case(example: dict[str, Tensor], zones: bool, hydrodynamic: bool, damping: bool) -> dict[str, Any]:
    """``example`` with the mixing's terms chosen (a one-channel table without zones)."""
    case: dict[str, Any] = dict(example)
    if not zones:
        case["log_table"] = example["log_table"][:, :1]
    case["zones"] = example["zones"] if zones else None
    case["hydrodynamic"] = example["hydrodynamic"] if hydrodynamic else None
    case["bragg_damping"] = example["bragg_damping"] if damping else None
    return case


def _run(
    kernel: Callable[..., int],
    slope_x: Tensor,
    slope_y: Tensor,
    log_table: Tensor,
    low_x: Tensor,
    span_x: Tensor,
    low_y: Tensor,
    span_y: Tensor,
    hydrodynamic: Tensor | None = None,
    zones: Tensor | None = None,
    bragg_damping: Tensor | None = None,
) -> tuple[int, Tensor]:
    """The kernel's status and output for ``nrcs_from_table``'s arguments (float32, on the CPU)."""
    images = slope_x.shape[0]
    (offset_x, scale_x), (offset_y, scale_y) = table_places(low_x, span_x), table_places(low_y, span_y)
    places = torch.stack([offset_x, scale_x, offset_y, scale_y], 1).reshape(images, 4).contiguous()
    slope_x, slope_y = slope_x.contiguous(), slope_y.contiguous()
    table = log_table.contiguous()
    extras = [
        None if t is None else t.contiguous()
        for t in (hydrodynamic, bragg_damping, None if zones is None else zones[:, 0, 0])
    ]
    out = torch.empty_like(slope_x, memory_format=torch.contiguous_format)
    status = kernel(
        slope_x.data_ptr(),
        slope_y.data_ptr(),
        images,
        slope_x[0].numel() if images else 0,
        table.data_ptr(),
        table.shape[1],
        table.shape[-1],
        places.data_ptr(),
        *(None if t is None else t.data_ptr() for t in extras),
        out.data_ptr(),
    )
    return status, out


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call)."""
    return _kernels() is not None


def applies(slope_x: Tensor, *others: Tensor | None) -> bool:
    """Whether the C kernel can read the table for these arguments: dense float32 CPU tensors
    (``others``: every other tensor argument, None for one not given), with the kernel built."""
    return (
        all(
            t.device.type == "cpu" and t.layout == torch.strided and t.dtype == torch.float32
            for t in (slope_x, *others)
            if t is not None
        )
        and kernel_available()
    )


def _check(
    slope_x: Tensor,
    slope_y: Tensor,
    log_table: Tensor,
    extents: tuple[Tensor, ...],
    hydrodynamic: Tensor | None,
    zones: Tensor | None,
    bragg_damping: Tensor | None,
) -> None:
    """Raise a ValueError naming the argument whose shape does not fit the slopes'."""
    if slope_x.dim() != 3 or slope_y.shape != slope_x.shape:
        raise ValueError(
            "the facet table is read at (B, rows, n) slopes of one shape, got "
            f"{tuple(slope_x.shape)} and {tuple(slope_y.shape)}"
        )
    images = slope_x.shape[0]
    channels = 2 if zones is not None else 1
    if (
        log_table.dim() != 4
        or log_table.shape[:2] != (images, channels)
        or log_table.shape[2] != log_table.shape[3]
    ):
        raise ValueError(
            f"the facet table is (B, C, N, N) with C = {channels} {'with' if zones is not None else 'without'} "
            f"breaking zones, got {tuple(log_table.shape)} for {images} images"
        )
    if not 2 <= log_table.shape[-1] <= MAX_NODES:
        raise ValueError(f"the facet table takes 2 to {MAX_NODES} nodes per axis, got {log_table.shape[-1]}")
    for name, extent in zip(("low_x", "span_x", "low_y", "span_y"), extents, strict=True):
        if extent.shape != (images, 1, 1):
            raise ValueError(f"the facet table's {name} is (B, 1, 1), got {tuple(extent.shape)}")
    for name, field in (("hydrodynamic", hydrodynamic), ("bragg_damping", bragg_damping)):
        if field is not None and field.shape != slope_x.shape:
            raise ValueError(
                f"the facet table's {name} is a field of the slopes' shape {tuple(slope_x.shape)}, "
                f"got {tuple(field.shape)}"
            )
    if zones is not None and zones.shape != (images, 2, 1):
        raise ValueError(f"the breaking zones' (q, r) are (B, 2, 1), got {tuple(zones.shape)}")


@torch.library.custom_op("wakeml::nrcs_from_table", mutates_args=())
def native_nrcs_from_table(
    slope_x: Tensor,
    slope_y: Tensor,
    log_table: Tensor,
    low_x: Tensor,
    span_x: Tensor,
    low_y: Tensor,
    span_y: Tensor,
    hydrodynamic: Tensor | None = None,
    zones: Tensor | None = None,
    bragg_damping: Tensor | None = None,
) -> Tensor:
    """``wakeml.physics.facet_table.nrcs_from_table``, by the C kernel where it ``applies``.

    Takes and returns what the tensor version does.

    Raises:
        ValueError: tensors of other shapes (which, and what was expected).
    """
    extents = (low_x, span_x, low_y, span_y)
    _check(slope_x, slope_y, log_table, extents, hydrodynamic, zones, bragg_damping)
    args = (slope_x, slope_y, log_table, *extents, hydrodynamic, zones, bragg_damping)
    if slope_x.numel() == 0:
        return torch.empty_like(slope_x, memory_format=torch.contiguous_format)
    kernels = _kernels() if applies(*args) else None
    if kernels is None:
        return nrcs_from_table(*args).contiguous()
    status, out = _run(kernels[torch.float32], *(None if t is None else t.detach() for t in args))
    if status != _DONE:
        raise ValueError(f"the facet table's C kernel refused its arguments (status {status})")
    return out


@native_nrcs_from_table.register_fake
def _native_nrcs_from_table_shape(
    slope_x: Tensor,
    slope_y: Tensor,
    log_table: Tensor,
    low_x: Tensor,
    span_x: Tensor,
    low_y: Tensor,
    span_y: Tensor,
    hydrodynamic: Tensor | None = None,
    zones: Tensor | None = None,
    bragg_damping: Tensor | None = None,
) -> Tensor:
    _check(slope_x, slope_y, log_table, (low_x, span_x, low_y, span_y), hydrodynamic, zones, bragg_damping)
    return torch.empty_like(slope_x, memory_format=torch.contiguous_format)


def _keep_inputs(ctx: Any, inputs: tuple[Any, ...], output: Tensor) -> None:
    """Save the tensors given (None are not saved) and which were given."""
    ctx.given = tuple(t is not None for t in inputs)
    ctx.save_for_backward(*(t for t in inputs if t is not None))


def _gradients(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
    """The tensor version's gradient (its forward run again with autograd on)."""
    saved = iter(ctx.saved_tensors)
    args = [next(saved) if given else None for given in ctx.given]
    # One flag per input up to the last one given: a trailing None has none.
    wants = (*ctx.needs_input_grad, *[False] * (len(args) - len(ctx.needs_input_grad)))
    with torch.enable_grad():
        args = [
            None if t is None else t.detach().requires_grad_(bool(wanted))
            for t, wanted in zip(args, wants, strict=True)
        ]
        out = nrcs_from_table(*args)
        inputs = [t for t in args if t is not None and t.requires_grad]
        found = iter(torch.autograd.grad(out, inputs, grad, allow_unused=True) if inputs else ())
    return tuple(next(found) if t is not None and t.requires_grad else None for t in args)


native_nrcs_from_table.register_autograd(_gradients, setup_context=_keep_inputs)


__all__ = ["MAX_NODES", "SELF_TEST_RTOL", "applies", "kernel_available", "native_nrcs_from_table"]
