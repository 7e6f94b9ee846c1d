"""A boxcar speckle filter: the mean over a size x size window (the minimal wakeml plugin)."""

from dataclasses import dataclass

import torch.nn.functional as F
from torch import Tensor

from wakeml.errors import check_range


@dataclass(frozen=True)
class Boxcar:
    """Mean over a ``size`` x ``size`` window, edges replicated.

    Attributes:
        size: window side in pixels, odd, 1-31.
    """

    size: int = 5

    def __post_init__(self) -> None:
        # Bad parameters fail like wakeml's own: naming the key, the value and the range.
        check_range("sim.components.boxcar.size", self.size, 1, 31, "px")
        if self.size % 2 == 0:
            raise ValueError(f"sim.components.boxcar.size = {self.size} is not odd")

    def __call__(self, noisy: Tensor, noise: object) -> Tensor:
        """Filter a (B, H, W) intensity; ``noise`` (the speckle's statistics) is not needed here."""
        r = self.size // 2
        padded = F.pad(noisy[:, None], (r, r, r, r), mode="replicate")
        return F.avg_pool2d(padded, self.size, stride=1)[:, 0]
