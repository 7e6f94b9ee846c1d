"""The seed's image normalisation, eq. (1)-(2) (docs/physics.md §6 D1)."""

import torch
from torch import Tensor


def log_compress(intensity: Tensor) -> Tensor:
    """L(I) = 1 + ln I if I > 1, else I (seed eq. 2); non-positive I is taken as 0."""
    # ln max(I, 1) + min(max(I, 0), 1): each term is zero where the other branch holds, and
    # IEEE addition is exact with zero, so this is the piecewise form in four passes, not six.
    return torch.log(intensity.clamp_min(1.0)).add_(intensity.clamp(0.0, 1.0))


def normalise_image(intensity: Tensor) -> Tensor:
    """N(I) = L(I) / max L(I) over the last two dims (seed eq. 1); an all-zero image stays 0."""
    compressed = log_compress(intensity)
    peak = compressed.amax(dim=(-2, -1), keepdim=True)
    # L(I) >= 0, so a zero peak means an all-zero image, which the clamped divisor keeps at 0.
    return compressed.div_(peak.clamp_min(torch.finfo(compressed.dtype).tiny))
