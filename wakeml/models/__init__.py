"""Networks and the LightningModule that trains them."""

from wakeml.models.alexnet import alexnet_one_channel
from wakeml.models.alexnet_seed import alexnet_seed
from wakeml.models.compact import compact_cnn
from wakeml.models.module import WakeClassifier
from wakeml.models.networks import NETWORKS, build_network

__all__ = [
    "NETWORKS",
    "WakeClassifier",
    "alexnet_one_channel",
    "alexnet_seed",
    "build_network",
    "compact_cnn",
]
