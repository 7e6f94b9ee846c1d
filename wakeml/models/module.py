"""``WakeClassifier``: a network (AlexNet by default) trained from scratch with SGD with momentum (seed §2.3)."""

from typing import Any

import kornia.augmentation as K
import lightning as L
import torch
import torchmetrics
from torch import Tensor, nn

from wakeml.models.networks import build_network
from wakeml.models.preprocess import standardize_images


class WakeClassifier(L.LightningModule):
    """Vessel classifier over SAR wake images.

    Args:
        net: the network: a ``model.net`` name (``alexnet_seed``, ``alexnet``, ``compact``; see
            ``wakeml.models.networks.NETWORKS``), or a module taking (B, 1, H, W) images and giving
            (B, classes) logits. A checkpoint rebuilds a named network from its hyperparameters; one
            of a module given here loads only into a WakeClassifier given the same module.
        learning_rate: initial learning rate of SGD.
        momentum: SGD momentum.
        weight_decay: L2 regularisation.
        classes: number of vessel classes.
        translate_px: random translation of training images, +- pixels (seed: 4).
        rotate_deg: random rotation of training images, +- degrees (seed: 5).
        test_variants: names of the test loaders, in order, for ``test/acc/<variant>``.
        trained_variant: the variant the network trains on; its test accuracy is also logged
            as ``test/acc``, the one metric every run has to be sorted by.
        image_size: side of the input images [px] (the simulator's ``sim.output_size``), which
            turns ``translate_px`` into the fraction the augmentation takes.
        standardize: scale each image to zero mean and unit variance before the network.
            This stands in for the zero-centring input layer of the seed's MATLAB AlexNet;
            per image, since a stream has no fixed mean image. Without it the low-contrast
            images (mean ~0.26, std ~0.13) train markedly slower.
    """

    def __init__(
        self,
        net: str | nn.Module = "alexnet",
        learning_rate: float = 2.5684e-3,
        momentum: float = 0.93352,
        weight_decay: float = 7.8834e-5,
        classes: int = 10,
        translate_px: float = 4.0,
        rotate_deg: float = 5.0,
        test_variants: tuple[str, ...] = ("denoised",),
        trained_variant: str | None = None,
        standardize: bool = True,
        image_size: int = 227,
    ):
        super().__init__()
        if isinstance(net, nn.Module):
            self.save_hyperparameters(ignore=["net"])
            self.net = net
        else:
            self.save_hyperparameters()
            self.net = build_network(net, classes, image_size)
        # The seed's augmentation, on the device after transfer, training batches only.
        shift = translate_px / image_size
        self.augment = K.RandomAffine(degrees=rotate_deg, translate=(shift, shift), p=1.0)
        self.train_acc = torchmetrics.classification.MulticlassAccuracy(classes, average="micro")
        self.val_acc = torchmetrics.classification.MulticlassAccuracy(classes, average="micro")
        self.test_acc = torch.nn.ModuleList(
            torchmetrics.classification.MulticlassAccuracy(classes, average="micro") for _ in test_variants
        )
        self.confusion = torch.nn.ModuleList(
            torchmetrics.classification.MulticlassConfusionMatrix(classes) for _ in test_variants
        )

    def forward(self, images: Tensor) -> Tensor:
        if self.hparams.standardize:
            images = standardize_images(images)
        return self.net(images)

    def on_after_batch_transfer(self, batch: Any, dataloader_idx: int) -> Any:
        if self.trainer is not None and self.trainer.training:
            images, labels = batch
            return self.augment(images), labels
        return batch

    def training_step(self, batch: tuple[Tensor, Tensor], batch_idx: int) -> Tensor:
        images, labels = batch
        logits = self(images)
        loss = torch.nn.functional.cross_entropy(logits, labels)
        self.train_acc(logits, labels)
        self.log("train/loss", loss, prog_bar=True)
        self.log("train/acc", self.train_acc, prog_bar=True)
        return loss

    def validation_step(self, batch: tuple[Tensor, Tensor], batch_idx: int) -> None:
        images, labels = batch
        logits = self(images)
        self.val_acc(logits, labels)
        self.log("val/loss", torch.nn.functional.cross_entropy(logits, labels), prog_bar=True, sync_dist=True)
        self.log("val/acc", self.val_acc, prog_bar=True)

    def test_step(self, batch: tuple[Tensor, Tensor], batch_idx: int, dataloader_idx: int = 0) -> None:
        images, labels = batch
        logits = self(images)
        variant = self.hparams.test_variants[dataloader_idx]
        self.test_acc[dataloader_idx](logits, labels)
        self.confusion[dataloader_idx].update(logits, labels)
        self.log(f"test/acc/{variant}", self.test_acc[dataloader_idx], add_dataloader_idx=False)
        if variant == self.hparams.trained_variant:
            # The metric runs are sorted by (docs/design.md §3.8): the test accuracy on the
            # variant the network was trained on.
            self.log("test/acc", self.test_acc[dataloader_idx], add_dataloader_idx=False)

    def configure_optimizers(self) -> torch.optim.Optimizer:
        return torch.optim.SGD(
            self.parameters(),
            lr=self.hparams.learning_rate,
            momentum=self.hparams.momentum,
            weight_decay=self.hparams.weight_decay,
        )
