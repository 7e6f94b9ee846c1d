"""Speckle and thermal noise drawn by the C kernel ``wakeml/native/speckle.c``, in one pass.

``wakeml.physics.speckle.speckled_intensity`` maps each uniform through the logit table of its
law (a division, a logarithm, a clamp, four gathers, a cubic and an exponential, about fifteen
passes over the image eagerly) and then multiplies and adds in turn. The C kernel reads each
uniform's interval off its bits in the law's binade table (``wakeml.physics.binade_quantile``:
no logarithm or exponential), evaluates the cubic and forms the noisy intensity in the same
loop: about 0.3 of the eager time of the stage's arithmetic at 294^2 (its uniforms, which the
seed's streams fix, are drawn by torch as before).

The binade tables give each law's quantile function within 2e-10 (relative) of its exact values
for Gamma shapes from 0.5 and the one-look K laws (the logit tables are closer still; both tested),
so the two ways agree to float32 rounding: a sample's factor may round to the neighbouring
float32 number. The kernel runs float32 images only; float64 scenes keep the tensor version,
whose factors are the reference. It is a ``torch.library`` operator (a compiled caller keeps
it in its graph) with a gradient with respect to the intensity and the noise's mean, and runs on
the calling thread. Once built it is checked against ``quantile_by_binades`` (the same
arithmetic as tensor operations, bit for bit, for any float64 input) before it is used.
"""

import ctypes
import functools
import os
import threading
from collections.abc import Callable, Sequence
from typing import Any

import torch
from torch import Tensor

from wakeml import native
from wakeml.physics.binade_quantile import PER_SIDE, binade_table, quantile_by_binades
from wakeml.physics.speckle import Inversion, QuantileLaw, speckled_intensity

_DONE = 0

MAX_DRAWS = 2
"""The most draws a sample's speckle factor takes (texture and speckle drawn apart)."""


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    argtypes = [pointer, pointer, pointer, count, pointer, pointer, pointer, pointer, count, count, count]
    signatures = {torch.float32: ("wakeml_speckle_f32", argtypes)}
    return native.checked_functions("speckle", signatures, _self_test, "the speckle's C kernel")


_tables: dict[tuple[QuantileLaw, ...], Tensor] = {}
_building = threading.Lock()


def _new_lock_in_child() -> None:
    # A child forked while another thread was building holds that thread's lock, held for ever.
    global _building
    _building = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_new_lock_in_child)


def tables_of(laws: Sequence[QuantileLaw]) -> Tensor:
    """The binade tables of ``laws``, stacked: (len(laws), 4, 2 PER_SIDE) float64, built once per law
    (about a second for a K law's bisections, milliseconds for a gamma's). A lock keeps the threads
    of a batch from building one at once; a table built is read without it."""
    key = tuple(laws)
    found = _tables.get(key)
    if found is None:
        with _building:
            found = _tables.get(key)
            if found is None:
                found = torch.stack([binade_table(law) for law in key]).contiguous()
                _tables[key] = found
    return found


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel gets wrong against ``quantile_by_binades``, if anything: one and two
    draws, with and without noise, at the ends of the uniforms' range and at 1/2."""
    generator = torch.Generator().manual_seed(0)
    shape = (2, 3, 37)
    intensity = torch.rand(shape, generator=generator, dtype=torch.float32) + 0.5
    uniforms = torch.rand((2, 3, 3, 37), generator=generator, dtype=torch.float64)
    ends = torch.tensor([0.0, 2.0**-53, 0.25, 0.5, 0.5 + 2.0**-53, 0.75, 1.0 - 2.0**-53], dtype=torch.float64)
    uniforms[:, :, 0, : ends.numel()] = ends
    mean = torch.tensor([0.3, 0.07], dtype=torch.float32).reshape(2, 1, 1)
    tables = tables_of([QuantileLaw("gamma", 1.0), QuantileLaw("gamma", 3.5), QuantileLaw("gamma", 0.7)])
    for draws in (1, 2):
        speckle_uniforms = uniforms[:, :draws].contiguous()
        factor = quantile_by_binades(tables[0], speckle_uniforms[:, 0])
        if draws == 2:
            factor = factor * quantile_by_binades(tables[1], speckle_uniforms[:, 1])
        for noisy_too in (False, True):
            expected = intensity * factor.to(torch.float32)
            noise: tuple[Tensor, Tensor, Tensor] | None = None
            if noisy_too:
                noise = (mean, uniforms[:, 2].contiguous(), tables[2])
                expected = expected + mean * quantile_by_binades(tables[2], noise[1]).to(torch.float32)
            status, out = _run(kernels[torch.float32], intensity, speckle_uniforms, tables[:draws], noise)
            if status != _DONE or not torch.equal(out, expected):
                with_noise = "with" if noisy_too else "without"
                return f"gives other values than its tensor arithmetic ({draws} draws, {with_noise} noise)"
    return None


