import math

import torch

from wakeml.physics.normalize import log_compress, normalise_image


def test_equation_two():
    intensity = torch.tensor([0.0, 0.5, 1.0, math.e, math.e**2], dtype=torch.float64)
    assert torch.allclose(
        log_compress(intensity), torch.tensor([0.0, 0.5, 1.0, 2.0, 3.0], dtype=torch.float64)
    )


def test_equation_one_divides_by_the_image_maximum():
    image = torch.tensor([[[0.5, 2.0], [math.e**2, 0.25]]], dtype=torch.float64)
    out = normalise_image(image)
    assert float(out.max()) == 1.0
    assert torch.allclose(out, log_compress(image) / 3.0)


def test_non_positive_intensities_are_guarded():
    image = torch.tensor([[[-1.0, 0.0], [0.5, 2.0]]])
    out = normalise_image(image)
    assert torch.isfinite(out).all() and float(out.min()) == 0.0
    assert torch.equal(normalise_image(torch.zeros(1, 3, 3)), torch.zeros(1, 3, 3))
    assert torch.isfinite(normalise_image(torch.full((1, 2, 2), -5.0))).all()


def test_log_compression_equals_the_piecewise_form_bit_for_bit():
    g = torch.Generator().manual_seed(0)
    intensity = torch.cat(
        (torch.rand(4000, generator=g) * 3.0 - 0.5, torch.tensor([0.0, 1.0, 1.0 + 1e-7, 1.0 - 1e-7, 1e30]))
    )
    clamped = intensity.clamp_min(0.0)
    piecewise = torch.where(clamped > 1.0, 1.0 + torch.log(clamped.clamp_min(1.0)), clamped)
    assert torch.equal(log_compress(intensity), piecewise)
