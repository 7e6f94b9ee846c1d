import numpy as np
import pytest
import torch

from tests.conftest import put_by_a_forked_child, refuse_fallback, run_at_once
from wakeml import native
from wakeml.physics import resize_native
from wakeml.physics.resolution import resize_images

if native.compiler() is None or not native.enabled():
    pytest.skip(
        "no C compiler here (or WAKEML_NATIVE=0): the sparse products run instead", allow_module_level=True
    )

ROUNDING = {torch.float32: 1e-6, torch.float64: 1e-13}
"""How far (relative to the image's largest value) the kernel may be from the tensor version:
float rounding (here the two agree bit for bit)."""


@pytest.fixture
def c_only(monkeypatch):
    """The C kernel must resize: its fallback to the sparse products fails the test."""
    refuse_fallback(monkeypatch, resize_native, "resize_images")


def _images(shape, dtype=torch.float32, seed=0):
    # Some values below 0, which the bicubic kernel carries and the clamp removes.
    return torch.rand(shape, generator=torch.Generator().manual_seed(seed), dtype=dtype) - 0.05


def _assert_close(got, expected):
    assert got.shape == expected.shape and got.dtype == expected.dtype and got.is_contiguous()
    scale = float(expected.abs().max())
    assert float((got - expected).abs().max()) <= ROUNDING[expected.dtype] * scale


def test_the_kernel_builds_and_applies_to_float_cpu_tensors_that_need_no_gradient():
    images = torch.zeros(1, 4, 4)
    assert resize_native.kernel_available()
    assert resize_native.applies(images)
    assert resize_native.applies(images.double())
    assert not resize_native.applies(images.half())
    assert not resize_native.applies(images.int())
    assert not resize_native.applies(images.to_sparse())
    needs_grad = images.clone().requires_grad_()
    assert not resize_native.applies(needs_grad)
    with torch.no_grad():
        assert resize_native.applies(needs_grad)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize(
    ("shape", "size"),
    [
        ((1, 294, 294), 227),  # fast's noise grid to the seed's output
        ((3, 300, 300), 227),  # a batch
        ((2, 40, 57), 31),  # wider than tall
        ((1, 16, 16), 23),  # up
        ((2, 1, 1), 5),  # one pixel
        ((1, 7, 300), 2),  # a row block and a half of columns, down to two pixels
        ((1, 129, 257), 130),  # columns past a block of the kernel's sums
    ],
    ids=lambda value: "x".join(map(str, value)) if isinstance(value, tuple) else str(value),
)
def test_the_kernel_gives_the_sparse_products_to_float_rounding(dtype, shape, size, c_only):
    images = _images(shape, dtype, seed=size)
    expected = resize_images(images, size)
    got = resize_native.native_resize(images, size)
    _assert_close(got, expected)
    assert float(got.min()) >= 0.0


def test_infinities_and_nans_give_what_the_sparse_products_give(c_only):
    images = _images((2, 50, 61))
    images[0, 10, 20] = float("nan")
    images[1, 30, 5] = float("inf")
    images[1, 3, 40] = -float("inf")
    expected = resize_images(images, 37)
    got = resize_native.native_resize(images, 37)
    assert torch.equal(got.isnan(), expected.isnan())
    finite = ~expected.isnan()
    assert torch.equal(got[finite].isinf(), expected[finite].isinf())
    both = finite & ~expected.isinf()
    assert torch.allclose(got[both], expected[both], rtol=1e-6, atol=1e-7)


def test_strided_images_are_read_as_their_values(c_only):
    images = _images((2, 80, 90)).transpose(1, 2)
    _assert_close(
        resize_native.native_resize(images, 41),
        resize_images(images.contiguous(), 41),
    )


def test_each_image_of_a_batch_is_resized_as_it_would_be_alone(c_only):
    images = _images((3, 60, 60), seed=4)
    batch = resize_native.native_resize(images, 45)
    assert all(torch.equal(batch[i], resize_native.native_resize(images[i : i + 1], 45)[0]) for i in range(3))


def test_an_image_of_the_output_size_is_a_copy_of_itself():
    images = _images((2, 9, 9))
    out = resize_native.native_resize(images, 9)
    assert torch.equal(out, images) and float(out.min()) < 0.0  # not clamped, as resize_images leaves it
    assert out.untyped_storage().data_ptr() != images.untyped_storage().data_ptr()


def test_an_empty_batch_is_returned_empty():
    assert resize_native.native_resize(torch.zeros(0, 30, 30), 20).shape == (0, 20, 20)


@pytest.mark.parametrize(
    ("images", "size", "message"),
    [
        (torch.zeros(30, 30), 20, r"\(B, H, W\) images.*\(30, 30\)"),
        (torch.zeros(1, 0, 30), 20, r"at least one pixel.*\(1, 0, 30\)"),
        (torch.zeros(1, 30, 30), 0, "output size is at least 1 pixel, got 0"),
    ],
)
def test_bad_input_names_what_is_wrong(images, size, message):
    with pytest.raises(ValueError, match=message):
        resize_native.native_resize(images, size)


def test_compiled_callers_keep_the_kernel_in_their_graph(c_only):
    images = _images((2, 50, 50), seed=8)

    def resized(images):
        return resize_native.native_resize(images * 1.0, 33)

    compiled = torch.compile(resized, fullgraph=True)
    assert torch.equal(compiled(images), resized(images))


def test_a_kernel_that_gives_other_values_or_refuses_is_not_used():
    real = resize_native._kernels()

    def rows_twice(kernel):
        def run(images, out, scratch, count, height, width, out_height, out_width, *weights):
            rows = weights[:3]  # the rows' weights on the columns too: wrong where they differ
            return kernel(images, out, scratch, count, height, width, out_height, out_width, *rows, *rows)

        return run

    wrong = {dtype: rows_twice(kernel) for dtype, kernel in real.items()}
    assert resize_native._self_test(wrong) == "gives other values than the tensor version in float32"
    refusing = {dtype: (lambda *args: 3) for dtype in real}
    assert resize_native._self_test(refusing) == "gives other values than the tensor version in float32"
    assert resize_native._self_test(real) is None


def _resize_in_a_child(queue) -> None:
    queue.put(resize_native.native_resize(_images((2, 70, 70), seed=9), 50).numpy())


def test_a_forked_process_runs_the_loaded_kernel(c_only):
    result = put_by_a_forked_child(_resize_in_a_child)
    assert np.array_equal(result, resize_native.native_resize(_images((2, 70, 70), seed=9), 50).numpy())


def test_threads_resize_at_once(c_only):
    cases = [_images((1, 200 + 10 * s, 200), seed=s) for s in range(4)]
    expected = [resize_native.native_resize(c, 150) for c in cases]
    results = [None] * len(cases)

    def work(i):
        for _ in range(5):
            results[i] = resize_native.native_resize(cases[i], 150)

    run_at_once(work, len(cases))
    assert all(torch.equal(r, e) for r, e in zip(results, expected, strict=True))
