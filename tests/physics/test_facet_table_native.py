import itertools
import math

import numpy as np
import pytest
import torch

from tests.conftest import put_by_a_forked_child, refuse_fallback, run_at_once
from wakeml import native
from wakeml.physics import facet_table_native
from wakeml.physics.facet_table import nrcs_from_table

if native.compiler() is None or not native.enabled():
    pytest.skip(
        "no C compiler here (or WAKEML_NATIVE=0): the tensor operations run instead", allow_module_level=True
    )

ROUNDING = 1e-6
"""How far (relative) the kernel may be from the tensor version: float32 rounding of its own
exponential and of the mixing's few operations (measured here: 3e-7)."""

TERMS = list(itertools.product([False, True], repeat=3))
TERM_IDS = [f"zones={z}-hydrodynamic={h}-damping={d}" for z, h, d in TERMS]


@pytest.fixture
def c_only(monkeypatch):
    """The C kernel must read the table: its fallback to the tensor operations fails the test."""
    refuse_fallback(monkeypatch, facet_table_native, "nrcs_from_table")


def _case(images=2, rows=37, columns=29, nodes=16, seed=0, zones=True, hydrodynamic=True, damping=True):
    example = facet_table_native._example(images, rows, columns, nodes, seed)
    return facet_table_native._case(example, zones, hydrodynamic, damping)


def _largest_relative(got: torch.Tensor, expected: torch.Tensor) -> float:
    """The largest relative difference; a zero (a modulation clamped at -1) must be one in both."""
    zero = expected == 0
    assert torch.equal(got == 0, zero)
    return float(((got.double() - expected.double()).abs() / expected.double().abs())[~zero].max())


def test_the_kernel_builds_and_applies_to_float32_cpu_tensors():
    slopes = torch.zeros(1, 4, 4)
    assert facet_table_native.kernel_available()
    assert facet_table_native.applies(slopes, slopes, None, slopes.requires_grad_())
    assert not facet_table_native.applies(slopes.double(), slopes)
    assert not facet_table_native.applies(slopes, slopes.half())
    assert not facet_table_native.applies(slopes, torch.zeros(4, 4).to_sparse())


@pytest.mark.parametrize("zones, hydrodynamic, damping", TERMS, ids=TERM_IDS)
@pytest.mark.parametrize(
    "images, rows, columns, nodes",
    [
        (2, 37, 29, 16),  # two scenes, each its own table
        (1, 1, 1, 2),  # one pixel, the smallest table
        (1, 400, 320, 64),  # the fast preset's margin-extended grid and table
    ],
)
def test_the_kernel_gives_the_tensor_version_to_float_rounding(
    c_only, zones, hydrodynamic, damping, images, rows, columns, nodes
):
    case = _case(images, rows, columns, nodes, 1, zones, hydrodynamic, damping)
    expected = nrcs_from_table(**case)
    got = facet_table_native.native_nrcs_from_table(**case)
    assert got.shape == expected.shape and got.dtype == torch.float32
    assert _largest_relative(got, expected) < ROUNDING


def test_the_exponential_is_within_two_units_in_the_last_place_down_to_the_subnormals(c_only):
    # To the largest finite result and the smallest subnormal one.
    values = torch.cat([torch.linspace(-103.5, 88.5, 20001), torch.tensor([88.72, -103.27, -103.97])])
    images = values.numel()
    # A constant table per image: its read is the value itself, whatever the slopes.
    table = values.reshape(images, 1, 1, 1).expand(images, 1, 2, 2).contiguous()
    slopes, low, span = torch.zeros(images, 1, 3), torch.zeros(images, 1, 1), torch.ones(images, 1, 1)
    got = facet_table_native.native_nrcs_from_table(slopes, slopes, table, low, span, low, span)[:, 0, 0]
    exact = torch.exp(values.double())
    normal = exact >= torch.finfo(torch.float32).tiny
    ulp = torch.exp2(torch.floor(torch.log2(exact[normal])) - 23)  # of the binade the result is in
    assert torch.isfinite(got).all()
    assert float(((got.double()[normal] - exact[normal]).abs() / ulp).max()) <= 2.0
    smallest = 2.0**-149
    assert float((got.double()[~normal] - exact[~normal]).abs().max()) <= smallest


