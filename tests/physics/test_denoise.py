import numpy as np
import pytest
import scipy.ndimage as ndimage
import torch

from wakeml.errors import ParameterError
from wakeml.physics import denoise
from wakeml.physics.speckle import GammaSpeckle


@pytest.mark.parametrize("mode", ["reflect", "mirror", "nearest", "wrap", "constant"])
@pytest.mark.parametrize("size", [3, 5, 7])
def test_median_equals_scipy(mode, size):
    image = torch.rand(2, 41, 37, generator=torch.Generator().manual_seed(size), dtype=torch.float64)
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode=mode)
    assert np.array_equal(denoise.median_filter(image, size, mode).numpy(), expected)


def test_median_rejects_even_sizes():
    with pytest.raises(ValueError, match="odd"):
        denoise.median_filter(torch.zeros(1, 8, 8), 4)


def test_median_native_setting_is_a_flag():
    with pytest.raises(ParameterError, match=r"native = 'yes' is not one of: true, false"):
        denoise.Median(native="yes")


def _step_image(looks: float = 1.0):
    clean = torch.ones(1, 96, 96, dtype=torch.float64)
    clean[..., 48:] = 4.0
    noisy = GammaSpeckle(looks)(clean, [torch.Generator().manual_seed(5)])
    return clean, noisy


@pytest.mark.parametrize(
    "denoiser", [denoise.Lee(), denoise.Frost(), denoise.Median()], ids=["lee", "frost", "median"]
)
def test_filters_reduce_speckle_on_flat_areas_and_keep_an_edge(denoiser):
    _clean, noisy = _step_image()
    out = denoiser(noisy, GammaSpeckle(1.0).statistics)
    flat = (slice(None), slice(8, 88), slice(4, 40))
    assert float(out[flat].var()) < 0.5 * float(noisy[flat].var())
    # The edge stays where it was: the jump between columns 46 and 50 keeps most of its height.
    left = float(out[..., 10:86, 44:46].mean())
    right = float(out[..., 10:86, 50:52].mean())
    assert right / left > 2.5


def test_lee_leaves_a_noise_free_image_alone_on_strong_texture():
    image = torch.rand(1, 32, 32, dtype=torch.float64) * 10 + 0.1
    out = denoise.lee_filter(image, noise_cv2=1e-12, size=5)
    assert torch.allclose(out, image, rtol=1e-6)


def test_padding_modes_match_numpy_names():
    row = torch.arange(4.0).expand(4, 4)[None]
    assert denoise.pad_image(row, 2, "reflect")[0, 2].tolist() == [1, 0, 0, 1, 2, 3, 3, 2]
    assert denoise.pad_image(row, 2, "mirror")[0, 2].tolist() == [2, 1, 0, 1, 2, 3, 2, 1]
    assert denoise.pad_image(row, 2, "wrap")[0, 2].tolist() == [2, 3, 0, 1, 2, 3, 0, 1]
