"""Standard normals keyed by (seed, wavenumber index): the same sea on every grid.

A random generator that fills an n x n array gives a different value to the same
wavenumber on grids of different size, so two fidelity presets would draw two
different seas from one seed. Here each Fourier bin's normal is a hash of the seed,
its channel and its signed integer wavenumber indices (SplitMix64, then Box-Muller),
so every grid over the same scene size shares the draws of the bins it has in common,
and a coarse preset can be compared with the reference pixel by pixel.
"""

import math

import torch
from torch import Tensor

_GOLDEN = -7046029254386353131  # 0x9E3779B97F4A7C15 as a signed 64-bit integer
_MIX1 = -4658895280553007687  # 0xBF58476D1CE4E5B9
_MIX2 = -7723592293110705685  # 0x94D049BB133111EB


def _shift_right(x: Tensor, bits: int) -> Tensor:
    """Logical right shift of int64 (torch shifts signed integers arithmetically)."""
    return (x >> bits) & ((1 << (64 - bits)) - 1)


def splitmix64(x: Tensor) -> Tensor:
    """The SplitMix64 finaliser over int64 (wrapping arithmetic), a bijection of 64-bit words."""
    x = x + _GOLDEN
    x = (x ^ _shift_right(x, 30)) * _MIX1
    x = (x ^ _shift_right(x, 27)) * _MIX2
    return x ^ _shift_right(x, 31)


def _fold(seed: int) -> int:
    """A Python int seed in [0, 2**63) as a signed 64-bit word."""
    seed &= (1 << 64) - 1
    return seed - (1 << 64) if seed >= 1 << 63 else seed


def _keys(channels: int, n: int, device: torch.device | str) -> Tensor:
    """(channels, n, n) int64 keys: channel and signed wavenumber indices, 21 bits each."""
    cache_key = (channels, n, str(device))
    if cache_key not in _KEY_CACHE:
        index = torch.fft.fftfreq(n, d=1.0 / n, device=device).round().to(torch.int64) & 0x1FFFFF
        ky, kx = torch.meshgrid(index, index, indexing="ij")
        channel = torch.arange(channels, device=device, dtype=torch.int64).reshape(-1, 1, 1)
        _KEY_CACHE[cache_key] = (channel << 42) | (ky << 21) | kx
    return _KEY_CACHE[cache_key]


_KEY_CACHE: dict[tuple[int, int, str], Tensor] = {}


def wavenumber_normals(seed: int, channels: int, n: int, device: torch.device | str = "cpu") -> Tensor:
    """(channels, n, n) standard normals, float32, in FFT order, keyed by signed wavenumber index.

    Args:
        seed: the scene's seed (any non-negative integer below 2**64).
        channels: independent draws per bin (2 for the real and imaginary parts).
        n: grid size; bin (i, j) has wavenumber indices fftfreq(n) * n.
        device: where to build them.
    """
    base = splitmix64(torch.tensor(_fold(seed), dtype=torch.int64, device=device))
    words = splitmix64(_keys(channels, n, device) ^ base)
    # Two 24-bit uniforms in (0, 1) from one word, then Box-Muller.
    scale = 2.0**-24
    u1 = ((words & 0xFFFFFF).to(torch.float32) + 0.5) * scale
    u2 = ((_shift_right(words, 40)).to(torch.float32) + 0.5) * scale
    return torch.sqrt(-2.0 * torch.log(u1)) * torch.cos((2.0 * math.pi) * u2)
