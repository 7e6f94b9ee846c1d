"""The networks a ``WakeClassifier`` can train, by their ``model.net`` name."""

from collections.abc import Callable

from torch import nn

from wakeml.errors import check_choice
from wakeml.models.alexnet import alexnet_one_channel
from wakeml.models.alexnet_seed import alexnet_seed
from wakeml.models.compact import compact_cnn

NETWORKS: dict[str, Callable[[int, int], nn.Module]] = {
    # The seed's own: MATLAB's AlexNet layer for layer (LRN, grouped convolutions), 57 M parameters at 227 px.
    "alexnet_seed": alexnet_seed,
    # torchvision's AlexNet with one input channel (no LRN, no groups, fewer filters), 57 M parameters.
    "alexnet": lambda classes, image_size: alexnet_one_channel(classes),
    # 0.1 M parameters, for short protocols on a CPU; any image of 16 px or more.
    "compact": lambda classes, image_size: compact_cnn(classes),
}
"""``model.net`` name -> a function of (classes, image side [px]) giving an untrained network."""


def build_network(name: str, classes: int, image_size: int = 227) -> nn.Module:
    """The untrained network ``name`` with ``classes`` logits, taking (B, 1, image_size, image_size) images."""
    check_choice("model.net", name, list(NETWORKS))
    return NETWORKS[name](classes, image_size)
