"""Output checks on components from other packages, at every call (docs/design.md §3.3).

wakeml's own components are trusted; a third-party one is wrapped so that a wrong
shape, dtype, a NaN or a negative value is an error naming the plugin where it
happens, not a broken image three stages later.
"""

from typing import Any

import torch
from torch import Tensor


class PluginError(RuntimeError):
    """A plugin could not be loaded, or returned something wrong."""


def check_tensor(label: str, what: str, out: Any, shape: torch.Size, dtype: torch.dtype) -> Tensor:
    """``out`` if it is a finite tensor of ``shape`` and ``dtype``.

    Args:
        label: how the error names the plugin.
        what: what ``out`` should have been, for the error.
        out: the plugin's return value.
        shape, dtype: what it must have.

    Raises:
        PluginError: it is not.
    """
    if not isinstance(out, Tensor):
        raise PluginError(f"{label} returned {type(out).__name__} for {what}, not a torch.Tensor")
    if out.shape != shape:
        raise PluginError(f"{label} returned shape {tuple(out.shape)} for {what}, expected {tuple(shape)}")
    if out.dtype != dtype:
        raise PluginError(f"{label} returned dtype {out.dtype} for {what}, expected {dtype}")
    if not torch.isfinite(out).all():
        raise PluginError(f"{label} returned NaN or Inf for {what}")
    return out


def _check_non_negative(label: str, out: Tensor, what: str) -> Tensor:
    if (out < 0).any():
        raise PluginError(f"{label} returned negative {what}")
    return out


class Checked:
    """A component whose calls are checked; its other attributes are the component's.

    Args:
        component: the plugin's component.
        label: how errors name it: ``denoiser 'bm3d' (wakeml-bm3d 0.1.0)``.
    """

    def __init__(self, component: Any, label: str):
        self.component = component
        self.label = label

    def __getattr__(self, name: str) -> Any:
        return getattr(self.component, name)

    def __repr__(self) -> str:
        return f"checked {self.label}: {self.component!r}"


def is_own(component: Any) -> bool:
    """Whether ``component`` is one of wakeml's own, not a third-party one behind its checks
    (``Checked``, whose class is wakeml's too): only its own are known to be plain tensor
    code that ``torch.compile`` may fuse and threads may share."""
    return not isinstance(component, Checked) and type(component).__module__.split(".")[0] == "wakeml"


class CheckedImageModel(Checked):
    """Speckle models and denoisers: (B, H, W) intensity in, the same shape, dtype, finite and >= 0 out."""

    def __call__(self, image: Tensor, *args: Any) -> Tensor:
        out = self.component(image, *args)
        out = check_tensor(self.label, "a (B, H, W) intensity", out, image.shape, image.dtype)
        return _check_non_negative(self.label, out, "intensities")


class CheckedSpectralModel(Checked):
    """Spectra and spreading functions: finite, non-negative, broadcast over the inputs."""

    def __call__(self, first: Tensor, *args: Any) -> Tensor:
        out = self.component(first, *args)
        shape = torch.broadcast_shapes(*(a.shape for a in (first, *args) if isinstance(a, Tensor)))
        out = check_tensor(self.label, "its values", out, shape, first.dtype)
        return _check_non_negative(self.label, out, "values")


CHECKS: dict[str, type[Checked]] = {
    "speckle": CheckedImageModel,
    "denoiser": CheckedImageModel,
    "spectrum": CheckedSpectralModel,
    "spreading": CheckedSpectralModel,
}
"""Component kind -> the wrapper that checks its outputs."""
