import numpy as np
import pytest
import scipy.ndimage as ndimage
import torch

from wakeml.physics import median
from wakeml.physics.denoise import median_filter, pad_image
from wakeml.physics.median import median_plan, run_median_plan


@pytest.mark.parametrize("size", [1, 3, 5, 7, 9, 11, 15])
def test_median_equals_scipy_at_every_size(size):
    image = torch.rand(2, 29, 34, generator=torch.Generator().manual_seed(size))
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="reflect")
    assert np.array_equal(median_filter(image, size).numpy(), expected)


@pytest.mark.parametrize("size", [3, 5, 7])
def test_median_with_many_ties_equals_scipy(size):
    # Three levels only: most windows hold equal values on both sides of their median.
    image = torch.randint(0, 3, (3, 23, 19), generator=torch.Generator().manual_seed(0)).double()
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="mirror")
    assert np.array_equal(median_filter(image, size, "mirror").numpy(), expected)


def test_median_of_an_image_smaller_than_its_window():
    image = torch.rand(1, 3, 4, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    expected = ndimage.median_filter(image.numpy(), size=(1, 7, 7), mode="wrap")
    assert np.array_equal(median_filter(image, 7, "wrap").numpy(), expected)


def test_median_keeps_leading_dims():
    image = torch.rand(2, 3, 17, 16, generator=torch.Generator().manual_seed(2))
    flat = median_filter(image.reshape(6, 17, 16), 5)
    assert torch.equal(median_filter(image, 5), flat.reshape(2, 3, 17, 16))


def test_shared_column_sorts_need_far_fewer_passes_than_a_network_per_window():
    # A pruned odd-even network over each 5 x 5 window's 25 values makes 157 comparisons,
    # 314 passes; sharing the column sorts and merges between windows leaves under a third.
    assert median_plan(5).operations <= 100
    assert median_plan(3).operations <= 26


def test_plan_frees_every_plane_but_the_result():
    plan = median_plan(7)
    freed = [node for nodes in plan.free_after for node in nodes]
    assert len(freed) == len(set(freed)) == len(plan.steps) - 1
    assert plan.result not in freed
    image = torch.rand(1, 12, 13, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    out = run_median_plan(pad_image(image, 3, "nearest"), plan, 12, 13)
    assert np.array_equal(out.numpy(), ndimage.median_filter(image.numpy(), size=(1, 7, 7), mode="nearest"))


@pytest.mark.parametrize("size", [3, 5, 7])
def test_median_in_strips_of_rows_equals_scipy(monkeypatch, size):
    monkeypatch.setattr(median, "STRIP_PLANE_BYTES", 1)  # strips of the least height, 16 rows
    image = torch.rand(2, 45, 31, generator=torch.Generator().manual_seed(size), dtype=torch.float64)
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="reflect")
    assert np.array_equal(median_filter(image, size).numpy(), expected)


def test_a_seed_sized_image_is_filtered_in_strips_that_equal_scipy():
    image = torch.rand(1, 291, 291, generator=torch.Generator().manual_seed(9))
    padded_row_bytes = (291 + 4) * 4
    assert median.STRIP_PLANE_BYTES // padded_row_bytes < 291  # several strips
    expected = ndimage.median_filter(image.numpy(), size=(1, 5, 5), mode="reflect")
    assert np.array_equal(median_filter(image, 5).numpy(), expected)
