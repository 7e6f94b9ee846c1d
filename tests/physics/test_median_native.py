import numpy as np
import pytest
import scipy.ndimage as ndimage
import torch

from tests.conftest import put_by_a_forked_child, refuse_fallback, run_at_once
from wakeml import native
from wakeml.physics import median_native
from wakeml.physics.denoise import Median, median_filter, pad_image
from wakeml.physics.median import median_plan, run_median_plan
from wakeml.plugins.contracts import NoiseStatistics

if native.compiler() is None or not native.enabled():
    pytest.skip(
        "no C compiler here (or WAKEML_NATIVE=0): the tensor plan runs instead", allow_module_level=True
    )


@pytest.fixture
def c_only(monkeypatch):
    """The C kernel must filter: its fallback to the tensor plan fails the test."""
    refuse_fallback(monkeypatch, median_native, "run_median_plan")


def _both(image: torch.Tensor, size: int, mode: str = "reflect") -> tuple[torch.Tensor, torch.Tensor]:
    padded = pad_image(image, size // 2, mode)
    height, width = image.shape[-2:]
    c_kernel = median_native.native_median(padded, size, height, width)
    tensors = run_median_plan(padded, median_plan(size), height, width)
    return c_kernel, tensors


def test_the_kernel_builds_where_a_compiler_is_found():
    assert median_native.kernel_available()
    assert median_native.applies(torch.zeros(1, 9, 9))
    assert median_native.applies(torch.zeros(1, 9, 9, dtype=torch.float64))
    assert not median_native.applies(torch.zeros(1, 9, 9, dtype=torch.float16))
    assert not median_native.applies(torch.zeros(1, 9, 9, dtype=torch.int32))
    assert not median_native.applies(torch.zeros(1, 9, 9, requires_grad=True))
    with torch.no_grad():
        assert median_native.applies(torch.zeros(1, 9, 9, requires_grad=True))


def test_an_image_that_needs_a_gradient_gets_one_from_the_tensor_plan():
    image = torch.rand(1, 12, 12, generator=torch.Generator().manual_seed(3), requires_grad=True)
    median_filter(image, 5).sum().backward()
    assert image.grad is not None and image.grad.sum() > 0


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("size", [1, 3, 5, 7, 9, 15])
@pytest.mark.parametrize(
    "shape",
    [(1, 29, 34), (2, 3, 17, 16), (1, 3, 4), (1, 1, 1), (3, 8, 8), (1, 9, 300), (1, 61, 23)],
    ids=lambda shape: "x".join(map(str, shape)),
)
def test_c_kernel_equals_the_tensor_plan_exactly(dtype, size, shape, c_only):
    # Heights below, at and off a multiple of the block's rows, batches of any rank.
    image = torch.rand(shape, generator=torch.Generator().manual_seed(size), dtype=dtype)
    c_kernel, tensors = _both(image, size)
    assert c_kernel.dtype == dtype and c_kernel.shape == image.shape
    assert torch.equal(c_kernel, tensors)


@pytest.mark.parametrize("mode", ["reflect", "mirror", "nearest", "wrap", "constant"])
def test_c_kernel_with_ties_and_infinities_equals_scipy(mode, c_only):
    image = torch.randint(0, 3, (2, 40, 37), generator=torch.Generator().manual_seed(4)).float()
    image[0, 10:14, 5] = float("inf")
    image[1, 30, 20:26] = -float("inf")
    expected = ndimage.median_filter(image.numpy(), size=(1, 5, 5), mode=mode)
    assert np.array_equal(median_filter(image, 5, mode).numpy(), expected)


def test_an_image_with_a_nan_gets_torch_nan_rules():
    # The vector minimum drops a NaN where torch.minimum keeps it: such an image takes the tensor plan.
    image = torch.rand(2, 30, 30, generator=torch.Generator().manual_seed(5))
    image[1, 12, 7] = float("nan")
    c_kernel, tensors = _both(image, 5)
    assert torch.equal(c_kernel.isnan(), tensors.isnan())
    assert c_kernel.isnan().sum() == 25  # every window that holds it
    assert torch.equal(c_kernel.nan_to_num(-1.0), tensors.nan_to_num(-1.0))


def test_a_badly_padded_image_is_refused_before_the_kernel_reads_it():
    with pytest.raises(ValueError, match=r"padded to 14 x 14, got shape \(1, 10, 10\)"):
        median_native.native_median(torch.zeros(1, 10, 10), 5, 10, 10)


@pytest.mark.parametrize("size", [0, 4, -3])
def test_a_window_that_is_not_a_positive_odd_size_is_refused(size):
    # A plan for an even window reads one column past the padding it is given.
    with pytest.raises(ValueError, match=f"positive odd number of pixels, got size = {size}"):
        median_native.native_median(torch.zeros(1, 13, 13), size, 10, 10)


def test_a_one_pixel_window_returns_its_own_copy_on_every_path():
    image = torch.rand(2, 6, 7, generator=torch.Generator().manual_seed(2))
    with_nan = image.clone()
    with_nan[0, 1, 1] = float("nan")
    for padded in (image, with_nan, torch.zeros(0, 6, 7), image.half()):
        out = median_native.native_median(padded, 1, 6, 7)
        assert torch.equal(out.nan_to_num(-1.0), padded.nan_to_num(-1.0))
        assert out.untyped_storage().data_ptr() != padded.untyped_storage().data_ptr() or padded.numel() == 0


def test_one_thread_filters_narrower_and_wider_images_in_turn(c_only):
    for width in (40, 300, 17, 301, 40):
        image = torch.rand(1, 23, width, generator=torch.Generator().manual_seed(width))
        c_kernel, tensors = _both(image, 5)
        assert torch.equal(c_kernel, tensors), width


def test_a_non_contiguous_image_is_read_as_its_values(c_only):
    image = torch.rand(40, 30, generator=torch.Generator().manual_seed(6)).T[None]  # columns first
    padded = pad_image(image.contiguous(), 2, "reflect").transpose(-1, -2).contiguous().transpose(-1, -2)
    assert not padded.is_contiguous()
    out = median_native.native_median(padded, 5, 30, 40)
    assert torch.equal(out, run_median_plan(padded.contiguous(), median_plan(5), 30, 40))


def test_median_can_be_told_to_run_tensors(monkeypatch):
    image = torch.rand(1, 20, 20, generator=torch.Generator().manual_seed(7))
    noise = NoiseStatistics(1.0, -0.5, 1.6)
    expected = Median()(image, noise)

    def refuse(*args):
        raise AssertionError("the C kernel ran")

    monkeypatch.setattr(median_native, "native_median", refuse)
    assert torch.equal(Median(native=False)(image, noise), expected)
    with pytest.raises(AssertionError, match="the C kernel ran"):
        Median()(image, noise)


def test_compiled_median_calls_the_kernel_inside_one_graph(c_only):
    image = torch.rand(2, 50, 60, generator=torch.Generator().manual_seed(8))
    compiled = torch.compile(lambda x: median_filter(x, 5), fullgraph=True)  # a graph break fails here
    assert torch.equal(compiled(image), median_filter(image, 5, native=False))


def test_a_kernel_that_gets_the_self_test_wrong_is_not_used():
    def garbage(*args):
        return 0  # "done", with the output left as allocated

    real = median_native._kernels()[torch.float32]

    def blind(*args):
        status = real(*args)
        return 0 if status == 2 else status  # a NaN compared equal to itself (fast math)

    assert (
        median_native._self_test({torch.float32: garbage})
        == "gives other values than the tensor plan in float32"
    )
    assert median_native._self_test({torch.float32: blind}) == "does not see a NaN"
    assert median_native._self_test(median_native._kernels()) is None


@pytest.mark.parametrize("size", [3, 5, 7, 9])
def test_schedule_never_writes_a_block_a_later_step_still_reads(size):
    plan = median_plan(size)
    schedule = median_native.native_schedule(plan)
    block_of: dict[int, int] = {}
    last_use: dict[int, int] = {}  # a node's last read, its views' reads included
    for i, (op, a, b) in enumerate(plan.steps):
        if op == "cols" and a in block_of:
            block_of[i] = block_of[a]
        elif op in ("min", "max"):
            block_of[i] = int(schedule.slots[i])
        reads = (a, b) if op in ("min", "max") else (a,) if op == "cols" else ()
        for node in reads:
            while True:  # a view's read is a read of the block it views
                last_use[node] = i
                op_n, a_n, _ = plan.steps[node]
                if op_n != "cols":
                    break
                node = a_n
    for i, (op, _, _) in enumerate(plan.steps):
        if op in ("min", "max"):
            earlier = [n for n, block in block_of.items() if block == block_of[i] and n < i]
            # not even the step's own inputs: the kernel's loops read and write through restrict pointers
            assert all(last_use.get(n, -1) < i for n in earlier), (i, earlier)
    assert schedule.slot_count == len(set(block_of.values()))
    assert schedule.slots[plan.result] >= 0


def test_a_five_by_five_median_needs_seventeen_blocks_of_rows():
    assert median_native.native_schedule(median_plan(5)).slot_count == 17


def _filtered_in_a_child(queue):
    image = torch.rand(1, 64, 64, generator=torch.Generator().manual_seed(9))
    queue.put(median_filter(image, 5).numpy())


def test_a_forked_process_runs_the_loaded_kernel():
    assert median_native.kernel_available()  # loaded in this process before the fork
    result = put_by_a_forked_child(_filtered_in_a_child)
    image = torch.rand(1, 64, 64, generator=torch.Generator().manual_seed(9))
    assert np.array_equal(result, median_filter(image, 5, native=False).numpy())


def test_threads_filtering_at_once_keep_their_own_scratch_rows():
    images = [torch.rand(2, 70 + 9 * i, 50, generator=torch.Generator().manual_seed(i)) for i in range(4)]
    expected = [median_filter(image, 5, native=False) for image in images]
    results: dict[int, torch.Tensor] = {}

    def work(i: int) -> None:
        for _ in range(20):
            results[i] = median_filter(images[i], 5)

    run_at_once(work, 4)
    assert all(torch.equal(results[i], expected[i]) for i in range(4))
