"""The resize to the output grid run by the C kernel ``wakeml/native/resize.c``.

``wakeml.physics.resolution.resize_images`` applies interpolate's antialiased bicubic weights as
two sparse products per image, with a transposed copy between them and a clamp after: on
``fast``'s 294 x 294 noise grid, resized to 227 x 227, some ten calls into torch an image, each
with its own output to allocate and fill. The kernel does the same sums in four passes that
stay in the core's cache: a product, a tiled transpose, the other product and a transpose that
clamps. Each output is the sum of the same weighted values in the same order from 0, so the two
agree to float rounding (tested: within 1e-6 relative in float32; bit for bit on the machine that
measured it). On one thread of an AMD EPYC of x86 family 26, side by side by the hour, the
operator took 0.10-0.14 ms an image against 0.12-0.20 ms for the sparse products (0.62-0.69
times; docs/simulator.md, "Speckle and denoising").

The kernel is a ``torch.library`` operator, so a compiled caller keeps it in its graph. It takes
float32 and float64 CPU tensors; anything else takes the tensor version. It carries no gradient:
a caller whose images need one calls ``resize_images`` (the sparse products carry it), as the
simulator does where ``applies`` says no. Once built it is checked against the tensor version on
small images, down and up and past a block of its sums, before it is used.
"""

import ctypes
import functools
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from wakeml import native
from wakeml.physics.resolution import resize_images, resize_weights

_DONE = 0

SELF_TEST_RTOL = {torch.float32: 1e-6, torch.float64: 1e-13}
"""How far (relative to the image's largest value) the built kernel may be from the tensor
version in its self-test: float rounding, where another build adds the same terms differently."""


@dataclass(frozen=True)
class CsrWeights:
    """One axis's resize weights as the kernel reads them: int32 CSR offsets and indices."""

    offsets: Tensor
    index: Tensor
    weight: Tensor


@functools.cache
def csr_weights(source: int, size: int, dtype: torch.dtype) -> CsrWeights:
    """``resize_weights(source, size, dtype)`` in int32 CSR arrays (cached, like the weights)."""
    sparse = resize_weights(source, size, dtype)
    return CsrWeights(
        offsets=sparse.crow_indices().to(torch.int32).contiguous(),
        index=sparse.col_indices().to(torch.int32).contiguous(),
        weight=sparse.values().contiguous(),
    )


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    # The images, the output, the scratch, then count, height, width, the output's height and
    # width, and the rows' and the columns' offsets, indices and weights.
    argtypes = [*[pointer] * 3, *[count] * 5, *[pointer] * 6]
    signatures = {
        torch.float32: ("wakeml_resize_f32", argtypes),
        torch.float64: ("wakeml_resize_f64", argtypes),
    }
    return native.checked_functions("resize", signatures, _self_test, "the resize's C kernel")


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel gets wrong against the tensor version, down and up and on an
    image wider than tall, if anything."""
    generator = torch.Generator().manual_seed(0)
    for dtype, kernel in kernels.items():
        # Down, up, and both passes past a block of the kernel's sums (its production loop).
        for shape, size in (((2, 29, 37), 17), ((1, 9, 9), 14), ((1, 150, 170), 140)):
            images = torch.rand(shape, generator=generator, dtype=dtype) - 0.1
            expected = resize_images(images, size)
            status, out = _run(kernel, images, size)
            scale = float(expected.abs().max())
            if status != _DONE or float((out - expected).abs().max()) > SELF_TEST_RTOL[dtype] * scale:
                return f"gives other values than the tensor version in {str(dtype).replace('torch.', '')}"
    return None


def _run(kernel: Callable[..., int], images: Tensor, size: int) -> tuple[int, Tensor]:
    """The kernel's status and output for (B, H, W) ``images`` resized to (B, size, size)."""
    count, height, width = images.shape
    images = images.contiguous()
    rows, columns = csr_weights(height, size, images.dtype), csr_weights(width, size, images.dtype)
    out = images.new_empty((count, size, size))
    scratch = images.new_empty((2 * size * width + size * size,))
    status = kernel(
        images.data_ptr(),
        out.data_ptr(),
        scratch.data_ptr(),
        count,
        height,
        width,
        size,
        size,
        *(t.data_ptr() for t in (rows.offsets, rows.index, rows.weight)),
        *(t.data_ptr() for t in (columns.offsets, columns.index, columns.weight)),
    )
    return status, out


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call)."""
    return _kernels() is not None


def applies(images: Tensor) -> bool:
    """Whether the C kernel can resize ``images``: a dense float32 or float64 CPU tensor that needs
    no gradient, with the kernel built."""
    return (
        images.device.type == "cpu"
        and images.layout == torch.strided
        and images.dtype in (torch.float32, torch.float64)
        and not (images.requires_grad and torch.is_grad_enabled())
        and kernel_available()
    )


def _check(images: Tensor, size: int) -> None:
    if images.dim() != 3 or min(images.shape[1:]) < 1:
        raise ValueError(
            f"the resize takes (B, H, W) images of at least one pixel, got {tuple(images.shape)}"
        )
    if size < 1:
        raise ValueError(f"the resize's output size is at least 1 pixel, got {size}")


@torch.library.custom_op("wakeml::resize_images", mutates_args=())
def native_resize(images: Tensor, size: int) -> Tensor:
    """``wakeml.physics.resolution.resize_images``, by the C kernel where it ``applies``.

    Args:
        images: (B, H, W).
        size: the output's pixels per side.

    Returns:
        (B, size, size), contiguous, a tensor of its own (also where ``images`` has that size).

    Raises:
        ValueError: images that are not (B, H, W), or a size below 1.
    """
    _check(images, size)
    if images.shape[0] == 0:
        return images.new_empty((0, size, size))
    if tuple(images.shape[1:]) == (size, size):  # the tensor version's own image: a copy of it
        return images.clone(memory_format=torch.contiguous_format)
    kernels = _kernels() if applies(images) else None
    if kernels is None:
        return resize_images(images, size).contiguous()
    status, out = _run(kernels[images.dtype], images.detach(), size)
    if status != _DONE:
        raise ValueError(f"the resize's C kernel refused its arguments (status {status})")
    return out


@native_resize.register_fake
def _native_resize_shape(images: Tensor, size: int) -> Tensor:
    _check(images, size)
    return images.new_empty((images.shape[0], size, size))


__all__ = ["SELF_TEST_RTOL", "CsrWeights", "applies", "csr_weights", "kernel_available", "native_resize"]
