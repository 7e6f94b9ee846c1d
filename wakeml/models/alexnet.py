"""The seed's network: torchvision's AlexNet with one input channel and 10 classes (seed §2.3)."""

import torch


def alexnet_one_channel(classes: int = 10) -> torch.nn.Module:
    """AlexNet, untrained, taking (B, 1, 227, 227) images and giving ``classes`` logits."""
    import torchvision

    model = torchvision.models.alexnet(weights=None, num_classes=classes)
    first = model.features[0]
    model.features[0] = torch.nn.Conv2d(1, first.out_channels, first.kernel_size, first.stride, first.padding)
    return model
