"""The seed's network, layer for layer: the original AlexNet as MATLAB builds it (seed §2.3).

Krizhevsky et al. (2012)'s AlexNet, as MATLAB's ``alexnet`` layer list has it, differs from
torchvision's: local response normalisation (5 channels, alpha 1e-4, beta 0.75, k 1) after the
first two convolutions, which torchvision leaves out; two groups in convolutions 2, 4 and 5
(the two GPUs of the original); 96 / 256 / 384 / 384 / 256 filters where torchvision has
64 / 192 / 384 / 256 / 256; dropout 0.5 after each hidden fully connected layer; and MATLAB's
default initialisation, Glorot-uniform weights and zero biases. The zero-centring input layer is
``WakeClassifier``'s per-image standardisation (``model.standardize``), since a stream has no
fixed mean image. One input channel and ``classes`` outputs; the first fully connected layer
takes whatever the convolutions leave of an ``image_size`` input (6 x 6 at the seed's 227 px).
"""

from torch import nn


def _features() -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(1, 96, 11, stride=4),  # conv1
        nn.ReLU(inplace=True),
        nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75, k=1.0),  # norm1
        nn.MaxPool2d(3, stride=2),  # pool1
        nn.Conv2d(96, 256, 5, padding=2, groups=2),  # conv2
        nn.ReLU(inplace=True),
        nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75, k=1.0),  # norm2
        nn.MaxPool2d(3, stride=2),  # pool2
        nn.Conv2d(256, 384, 3, padding=1),  # conv3
        nn.ReLU(inplace=True),
        nn.Conv2d(384, 384, 3, padding=1, groups=2),  # conv4
        nn.ReLU(inplace=True),
        nn.Conv2d(384, 256, 3, padding=1, groups=2),  # conv5
        nn.ReLU(inplace=True),
        nn.MaxPool2d(3, stride=2),  # pool5
    )


def feature_side(image_size: int) -> int:
    """Side [cells] of conv5's pooled output for an ``image_size`` input: 6 at 227 px."""
    side = (image_size - 11) // 4 + 1  # conv1
    for _ in range(3):  # pool1, pool2, pool5; the padded convolutions keep the side
        side = (side - 3) // 2 + 1
    return side


def alexnet_seed(classes: int = 10, image_size: int = 227) -> nn.Module:
    """The seed's AlexNet, untrained, for (B, 1, image_size, image_size) images and ``classes`` logits.

    Raises:
        ValueError: an image too small to leave a feature map (under 67 px).
    """
    side = feature_side(image_size)
    if side < 1:
        raise ValueError(f"alexnet_seed needs images of at least 67 px, got {image_size}")
    model = nn.Sequential(
        _features(),
        nn.Flatten(),
        nn.Linear(256 * side * side, 4096),  # fc6
        nn.ReLU(inplace=True),
        nn.Dropout(0.5),  # drop6
        nn.Linear(4096, 4096),  # fc7
        nn.ReLU(inplace=True),
        nn.Dropout(0.5),  # drop7
        nn.Linear(4096, classes),  # fc8
    )
    for layer in model.modules():
        if isinstance(layer, nn.Conv2d | nn.Linear):
            nn.init.xavier_uniform_(layer.weight)  # MATLAB's 'glorot'
            nn.init.zeros_(layer.bias)
    return model


__all__ = ["alexnet_seed", "feature_side"]