def _run(
    kernel: Callable[..., int],
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle_tables: Tensor,
    noise: tuple[Tensor, Tensor, Tensor] | None,
) -> tuple[int, Tensor]:
    out = torch.empty_like(intensity, memory_format=torch.contiguous_format)
    images = intensity.shape[0]
    pixels = intensity[0].numel() if images else 0
    mean, noise_uniforms, noise_table = (t.data_ptr() for t in noise) if noise is not None else (None,) * 3
    status = kernel(
        intensity.data_ptr(),
        speckle_uniforms.data_ptr(),
        speckle_tables.data_ptr(),
        speckle_tables.shape[0],
        mean,
        noise_uniforms,
        noise_table,
        out.data_ptr(),
        images,
        pixels,
        PER_SIDE,
    )
    return status, out


def tables_for(inversions: Sequence[Inversion]) -> Tensor:
    """``tables_of`` the laws the ``inversions`` draw.

    Raises:
        ValueError: an inversion's law is not known (``laws_of``).
    """
    laws = laws_of(inversions)
    if laws is None:
        raise ValueError("the speckle's C kernel reads binade tables of known laws only: see applies()")
    return tables_of(laws)


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call)."""
    return _kernels() is not None


def laws_of(inversions: Sequence[Inversion]) -> tuple[QuantileLaw, ...] | None:
    """The laws the ``inversions`` draw, or None where one is not known (a table made elsewhere)."""
    laws = tuple(inversion.law for inversion in inversions)
    return None if any(law is None for law in laws) else laws  # type: ignore[return-value]


def applies(intensity: Tensor, speckle: Sequence[Inversion], noise: Sequence[Inversion] = ()) -> bool:
    """Whether the C kernel can draw the noisy intensity: a float32 CPU image, one or two speckle
    draws and at most one noise draw of known laws, with the kernel built."""
    return (
        intensity.device.type == "cpu"
        and intensity.layout == torch.strided
        and intensity.dtype == torch.float32
        and 1 <= len(speckle) <= MAX_DRAWS
        and len(noise) <= 1
        and laws_of([*speckle, *noise]) is not None
        and kernel_available()
    )


def _check(
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle_tables: Tensor,
    noise_mean: Tensor | None,
    noise_uniforms: Tensor | None,
    noise_table: Tensor | None,
) -> None:
    given = [
        t
        for t in (intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table)
        if t is not None
    ]
    for tensor in given:
        if (
            tensor.device.type != "cpu"
            or tensor.layout != torch.strided
            or not tensor.dtype.is_floating_point
        ):
            raise ValueError(
                "the speckle's C kernel takes dense floating-point CPU tensors, got one of "
                f"{tensor.dtype} on {tensor.device} ({tensor.layout})"
            )
    if intensity.dim() != 3 or speckle_tables.dim() != 3:
        raise ValueError(
            f"the speckle's C kernel takes a (B, H, W) intensity and (draws, 4, 2 PER_SIDE) tables, got "
            f"{tuple(intensity.shape)} and {tuple(speckle_tables.shape)}"
        )
    images, draws = intensity.shape[0], speckle_tables.shape[0]
    if speckle_uniforms.shape != (images, draws, *intensity.shape[1:]):
        raise ValueError(
            f"the speckle's C kernel takes a (B, H, W) intensity and (B, draws, H, W) uniforms, got "
            f"{tuple(intensity.shape)} and {tuple(speckle_uniforms.shape)} for {draws} draws"
        )
    if not 1 <= draws <= MAX_DRAWS or speckle_tables.shape[1:] != (4, 2 * PER_SIDE):
        raise ValueError(
            f"the speckle's C kernel takes 1 to {MAX_DRAWS} binade tables, got {tuple(speckle_tables.shape)}"
        )
    noise_given = [t is not None for t in (noise_mean, noise_uniforms, noise_table)]
    if any(noise_given) and not all(noise_given):
        raise ValueError(
            "the speckle's C kernel takes the noise's mean, uniforms and table together, or none"
        )
    if noise_mean is not None and noise_uniforms is not None and noise_table is not None:
        if noise_mean.shape != (images, 1, 1) or noise_uniforms.shape != intensity.shape:
            raise ValueError(
                f"thermal noise: a (B, 1, 1) mean and (B, H, W) uniforms, got {tuple(noise_mean.shape)} "
                f"and {tuple(noise_uniforms.shape)} for an intensity of {tuple(intensity.shape)}"
            )
        if noise_table.shape != (4, 2 * PER_SIDE):
            raise ValueError(f"thermal noise: a binade table, got {tuple(noise_table.shape)}")


@torch.library.custom_op("wakeml::speckled_intensity", mutates_args=())
def native_speckled_intensity(
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle_tables: Tensor,
    noise_mean: Tensor | None = None,
    noise_uniforms: Tensor | None = None,
    noise_table: Tensor | None = None,
) -> Tensor:
    """intensity x (the speckle draws' product) + noise mean x (the noise draw), by the C kernel.

    Args:
        intensity: (B, H, W) float32, on the CPU.
        speckle_uniforms: (B, draws, H, W) float64 uniforms on [0, 1).
        speckle_tables: (draws, 4, 2 PER_SIDE) binade tables (``tables_of``).
        noise_mean: the thermal noise's mean per image (B, 1, 1), taken in float32 (as the intensity),
            or None for none.
        noise_uniforms: (B, H, W) float64 uniforms of the noise.
        noise_table: (4, 2 PER_SIDE), the noise's binade table.

    Raises:
        ValueError: tensors of other shapes, not floating point or not on the CPU, or the kernel
            is not available.
    """
    _check(intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table)
    kernels = _kernels() if intensity.device.type == "cpu" and intensity.dtype == torch.float32 else None
    if kernels is None:
        raise ValueError(
            "the speckle's C kernel is not built, or the intensity is not float32 on the CPU "
            f"({intensity.dtype}, {intensity.device}): see applies()"
        )
    noise = None
    if noise_mean is not None and noise_uniforms is not None and noise_table is not None:
        means = noise_mean.detach().to(torch.float32).reshape(-1).contiguous()
        noise = (
            means,
            noise_uniforms.detach().to(torch.float64).contiguous(),
            noise_table.to(torch.float64).contiguous(),
        )
    status, out = _run(
        kernels[torch.float32],
        intensity.detach().contiguous(),
        speckle_uniforms.detach().to(torch.float64).contiguous(),
        speckle_tables.to(torch.float64).contiguous(),
        noise,
    )
    if status != _DONE:
        raise ValueError(f"the speckle's C kernel refused its arguments (status {status})")
    return out


@native_speckled_intensity.register_fake
def _native_speckled_intensity_shape(
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle_tables: Tensor,
    noise_mean: Tensor | None = None,
    noise_uniforms: Tensor | None = None,
    noise_table: Tensor | None = None,
) -> Tensor:
    _check(intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table)
    return torch.empty_like(intensity, memory_format=torch.contiguous_format)


def _keep_inputs(ctx: Any, inputs: tuple[Any, ...], output: Tensor) -> None:
    intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table = inputs
    ctx.save_for_backward(
        intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table
    )


def _gradients(ctx: Any, grad: Tensor) -> tuple[Tensor | None, ...]:
    """d/d intensity = the speckle factor (cast as the forward pass casts it), and d/d mean = the
    noise factor summed over each image: both from the kernel itself, on ones and zeros."""
    intensity, speckle_uniforms, speckle_tables, noise_mean, noise_uniforms, noise_table = ctx.saved_tensors
    wants_intensity = ctx.needs_input_grad[0]
    wants_mean = len(ctx.needs_input_grad) > 3 and ctx.needs_input_grad[3] and noise_mean is not None
    grad_intensity = grad_mean = None
    if wants_intensity:
        factor = native_speckled_intensity(torch.ones_like(intensity), speckle_uniforms, speckle_tables)
        grad_intensity = grad * factor
    if wants_mean:
        zeros, ones = torch.zeros_like(intensity), torch.ones_like(noise_mean)
        noise = native_speckled_intensity(
            zeros, speckle_uniforms, speckle_tables, ones, noise_uniforms, noise_table
        )
        grad_mean = (grad * noise).sum(dim=(1, 2)).reshape(noise_mean.shape).to(noise_mean.dtype)
    return grad_intensity, None, None, grad_mean, None, None


native_speckled_intensity.register_autograd(_gradients, setup_context=_keep_inputs)


def speckled_intensity_by_binades(
    intensity: Tensor,
    speckle_uniforms: Tensor,
    speckle: Sequence[Inversion],
    noise_mean: Tensor | None = None,
    noise_uniforms: Tensor | None = None,
    noise: Sequence[Inversion] = (),
) -> Tensor:
    """``wakeml.physics.speckle.speckled_intensity``, by the C kernel where it ``applies``, else by
    the tensor version. Takes what the tensor version takes."""
    with_noise = noise_mean is not None and noise_uniforms is not None
    if not applies(intensity, speckle, noise if with_noise else ()):
        return speckled_intensity(intensity, speckle_uniforms, speckle, noise_mean, noise_uniforms, noise)
    tables = tables_for(speckle)
    if not with_noise:
        return native_speckled_intensity(intensity, speckle_uniforms, tables)
    assert noise_mean is not None and noise_uniforms is not None
    return native_speckled_intensity(
        intensity, speckle_uniforms, tables, noise_mean, noise_uniforms[:, 0], tables_for(noise)[0]
    )


__all__ = [
    "MAX_DRAWS",
    "applies",
    "kernel_available",
    "laws_of",
    "native_speckled_intensity",
    "speckled_intensity_by_binades",
    "tables_for",
    "tables_of",
]