def test_beyond_the_exponentials_range_the_return_is_zero_or_infinite(c_only):
    table = torch.tensor([-200.0, -104.5, 89.0, 200.0]).reshape(4, 1, 1, 1).expand(4, 1, 2, 2).contiguous()
    slopes, low, span = torch.zeros(4, 1, 1), torch.zeros(4, 1, 1), torch.ones(4, 1, 1)
    got = facet_table_native.native_nrcs_from_table(slopes, slopes, table, low, span, low, span).flatten()
    assert got.tolist() == [0.0, 0.0, math.inf, math.inf]


def test_slopes_beyond_the_table_read_its_edges_as_the_tensor_version_does(c_only):
    case = _case(1, 20, 30, 16, seed=2, zones=False, hydrodynamic=False, damping=False)
    case["slope_x"] = case["slope_x"] * 50.0  # far past the span on both sides
    expected = nrcs_from_table(**case)
    assert _largest_relative(facet_table_native.native_nrcs_from_table(**case), expected) < ROUNDING


def test_infinite_slopes_read_the_tables_edges_and_a_nan_one_reads_inside_it(c_only):
    case = _case(1, 4, 4, 16, seed=3, zones=True, hydrodynamic=False, damping=False)
    case["slope_x"][0, 0, :] = torch.tensor([math.nan, math.inf, -math.inf, 0.0])
    case["slope_y"][0, 1, :2] = torch.tensor([math.inf, -math.inf])
    got = facet_table_native.native_nrcs_from_table(**case)
    expected = nrcs_from_table(**case)
    finite = torch.ones_like(got, dtype=torch.bool)
    finite[0, 0, 0] = False
    assert _largest_relative(got[finite], expected[finite]) < ROUNDING
    # grid_sample's reading of a NaN place is its own; the kernel's stays on the table.
    table = case["log_table"].exp()
    assert table.min() * (1 - ROUNDING) <= got[0, 0, 0] <= table.max() * (1 + ROUNDING)


@pytest.mark.parametrize("field", ["log_table", "hydrodynamic", "bragg_damping"])
def test_a_nan_in_the_table_or_a_field_gives_a_nan_where_the_tensor_version_does(c_only, field):
    case = _case(1, 12, 10, 16, seed=10)
    if field == "log_table":
        case[field][0, 0, 3, 4] = math.nan
    else:
        case[field][0, 5, 6] = math.nan
    got = facet_table_native.native_nrcs_from_table(**case)
    expected = nrcs_from_table(**case)
    assert expected.isnan().any()
    assert torch.equal(got.isnan(), expected.isnan())


