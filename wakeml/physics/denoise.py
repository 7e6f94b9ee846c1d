"""Speckle filters on (B, H, W) intensity images (docs/physics.md §6-7).

Border modes use scipy.ndimage's names: ``reflect`` repeats the edge pixel
(d c b a | a b c d), ``mirror`` does not (d c b | a b c d), ``nearest``
replicates it, ``wrap`` is periodic and ``constant`` pads with zeros. The
classes are the built-in ``sim.denoiser`` components (``wakeml.plugins.contracts.Denoiser``).
"""

from dataclasses import dataclass
from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor

from wakeml.errors import ParameterError, check_choice, check_range
from wakeml.physics import median_native
from wakeml.physics.median import median_of_padded, window_radius
from wakeml.plugins.contracts import NoiseStatistics
from wakeml.settings import flag

BorderMode = Literal["reflect", "mirror", "nearest", "wrap", "constant"]


def _border_index(n: int, radius: int, mode: BorderMode, device: torch.device) -> Tensor:
    i = torch.arange(-radius, n + radius, device=device)
    if mode == "reflect":
        period = 2 * n
        i = i.remainder(period)
        return torch.where(i < n, i, period - 1 - i)
    if mode == "mirror" and n > 1:
        period = 2 * n - 2
        i = i.remainder(period)
        return torch.where(i < n, i, period - i)
    if mode in ("nearest", "mirror"):  # mirror of a single row is that row
        return i.clamp(0, n - 1)
    if mode == "wrap":
        return i.remainder(n)
    raise ValueError(f"border mode {mode!r} is not one of reflect, mirror, nearest, wrap, constant")


def pad_image(image: Tensor, radius: int, mode: BorderMode) -> Tensor:
    """Pad the last two dims of ``image`` by ``radius`` with a scipy.ndimage border mode."""
    if mode == "constant" or radius == 0:
        return F.pad(image, (radius, radius, radius, radius))
    height, width = image.shape[-2:]
    # One copy of the image into the middle and small gathers for the borders, where gathering
    # every row and then every column made two passes over the whole image.
    padded = image.new_empty((*image.shape[:-2], height + 2 * radius, width + 2 * radius))
    middle = padded[..., radius : radius + height, :]
    middle[..., radius : radius + width] = image
    rows = _border_index(height, radius, mode, image.device)
    padded[..., :radius, radius : radius + width] = image.index_select(-2, rows[:radius])
    padded[..., radius + height :, radius : radius + width] = image.index_select(-2, rows[radius + height :])
    cols = _border_index(width, radius, mode, image.device) + radius  # columns of ``padded``
    padded[..., :radius] = padded.index_select(-1, cols[:radius])
    padded[..., radius + width :] = padded.index_select(-1, cols[radius + width :])
    return padded


def median_filter(image: Tensor, size: int = 5, mode: BorderMode = "reflect", native: bool = True) -> Tensor:
    """size x size median (D0); equals ``scipy.ndimage.median_filter(size=size, mode=mode)``.

    Runs a network of elementwise minima and maxima whose column sorts and
    merges are shared by neighbouring windows (``wakeml.physics.median``): in C, a block
    of rows at a time, on float32 and float64 CPU images where the C kernel could be built
    (``wakeml.physics.median_native``), else as tensor operations; both give the same values.
    ``native=False`` runs the tensor operations everywhere.
    """
    radius = window_radius(size)
    height, width = image.shape[-2:]
    padded = pad_image(image, radius, mode)
    if native and median_native.applies(padded):
        return median_native.native_median(padded, size, height, width)
    return median_of_padded(padded, size, height, width)


def local_mean_and_variance(image: Tensor, size: int, mode: BorderMode = "reflect") -> tuple[Tensor, Tensor]:
    """Mean and (population) variance over the size x size window around each pixel."""
    radius = window_radius(size)
    stacked = torch.stack((image, image * image), dim=-3)
    padded = pad_image(stacked, radius, mode)
    lead = padded.shape[:-3]
    pooled = F.avg_pool2d(padded.reshape(-1, 2, *padded.shape[-2:]), size, stride=1)
    pooled = pooled.reshape(*lead, 2, *image.shape[-2:])
    mean, mean_sq = pooled[..., 0, :, :], pooled[..., 1, :, :]
    return mean, (mean_sq - mean * mean).clamp_min(0.0)


