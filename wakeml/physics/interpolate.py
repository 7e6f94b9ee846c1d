"""Linear interpolation on uniform 1-D tables, batched.

Smooth functions that are costly per pixel (complex scattering coefficients,
the short-wave spectrum at Bragg scales) are tabulated once per scene on a
fine uniform grid and read back by linear interpolation.
"""

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass(frozen=True)
class UniformTable:
    """Values of a function at x0, x0 + dx, ..., sampled along the last dim of ``values``.

    Attributes:
        x0: first abscissa.
        dx: spacing of the abscissae.
        values: (..., n) samples; leading dims broadcast against the query's leading dims.
    """

    x0: float
    dx: float
    values: Tensor

    @classmethod
    def sample(
        cls, fn: Callable[[Tensor], Tensor], low: float, high: float, n: int, like: Tensor
    ) -> "UniformTable":
        """Tabulate ``fn`` at n points spanning [low, high], in the dtype and device of ``like``."""
        x = torch.linspace(low, high, n, dtype=like.dtype, device=like.device)
        return cls(low, (high - low) / (n - 1), fn(x))

    def columns(self, x: Tensor) -> tuple[Tensor, ...]:
        """Interpolate every row of a (m, n) table at ``x``, sharing the index work."""
        n = self.values.shape[-1]
        position = ((x - self.x0) / self.dx).clamp(0.0, n - 1.0)
        lower = position.floor().clamp_max(n - 2.0)
        frac = position - lower
        index = lower.to(torch.int64)
        return tuple(torch.lerp(row.take(index), row.take(index + 1), frac) for row in self.values)

    def __call__(self, x: Tensor) -> Tensor:
        """Linear interpolation at ``x``, clamped to the table's range.

        With 1-D or (1, n) ``values``, ``x`` may have any shape; with (B, n)
        values, ``x`` is (B, ...) and row b is read from table b.
        """
        n = self.values.shape[-1]
        position = ((x - self.x0) / self.dx).clamp(0.0, n - 1.0)
        lower = position.floor().clamp_max(n - 2.0)
        frac = position - lower
        index = lower.to(torch.int64)
        if self.values.dim() == 1 or self.values.shape[0] == 1:
            table = self.values.reshape(-1)
            left, right = table.take(index), table.take(index + 1)
        else:
            flat = index.reshape(index.shape[0], -1)
            left = self.values.gather(-1, flat).reshape(x.shape)
            right = self.values.gather(-1, flat + 1).reshape(x.shape)
        return torch.lerp(left, right, frac)