@pytest.mark.parametrize("share", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("damping", [False, True])
def test_the_zones_share_at_its_ends_and_its_middle_mixes_as_the_tensor_version_does(c_only, share, damping):
    case = _case(2, 15, 11, 16, seed=11, zones=True, hydrodynamic=False, damping=damping)
    case["zones"] = torch.full((2, 2, 1), share)
    got = facet_table_native.native_nrcs_from_table(**case)
    assert _largest_relative(got, nrcs_from_table(**case)) < ROUNDING


def test_strided_inputs_are_read_as_their_values():
    case = _case(1, 20, 24, 16, seed=12)
    strided = dict(case)
    for name in ("slope_x", "slope_y", "hydrodynamic", "bragg_damping"):
        strided[name] = case[name].transpose(1, 2).contiguous().transpose(1, 2)
    assert not strided["slope_x"].is_contiguous()
    assert torch.equal(
        facet_table_native.native_nrcs_from_table(**strided),
        facet_table_native.native_nrcs_from_table(**case),
    )


def test_each_image_of_a_batch_is_read_as_it_would_be_alone(c_only):
    case = _case(3, 21, 17, 16, seed=4)
    together = facet_table_native.native_nrcs_from_table(**case)
    for i in range(3):
        alone = {k: None if v is None else v[i : i + 1] for k, v in case.items()}
        assert torch.equal(facet_table_native.native_nrcs_from_table(**alone), together[i : i + 1])


def test_a_float64_read_takes_the_tensor_version():
    case = {k: None if v is None else v.double() for k, v in _case(seed=5).items()}
    got = facet_table_native.native_nrcs_from_table(**case)
    assert got.dtype == torch.float64
    assert torch.equal(got, nrcs_from_table(**case))


@pytest.mark.parametrize("zones, hydrodynamic, damping", TERMS, ids=TERM_IDS)
def test_the_gradient_is_the_tensor_versions(zones, hydrodynamic, damping):
    case = _case(1, 9, 7, 16, 6, zones, hydrodynamic, damping)
    weights = torch.rand(1, 9, 7, generator=torch.Generator().manual_seed(7))
    grads = []
    for read in (facet_table_native.native_nrcs_from_table, nrcs_from_table):
        leaves = {k: None if v is None else v.clone().requires_grad_() for k, v in case.items()}
        (read(**leaves) * weights).sum().backward()
        grads.append({k: v.grad for k, v in leaves.items() if v is not None})
    native_grads, tensor_grads = grads
    assert native_grads["log_table"].abs().sum() > 0 and native_grads["slope_x"].abs().sum() > 0
    for name, expected in tensor_grads.items():
        assert torch.equal(native_grads[name], expected), name


@pytest.mark.parametrize(
    "change, message",
    [
        ({"slope_y": torch.zeros(2, 37, 28)}, r"one shape, got \(2, 37, 29\) and \(2, 37, 28\)"),
        ({"slope_x": torch.zeros(37, 29), "slope_y": torch.zeros(37, 29)}, r"\(B, rows, n\) slopes"),
        ({"zones": None}, r"C = 1 without breaking zones, got \(2, 2, 16, 16\)"),
        ({"log_table": torch.zeros(2, 2, 16, 15)}, r"\(B, C, N, N\)"),
        ({"log_table": torch.zeros(2, 2, 1, 1)}, "2 to 46340 nodes per axis, got 1"),
        ({"span_y": torch.ones(2, 1)}, r"span_y is \(B, 1, 1\), got \(2, 1\)"),
        ({"hydrodynamic": torch.zeros(2, 37, 30)}, "hydrodynamic is a field of the slopes' shape"),
        ({"bragg_damping": torch.zeros(1, 37, 29)}, "bragg_damping is a field of the slopes' shape"),
        ({"zones": torch.zeros(2, 2)}, r"\(q, r\) are \(B, 2, 1\), got \(2, 2\)"),
    ],
)
def test_bad_input_names_what_is_wrong(change, message):
    with pytest.raises(ValueError, match=message):
        facet_table_native.native_nrcs_from_table(**{**_case(), **change})


def test_an_empty_batch_is_returned_empty():
    case = _case(images=1)
    empty = {k: None if v is None else v[:0] for k, v in case.items()}
    assert facet_table_native.native_nrcs_from_table(**empty).shape == (0, 37, 29)


def test_compiled_callers_keep_the_kernel_in_their_graph(c_only):
    case = _case(1, 30, 20, 16, seed=8)

    def read(slope_x, slope_y, log_table, low_x, span_x, low_y, span_y, hydrodynamic, zones, bragg_damping):
        return facet_table_native.native_nrcs_from_table(
            slope_x * 1.0,
            slope_y,
            log_table,
            low_x,
            span_x,
            low_y,
            span_y,
            hydrodynamic,
            zones,
            bragg_damping,
        )

    compiled = torch.compile(read, fullgraph=True)
    assert torch.equal(compiled(**case), read(**case))


def test_a_kernel_that_gives_other_values_or_refuses_is_not_used():
    real = facet_table_native._kernels()[torch.float32]

    def unmodulated(*args):
        return real(*args[:8], None, *args[9:])  # the hydrodynamic modulation left out

    for kernel in (unmodulated, lambda *args: 3):
        assert facet_table_native._self_test({torch.float32: kernel}) == (
            "gives other values than the tensor version"
        )
    assert facet_table_native._self_test(facet_table_native._kernels()) is None


def _read_in_a_child(queue) -> None:
    queue.put(facet_table_native.native_nrcs_from_table(**_case(seed=9)).numpy())


def test_a_forked_process_runs_the_loaded_kernel(c_only):
    result = put_by_a_forked_child(_read_in_a_child)
    assert np.array_equal(result, facet_table_native.native_nrcs_from_table(**_case(seed=9)).numpy())


def test_threads_read_at_once(c_only):
    cases = [_case(1, 120, 90, 32, seed=s) for s in range(4)]
    expected = [facet_table_native.native_nrcs_from_table(**c) for c in cases]
    results = [None] * len(cases)

    def work(i):
        for _ in range(5):
            results[i] = facet_table_native.native_nrcs_from_table(**cases[i])

    run_at_once(work, len(cases))
    assert all(torch.equal(r, e) for r, e in zip(results, expected, strict=True))
