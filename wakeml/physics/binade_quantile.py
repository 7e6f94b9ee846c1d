"""Quantile functions tabulated by the binades of the uniform: Q(u) with no logarithm or exponential.

The speckle's draws map uniforms U on [0, 1) through a law's quantile function Q (docs/physics.md
§5). ``wakeml.physics.speckle.QuantileTable`` interpolates ln Q in s = logit(u), which costs a
logarithm and an exponential a sample. Here Q itself is a cubic on each interval of u, and
the intervals are laid out so that a sample's interval and its place in it are read off the
bits of a float64 number:

- below u = 1/2 they are 2^-``SUB_BITS`` of each binade [2^e, 2^(e+1)) of x = u, and from 1/2 up
  of each binade of x = 1 - u (exact there, by Sterbenz's lemma), so each tail's intervals
  shrink with its distance from 0 or 1, as the logit's do;
- the biased exponent of x and its next ``SUB_BITS`` mantissa bits are then the interval's
  number, counted from x = 2^-53, and the other ``FRACTION_BITS`` mantissa bits, times
  2^-``FRACTION_BITS``, are its place r in [0, 1).

torch's float64 uniforms are multiples of 2^-53, so x is 2^-53 or more, except for u = 0, which
is read as 2^-53 (the logit table likewise reads it at its least node). Both tables pass through
the law's exact values and slopes (``QuantileLaw.log_quantile``). The cubic of an interval of
relative width h = 2^-``SUB_BITS`` errs by about h^4 x^4 |d^4 Q / dx^4| / 384: within 2e-10 of Q
for Gamma shapes from 0.5 and the one-look K laws (tested against scipy's gamma quantiles at
shapes 0.5 to 1000, and the K laws' bisected ones at nu = 1.5 and 10), and 5e-8 at shape 0.1,
whose lower tail rises as u^10.

Layout, ``binade_table``: (4, 2 ``PER_SIDE``) float64, a row per power of r (the logit table's
rows), the u < 1/2 side's intervals and then the other's, each ``BINADES`` binades of x from
2^-53 and one interval more, constant at Q(1/2), that x = 1/2 (u = 1/2) reads.
``quantile_by_binades`` evaluates it with tensor operations; the C kernel of
``wakeml.physics.speckle_native`` evaluates it in the same way.
"""

import functools

import numpy as np
import torch
from torch import Tensor

from wakeml.physics.speckle import QuantileLaw, hermite_cubics

SUB_BITS = 7
"""Mantissa bits that pick an interval within a binade: 128 intervals a binade."""

FRACTION_BITS = 52 - SUB_BITS
"""The mantissa bits below them, r's."""

SMALLEST = 2.0**-53
"""The least x read (torch's least nonzero float64 uniform); anything below reads as it."""

BINADES = 52
"""Binades of x from ``SMALLEST`` up to 1/2."""

PER_SIDE = (BINADES << SUB_BITS) + 1
"""Intervals of each side: those of the binades and the one at x = 1/2."""

_SMALLEST_BITS = int(np.float64(SMALLEST).view(np.int64))
_HALF_BITS = int(np.float64(0.5).view(np.int64))


def interval_starts() -> np.ndarray:
    """x at the start of each binade interval of a side, and 1/2 after the last: (PER_SIDE,)."""
    exponent = np.arange(BINADES << SUB_BITS) >> SUB_BITS
    sub = np.arange(BINADES << SUB_BITS) & ((1 << SUB_BITS) - 1)
    starts = np.ldexp(1.0 + sub / (1 << SUB_BITS), exponent - 53)
    return np.append(starts, 0.5)


def _side(law: QuantileLaw, x: np.ndarray, upper: bool) -> np.ndarray:
    """(4, PER_SIDE) cubics of Q on one side: of x = u (``upper`` False) or x = 1 - u."""
    log_x, log_rest = np.log(x), np.log1p(-x)
    s = log_rest - log_x if upper else log_x - log_rest
    log_q, log_q_density = law.log_quantile(s)
    q = np.exp(log_q)
    # dQ/du = 1 / p(Q) = Q / (Q p(Q)); u = 1 - x on the upper side.
    per_x = np.exp(log_q - log_q_density) * (-1.0 if upper else 1.0)
    width = np.diff(x)
    cubics = hermite_cubics(q, per_x[:-1] * width, per_x[1:] * width)
    last = np.zeros((4, 1))
    last[0, 0] = q[-1]
    return np.concatenate((cubics, last), axis=1)


@functools.cache
def binade_table(law: QuantileLaw) -> Tensor:
    """The binade table of ``law``'s quantile function (layout in the module's docstring), built
    once per law: about a second for a K law's bisections, milliseconds for a gamma."""
    nodes = interval_starts()
    lower = _side(law, nodes, upper=False)
    upper = _side(law, nodes, upper=True)
    return torch.from_numpy(np.ascontiguousarray(np.concatenate((lower, upper), axis=1)))


def quantile_by_binades(table: Tensor, uniform: Tensor) -> Tensor:
    """Q(u) from ``binade_table``'s ``table`` for float64 ``uniform`` in [0, 1), as tensor operations:
    the C kernel's steps, which its self-test and tests compare with it bit for bit, for any input.

    Off [0, 1) it reads a node as the kernel does, comparing bits as unsigned integers: a value
    with its sign bit set (negatives, -0, a negative NaN) or above 1/2 reads its upper side, and
    x = 1 - u is then held at 1/2 or below."""
    u_bits = uniform.view(torch.int64)
    upper = (u_bits >= _HALF_BITS) | (u_bits < 0)
    bits = torch.where(upper, 1.0 - uniform, uniform).view(torch.int64)
    bits = torch.where(bits < 0, _HALF_BITS, bits.clamp(_SMALLEST_BITS, _HALF_BITS))
    index = ((bits - _SMALLEST_BITS) >> FRACTION_BITS) + upper.long() * PER_SIDE
    r = (bits & ((1 << FRACTION_BITS) - 1)).double() * 2.0**-FRACTION_BITS
    c0, c1, c2, c3 = table.to(uniform.device)[:, index]
    return ((c3 * r + c2) * r + c1) * r + c0


__all__ = [
    "BINADES",
    "FRACTION_BITS",
    "PER_SIDE",
    "SMALLEST",
    "SUB_BITS",
    "binade_table",
    "interval_starts",
    "quantile_by_binades",
]
