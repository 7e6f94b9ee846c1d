"""Networks and the LightningModule that trains them."""

from wakeml.models.alexnet import alexnet_one_channel
from wakeml.models.compact import compact_cnn
from wakeml.models.module import WakeClassifier

__all__ = ["WakeClassifier", "alexnet_one_channel", "compact_cnn"]
