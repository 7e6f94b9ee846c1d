"""Image preparation shared by the networks."""

import torch


def standardize_images(images: torch.Tensor) -> torch.Tensor:
    """Each (H, W) image to zero mean and unit variance (per image: a stream has no mean image)."""
    mean = images.mean(dim=(-2, -1), keepdim=True)
    spread = images.std(dim=(-2, -1), keepdim=True)
    return (images - mean) / spread.clamp_min(1e-6)
