"""The networks by name, an injected network, the image size from the data, checkpoints rebuilt."""

import pytest
import torch
from torch import nn

from wakeml.errors import ParameterError
from wakeml.models import NETWORKS, WakeClassifier, build_network
from wakeml.training.evaluation import load_network
from wakeml.training.fit import prepare


@pytest.mark.parametrize(("name", "size"), [("alexnet_seed", 113), ("alexnet", 113), ("compact", 57)])
def test_every_named_network_classifies_simulated_images(name, size):
    model = WakeClassifier(net=name, classes=10, image_size=size).eval()
    with torch.no_grad():
        assert model.logits(torch.rand(2, 1, size, size)).shape == (2, 10)
    assert model.hparams.net == name


def test_the_named_networks_are_the_seed_s_alexnet_torchvision_s_and_compact():
    assert sorted(NETWORKS) == ["alexnet", "alexnet_seed", "compact"]


def test_an_unknown_network_fails_by_its_key():
    with pytest.raises(
        ParameterError, match=r"model\.net = 'resnet' is not one of: alexnet_seed, alexnet, compact"
    ):
        build_network("resnet", 10)


def _layers(model: nn.Module) -> list[tuple]:
    """(kind, key shape numbers) of every layer with a shape, in order."""
    out = []
    for layer in model.modules():
        if isinstance(layer, nn.Conv2d):
            out.append(
                (
                    "conv",
                    layer.out_channels,
                    layer.kernel_size[0],
                    layer.stride[0],
                    layer.padding[0],
                    layer.groups,
                )
            )
        elif isinstance(layer, nn.LocalResponseNorm):
            out.append(("lrn", layer.size, layer.alpha, layer.beta, layer.k))
        elif isinstance(layer, nn.MaxPool2d):
            out.append(("pool", layer.kernel_size, layer.stride))
        elif isinstance(layer, nn.Linear):
            out.append(("fc", layer.out_features))
        elif isinstance(layer, nn.Dropout):
            out.append(("dropout", layer.p))
    return out


def test_the_seed_s_alexnet_has_matlab_s_layer_list_and_parameter_count():
    model = NETWORKS["alexnet_seed"](10, 227)
    assert _layers(model) == [
        ("conv", 96, 11, 4, 0, 1), ("lrn", 5, 1e-4, 0.75, 1.0), ("pool", 3, 2),
        ("conv", 256, 5, 1, 2, 2), ("lrn", 5, 1e-4, 0.75, 1.0), ("pool", 3, 2),
        ("conv", 384, 3, 1, 1, 1), ("conv", 384, 3, 1, 1, 2), ("conv", 256, 3, 1, 1, 2), ("pool", 3, 2),
        ("fc", 4096), ("dropout", 0.5), ("fc", 4096), ("dropout", 0.5), ("fc", 10),
    ]  # fmt: skip
    # MATLAB's alexnet (3 input channels, 1000 classes) has 60,965,224 learnables; this one has
    # one input channel (2 x 11 x 11 x 96 weights fewer) and 10 classes (990 x 4097 fewer).
    count = sum(p.numel() for p in model.parameters())
    assert count == 60_965_224 - 2 * 11 * 11 * 96 - 990 * 4097 == 56_885_962
    assert all(
        float(layer.bias.detach().abs().max()) == 0.0
        for layer in model.modules()
        if hasattr(layer, "bias") and isinstance(layer.bias, torch.Tensor)
    )
    with torch.no_grad():
        assert model.eval()(torch.rand(2, 1, 227, 227)).shape == (2, 10)


def test_the_seed_s_alexnet_takes_smaller_images_and_refuses_too_small_ones():
    small = NETWORKS["alexnet_seed"](10, 113)
    assert small[2].in_features == 256 * 2 * 2  # conv5's pooled 2 x 2 at 113 px (6 x 6 at 227)
    with pytest.raises(ValueError, match="at least 67 px"):
        NETWORKS["alexnet_seed"](10, 63)


def test_an_injected_network_is_used_as_it_is():
    net = nn.Sequential(nn.Flatten(), nn.Linear(16 * 16, 3))
    model = WakeClassifier(net=net, classes=3, image_size=16)
    assert model.net is net and "net" not in model.hparams
    assert model.logits(torch.rand(4, 1, 16, 16)).shape == (4, 3)


def test_the_translation_is_in_pixels_of_the_data():
    model = WakeClassifier(net="compact", translate_px=4.0, rotate_deg=0.0, image_size=57)
    images = torch.zeros(256, 1, 57, 57)
    images[:, :, 28, 28] = 1.0
    moved = model.augment(images).reshape(256, -1).argmax(dim=1)
    shift = torch.stack([moved // 57 - 28, moved % 57 - 28]).abs().max()
    assert 3 <= int(shift) <= 5  # +-4 px of a 57 px image, not 4/227 of it


def test_a_fit_sizes_its_network_to_the_simulated_images():
    _, data, model = prepare(["experiment=stream_cpu", "model=compact"])
    assert model.hparams.image_size == data.sim.output_size == 113
    assert model.hparams.net == "compact"


def test_a_checkpoint_rebuilds_its_named_network(tmp_path):
    model = WakeClassifier(net="compact", classes=4, image_size=32)
    path = tmp_path / "best.ckpt"
    torch.save({"hyper_parameters": dict(model.hparams), "state_dict": model.state_dict()}, path)
    loaded = load_network(str(path), client=None, scratch=tmp_path)
    images = torch.rand(3, 1, 32, 32)
    with torch.no_grad():
        assert torch.equal(loaded.logits(images), model.eval().logits(images))
