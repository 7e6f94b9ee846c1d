import numpy as np
import pytest
import scipy.ndimage as ndimage
import torch

from wakeml.physics import median
from wakeml.physics.denoise import median_filter, pad_image
from wakeml.physics.median import median_plan, run_median_plan


@pytest.mark.parametrize("native", [True, False], ids=["c-kernel", "tensors"])
@pytest.mark.parametrize("size", [1, 3, 5, 7, 9, 11, 15])
def test_median_equals_scipy_at_every_size(size, native):
    image = torch.rand(2, 29, 34, generator=torch.Generator().manual_seed(size))
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="reflect")
    assert np.array_equal(median_filter(image, size, native=native).numpy(), expected)


@pytest.mark.parametrize("native", [True, False], ids=["c-kernel", "tensors"])
@pytest.mark.parametrize("size", [3, 5, 7])
def test_median_with_many_ties_equals_scipy(size, native):
    # Three levels only: most windows hold equal values on both sides of their median.
    image = torch.randint(0, 3, (3, 23, 19), generator=torch.Generator().manual_seed(0)).double()
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="mirror")
    assert np.array_equal(median_filter(image, size, "mirror", native).numpy(), expected)


def test_median_of_an_image_smaller_than_its_window():
    image = torch.rand(1, 3, 4, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    expected = ndimage.median_filter(image.numpy(), size=(1, 7, 7), mode="wrap")
    assert np.array_equal(median_filter(image, 7, "wrap").numpy(), expected)


def test_median_keeps_leading_dims():
    image = torch.rand(2, 3, 17, 16, generator=torch.Generator().manual_seed(2))
    flat = median_filter(image.reshape(6, 17, 16), 5)
    assert torch.equal(median_filter(image, 5), flat.reshape(2, 3, 17, 16))


def test_shared_column_sorts_need_far_fewer_passes_than_a_network_per_window():
    # Batcher's network over each 5 x 5 window's 25 values, pruned to the middle one, makes
    # 101 comparisons, 202 passes; sharing the column sorts and merges between windows leaves
    # under half.
    builder = median._Builder()
    window = builder.sort([builder.add("rows", i, 0, 0) for i in range(25)])
    needed = builder.needed(int(window[12]))
    assert sum(builder.nodes[node][0] in ("min", "max") for node in needed) == 202
    assert median_plan(5).operations == 90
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
@pytest.mark.parametrize("rows", [16, 45])
def test_median_in_strips_of_rows_or_whole_equals_scipy(size, rows):
    image = torch.rand(2, 45, 31, generator=torch.Generator().manual_seed(size), dtype=torch.float64)
    expected = ndimage.median_filter(image.numpy(), size=(1, size, size), mode="reflect")
    padded = pad_image(image, size // 2, "reflect")
    out = median._in_strips(padded, median_plan(size), 45, 31, rows)
    assert np.array_equal(out.numpy(), expected)


def test_a_seed_sized_image_in_strips_and_whole_equals_scipy():
    image = torch.rand(1, 291, 291, generator=torch.Generator().manual_seed(9))
    expected = ndimage.median_filter(image.numpy(), size=(1, 5, 5), mode="reflect")
    padded = pad_image(image, 2, "reflect")
    strips = median.STRIP_PLANE_BYTES // ((291 + 4) * 4)
    assert strips < 291  # several strips
    for rows in (strips, 291):
        assert np.array_equal(median._in_strips(padded, median_plan(5), 291, 291, rows).numpy(), expected)
    assert np.array_equal(median_filter(image, 5).numpy(), expected)


@pytest.mark.parametrize("quicker", ["whole", "strips"])
def test_strip_rows_keeps_the_quicker_way_once_per_shape(monkeypatch, quicker):
    monkeypatch.setattr(median, "_STRIP_ROWS", {})
    timed = []

    def fake_time(padded, plan, height, width, rows):
        timed.append(rows)
        return 1.0 if (rows == height) == (quicker == "whole") else 2.0

    monkeypatch.setattr(median, "_timed", fake_time)
    padded = torch.zeros(1, 204, 204)
    strips = median.STRIP_PLANE_BYTES // (204 * 4)
    expected = 200 if quicker == "whole" else strips
    assert median.strip_rows(padded, 5, 200, 200) == expected
    assert sorted(set(timed)) == sorted({strips, 200}) and len(timed) == 2 * median.TIMING_RUNS
    assert median.strip_rows(padded, 5, 200, 200) == expected  # kept: not timed again
    assert len(timed) == 2 * median.TIMING_RUNS
    median.strip_rows(torch.zeros(1, 304, 304), 5, 300, 300)  # another shape is timed anew
    assert len(timed) == 4 * median.TIMING_RUNS


def test_strip_rows_of_an_image_of_one_strip_is_its_height_untimed(monkeypatch):
    monkeypatch.setattr(median, "_STRIP_ROWS", {})
    monkeypatch.setattr(median, "_timed", lambda *args: pytest.fail("timed an image of one strip"))
    assert median.strip_rows(torch.zeros(1, 24, 24), 5, 20, 20) == 20