def lee_filter(image: Tensor, noise_cv2: float, size: int = 7, mode: BorderMode = "reflect") -> Tensor:
    """Lee (1980) MMSE filter for multiplicative noise (D2).

    R = m + W (I - m), W = var_x / (var_x + m^2 C_u^2),
    var_x = (S^2 - m^2 C_u^2) / (1 + C_u^2) clipped >= 0, C_u^2 = ``noise_cv2``.
    """
    mean, variance = local_mean_and_variance(image, size, mode)
    noise_var = mean * mean * noise_cv2
    signal_var = ((variance - noise_var) / (1.0 + noise_cv2)).clamp_min(0.0)
    denominator = signal_var + noise_var
    weight = torch.where(denominator > 0, signal_var / denominator.clamp_min(1e-30), torch.zeros_like(mean))
    return mean + weight * (image - mean)


def frost_filter(image: Tensor, size: int = 7, damping: float = 2.0, mode: BorderMode = "reflect") -> Tensor:
    """Frost (1982) adaptive filter (D5): R = sum m_j I_j / sum m_j, m_j = exp(-K C_i^2 |t_j|).

    C_i = S / m is the local coefficient of variation and |t_j| the distance
    to the centre [pixels]; strong local variation (an edge) shrinks the kernel.
    """
    radius = window_radius(size)
    mean, variance = local_mean_and_variance(image, size, mode)
    cv2 = variance / (mean * mean).clamp_min(1e-30)
    offsets = torch.arange(-radius, radius + 1, device=image.device, dtype=image.dtype)
    distance = torch.sqrt(offsets[:, None] ** 2 + offsets[None, :] ** 2).reshape(-1)
    windows = pad_image(image, radius, mode).unfold(-2, size, 1).unfold(-2, size, 1)
    windows = windows.reshape(*image.shape, size * size)
    weights = torch.exp(-damping * cv2[..., None] * distance)
    return (weights * windows).sum(-1) / weights.sum(-1)


def _check_window(size: int, border: str) -> None:
    check_range("size", size, 1, 31, "px")
    if int(size) != size or size % 2 == 0:
        raise ParameterError(f"size = {size!r} is not an odd number of pixels")
    check_choice("border", border, ["reflect", "mirror", "nearest", "wrap", "constant"])


@dataclass(frozen=True)
class Median:
    """The seed's 5 x 5 median filter (D0).

    Attributes:
        size: the window's side [pixels], odd.
        border: how the image is extended past its edges (scipy's mode names).
        native: run the C kernel where it could be built (``wakeml.native``); False runs
            tensor operations everywhere. Both give the same values.
    """

    size: int = 5
    border: BorderMode = "reflect"
    native: bool = True

    def __post_init__(self) -> None:
        _check_window(self.size, self.border)
        flag("native", self.native)

    def __call__(self, noisy: Tensor, noise: NoiseStatistics) -> Tensor:
        return median_filter(noisy, self.size, self.border, self.native)


@dataclass(frozen=True)
class Lee:
    """Lee MMSE filter (D2) with the noise level taken from the speckle model."""

    size: int = 7
    border: BorderMode = "reflect"

    def __post_init__(self) -> None:
        _check_window(self.size, self.border)

    def __call__(self, noisy: Tensor, noise: NoiseStatistics) -> Tensor:
        return lee_filter(noisy, noise.cv2, self.size, self.border)


@dataclass(frozen=True)
class Frost:
    """Frost adaptive filter (D5)."""

    size: int = 7
    damping: float = 2.0
    border: BorderMode = "reflect"

    def __post_init__(self) -> None:
        _check_window(self.size, self.border)
        check_range("damping", self.damping, 0.0, 100.0)

    def __call__(self, noisy: Tensor, noise: NoiseStatistics) -> Tensor:
        return frost_filter(noisy, self.size, self.damping, self.border)


__all__ = ["Frost", "Lee", "Median", "frost_filter", "lee_filter", "median_filter", "pad_image"]
