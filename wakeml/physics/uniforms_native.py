"""Float64 uniforms from a torch CPU generator, drawn by the C kernel ``wakeml/native/uniforms.c``:
torch's own numbers, bit for bit.

The speckle's and the thermal noise's draws (``wakeml.physics.speckle.draw_uniforms``) take
planes of float64 uniforms from each scene's own generators, and torch's CPU generator makes
them one Mersenne Twister word at a time, two words a double: on ``fast``'s 294² noise grid its
two planes took 1.05 ms of a scene's 9–10 on one thread of an AMD EPYC of x86 family 26 (a busy
hour), against 0.09 ms by the kernel, side by side. The kernel reads the generator's state
(``torch.Generator.get_state``), makes the words as torch does, tempering whole runs of them
between the state's twists in vector loops, turns each pair into its double as torch does, and
sets the state it leaves (``set_state``), so whatever draws next, torch or the kernel, continues
the same stream. The layers are therefore the same, bit for bit, with the kernel or without it.

Once loaded, the kernel is checked against torch's own draws, values and the state after, over
several seeds and counts across the state's twists; where it fails (a torch whose state it does
not read, a processor of the other byte order), one warning and torch draws. A generator must
not be drawn from by another thread during a call, which the simulator's per-scene generators
never are.
"""

import ctypes
import functools
from collections.abc import Callable

import torch
from torch import Tensor

from wakeml import native

_DONE = 0

STATE_BYTES = 5056
"""The size of a torch CPU generator's state, the layout the kernel reads (the seed, the
Mersenne Twister's place and its 624 words, then torch's cached normal samples)."""


@functools.cache
def _kernels() -> dict[torch.dtype, Callable[..., int]] | None:
    pointer, count = ctypes.c_void_p, ctypes.c_int64
    signatures = {torch.float64: ("wakeml_uniforms_f64", [pointer, pointer, count])}
    return native.checked_functions("uniforms", signatures, _self_test, "the uniforms' C kernel")


def _self_test(kernels: dict[torch.dtype, Callable[..., int]]) -> str | None:
    """What the built kernel draws otherwise than torch, values or the state it leaves, if anything."""
    kernel = kernels[torch.float64]
    for seed in (0, 7, 2**64 - 1):
        ours, torchs = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        # Across the state's twists (312 doubles use its 624 words), and on after them.
        for count in (1, 311, 312, 313, 624, 1250, 5):
            expected = torch.empty(count, dtype=torch.float64).uniform_(0.0, 1.0, generator=torchs)
            out = torch.empty(count, dtype=torch.float64)
            if _draw(kernel, out, ours) != _DONE or not torch.equal(out, expected):
                return "draws other numbers than torch"
            if not torch.equal(ours.get_state(), torchs.get_state()):
                return "leaves the generator elsewhere than torch does"
    return None


def _draw(kernel: Callable[..., int], out: Tensor, generator: torch.Generator) -> int:
    state = generator.get_state()
    status = kernel(state.data_ptr(), out.data_ptr(), out.numel())
    if status == _DONE:
        generator.set_state(state)
    return status


@functools.cache
def _state_fits() -> bool:
    return torch.Generator().get_state().numel() == STATE_BYTES


@torch.compiler.assume_constant_result
def kernel_available() -> bool:
    """Whether the C kernel is built, checked and loaded in this process (on the first call), for a
    torch whose generator state it reads."""
    return _state_fits() and _kernels() is not None


def applies(out: Tensor, generator: torch.Generator) -> bool:
    """Whether the kernel can fill ``out`` from ``generator``: a contiguous float64 CPU tensor that
    needs no gradient, a CPU generator, and the kernel built."""
    return (
        generator.device.type == "cpu"
        and out.device.type == "cpu"
        and out.dtype == torch.float64
        and out.layout == torch.strided
        and out.is_contiguous()
        and not out.requires_grad
        and kernel_available()
    )


def uniform_(out: Tensor, generator: torch.Generator) -> Tensor:
    """Fill ``out`` as ``out.uniform_(0, 1, generator=generator)`` does, in the same order, and move
    ``generator`` on as it would; by the kernel where it ``applies``, else by torch.

    Returns:
        ``out``.

    Raises:
        ValueError: the kernel found the generator's state outside its range (status 3).
    """
    if not applies(out, generator) or out.numel() == 0:
        return out.uniform_(0.0, 1.0, generator=generator)
    kernels = _kernels()
    assert kernels is not None  # applies() built them
    status = _draw(kernels[torch.float64], out, generator)
    if status != _DONE:
        raise ValueError(f"the uniforms' C kernel could not read the generator's state (status {status})")
    return out


__all__ = ["STATE_BYTES", "applies", "kernel_available", "uniform_"]
