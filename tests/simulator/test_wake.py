import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torch import Tensor

from wakeml.errors import ParameterError
from wakeml.physics.kelvin import KELVIN_HALF_ANGLE, Hull, kelvin_wavenumber, transverse_wavelength
from wakeml.simulator.config import WakeConfig
from wakeml.simulator.wake import (
    SHIP_FRAME_FIELDS,
    WAKE_FIELDS,
    FFTWakeSolver,
    IntegralWakeSolver,
    RotatedWakeSolver,
    WakeGrid,
    field_transfer,
    scene_offsets,
    ship_frame,
    solver_of,
)

GRID = WakeGrid(256, 3.75, torch.float64)  # the 960 m scene on a 3.75 m grid
PASSENGER = Hull(86.0, 18.0, 2.5)
MU = 0.5


def _frame(grid: WakeGrid, heading_deg: float = 0.0):
    dx, dy = scene_offsets(grid, torch.float64)
    return ship_frame(dx, dy, math.radians(heading_deg))


@pytest.fixture(scope="module")
def fft_wake():
    return FFTWakeSolver().solve(PASSENGER, 8.0, 0.0, GRID, MU)


@pytest.mark.parametrize("speed", [6.0, 10.0])
def test_transverse_wavelength_along_the_track(speed):
    wake = FFTWakeSolver().solve(PASSENGER, speed, 0.0, GRID, MU)
    centre = GRID.size // 2
    profile = wake["elevation"][:centre, centre].flip(0)  # behind the ship (towards -x), nearest first
    distance = torch.arange(profile.numel(), dtype=torch.float64) * GRID.spacing
    keep = (distance > 120.0) & (distance < 460.0)
    x, z = distance[keep], profile[keep]
    k0 = kelvin_wavenumber(speed)
    trial = torch.linspace(0.6 * k0, 1.4 * k0, 4001, dtype=torch.float64)
    power = (z[None, :] * torch.exp(-1j * trial[:, None] * x[None, :])).sum(1).abs()
    measured = 2 * math.pi / float(trial[power.argmax()])
    assert measured == pytest.approx(transverse_wavelength(speed), rel=0.03)


def test_wake_is_confined_to_the_kelvin_wedge(fft_wake):
    x_s, y_s = _frame(GRID)
    r, angle = torch.hypot(x_s, y_s), torch.atan2(y_s.abs(), x_s)
    energy = fft_wake["elevation"] ** 2
    ring = (r > 150.0) & (r < 450.0)
    inside = ring & (angle <= KELVIN_HALF_ANGLE)
    beyond = ring & (angle > KELVIN_HALF_ANGLE + math.radians(3.0))
    assert float(energy[beyond].sum() / energy[ring].sum()) < 0.05
    # per unit angle, the 25-40 deg sector holds a small fraction of the wedge's energy
    sector = ring & (angle > math.radians(25.0)) & (angle < math.radians(40.0))
    density_inside = float(energy[inside].sum()) / KELVIN_HALF_ANGLE
    density_sector = float(energy[sector].sum()) / math.radians(15.0)
    assert density_sector < 0.05 * density_inside


def test_no_wake_ahead_of_the_ship(fft_wake):
    x_s, _ = _frame(GRID)
    energy = fft_wake["elevation"] ** 2
    ahead = x_s < -(0.5 * PASSENGER.length + 20.0)
    assert float(energy[ahead].sum() / energy.sum()) < 0.005


def test_integral_solver_is_zero_ahead_and_outside_the_wedge():
    wake = IntegralWakeSolver().solve(PASSENGER, 8.0, 0.0, GRID, MU)
    x_s, y_s = _frame(GRID)
    assert torch.count_nonzero(wake["elevation"][x_s <= 0]) == 0
    k0 = kelvin_wavenumber(8.0)
    caustic = 3.0 * (x_s.clamp_min(0.0) / k0**2) ** (1.0 / 3.0) + 2.0 * GRID.spacing
    assert (
        torch.count_nonzero(wake["elevation"][y_s.abs() > x_s * math.tan(KELVIN_HALF_ANGLE) + caustic]) == 0
    )
    # and beyond the cusp lines the pattern has faded by then
    edge = (y_s.abs() > x_s * math.tan(KELVIN_HALF_ANGLE) + 0.8 * caustic) & (x_s > 200.0)
    assert float(wake["elevation"][edge].abs().max()) < 0.05 * float(
        wake["elevation"][x_s > 200.0].abs().max()
    )


def _far_field(grid: WakeGrid, heading_deg: float = 0.0) -> Tensor:
    x_s, y_s = _frame(grid, heading_deg)
    r, angle = torch.hypot(x_s, y_s), torch.atan2(y_s.abs(), x_s)
    return (r > 200.0) & (r < 460.0) & (angle < KELVIN_HALF_ANGLE) & (x_s > 0)


def test_the_two_solvers_agree_in_the_far_field():
    # Same physics, same damping: the integral is given the FFT solver's Rayleigh damping.
    fft = FFTWakeSolver(compensate_damping=False)
    damped_fft = fft.solve(PASSENGER, 8.0, 0.0, GRID, MU)
    integral = IntegralWakeSolver(damping=fft.damping(GRID)).solve(PASSENGER, 8.0, 0.0, GRID, MU)
    far = _far_field(GRID)
    for name in WAKE_FIELDS:
        a, b = damped_fft[name][far], integral[name][far]
        assert float((a - b).norm() / b.norm()) < 0.06, name


def test_compensated_fft_wake_is_close_to_the_undamped_integral(fft_wake):
    exact = IntegralWakeSolver().solve(PASSENGER, 8.0, 0.0, GRID, MU)
    far = _far_field(GRID)
    damped = FFTWakeSolver(compensate_damping=False).solve(PASSENGER, 8.0, 0.0, GRID, MU)
    error = float(
        (fft_wake["elevation"][far] - exact["elevation"][far]).norm() / exact["elevation"][far].norm()
    )
    uncompensated = float(
        (damped["elevation"][far] - exact["elevation"][far]).norm() / exact["elevation"][far].norm()
    )
    assert error < 0.12 and error < 0.6 * uncompensated


def test_amplitude_scales_linearly_with_beam():
    narrow = FFTWakeSolver().solve(Hull(86.0, 9.0, 2.5), 8.0, 30.0, GRID, MU)
    wide = FFTWakeSolver().solve(Hull(86.0, 18.0, 2.5), 8.0, 30.0, GRID, MU)
    outside = _frame(GRID, 30.0)
    far = torch.hypot(*outside) > 80.0  # the hull mask depends on the beam
    assert torch.allclose(wide["elevation"][far], 2.0 * narrow["elevation"][far], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("solver", [FFTWakeSolver(), IntegralWakeSolver()], ids=["fft", "integral"])
def test_rotating_the_heading_by_90_degrees_rotates_the_wake(solver):
    grid = WakeGrid(128, 3.75, torch.float64)
    zero = solver.solve(PASSENGER, 8.0, 0.0, grid, MU)["elevation"]
    quarter = solver.solve(PASSENGER, 8.0, 90.0, grid, MU)["elevation"]
    # zeta_90(dX, dY) = zeta_0(dY, -dX): row i of the rotated wake is column n - i of the other.
    expected = zero[:, 1:].flip(1).T
    assert float((quarter[1:, :] - expected).norm() / expected.norm()) < 1e-6


@settings(max_examples=25, deadline=None)
@given(
    length=st.floats(5.0, 500.0),
    beam=st.floats(0.5, 80.0),
    draft=st.floats(0.2, 30.0),
    speed=st.floats(1.0, 30.0),
    heading=st.floats(0.0, 360.0),
    double=st.booleans(),
)
def test_fft_wake_is_finite_over_the_ranges(length, beam, draft, speed, heading, double):
    grid = WakeGrid(64, 3.0, torch.float64 if double else torch.float32, margin=8)
    wake = FFTWakeSolver().solve(Hull(length, beam, draft), speed, heading, grid, MU)
    for name in WAKE_FIELDS:
        assert wake[name].shape == (80, 64) and torch.isfinite(wake[name]).all(), name


@pytest.mark.parametrize(
    ("speed", "hull"),
    [(1.0, Hull(27.0, 8.0, 5.1)), (3.0, Hull(366.0, 51.0, 13.6)), (20.0, Hull(31.0, 7.0, 3.8))],
)
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_both_solvers_are_finite_at_low_and_high_froude_numbers(speed, hull, dtype):
    grid = WakeGrid(96, 2.5, dtype, margin=4)
    single = FFTWakeSolver().solve(hull, speed, 22.5, grid, MU)
    double_grid = WakeGrid(96, 2.5, torch.float64, margin=4)
    reference = FFTWakeSolver().solve(hull, speed, 22.5, double_grid, MU)
    integral = IntegralWakeSolver().solve(hull, speed, 22.5, grid, MU)
    for name in WAKE_FIELDS:
        assert torch.isfinite(single[name]).all() and torch.isfinite(integral[name]).all()
        scale = float(reference[name].norm())
        assert float((single[name].double() - reference[name]).norm()) <= 1e-4 * scale + 1e-9


def test_hull_dimensions_are_validated():
    with pytest.raises(ParameterError, match=r"hull\.beam = 0\.1 m is outside its valid range"):
        Hull(100.0, 0.1, 5.0)


# ------------------------------------------------------------------ rotated wakes
SMALL_GRID = WakeGrid(96, 2.5, torch.float64, "cpu", 8)  # a 240 m scene with azimuth margins
SMALL_HULL = Hull(40.0, 8.0, 3.0)


@pytest.fixture(scope="module")
def rotated_integral():
    return RotatedWakeSolver(IntegralWakeSolver())


@pytest.mark.parametrize("heading", [0.0, 90.0, 180.0, 270.0])
def test_a_wake_turned_by_quarter_turns_is_the_direct_solution(rotated_integral, heading):
    """At multiples of 90 deg the rotated grid's points are nodes of the heading-0 grid: no
    interpolation error is left, only the integral's theta sampling, which follows the extent of
    the grid it is evaluated on (under 1.5 %; a vector or MTF part turned the wrong way is ~100 %)."""
    direct = IntegralWakeSolver().solve(SMALL_HULL, 6.0, heading, SMALL_GRID, MU)
    turned = rotated_integral.solve(SMALL_HULL, 6.0, heading, SMALL_GRID, MU)
    for name in WAKE_FIELDS:
        error = float((turned[name] - direct[name]).norm() / direct[name].norm())
        assert error < 0.015, (name, error)
    assert float((turned["elevation"] - direct["elevation"]).norm() / direct["elevation"].norm()) < 3e-4


@pytest.mark.parametrize("heading", [30.0, 200.0])
def test_a_wake_turned_to_any_heading_is_within_the_interpolation_error(rotated_integral, heading):
    direct = IntegralWakeSolver().solve(SMALL_HULL, 6.0, heading, SMALL_GRID, MU)
    turned = rotated_integral.solve(SMALL_HULL, 6.0, heading, SMALL_GRID, MU)
    x_s, y_s = _frame(SMALL_GRID, heading)
    far = (x_s > 40.0) & (y_s.abs() < x_s * math.tan(KELVIN_HALF_ANGLE) + 10.0)
    for name in WAKE_FIELDS:
        error = float((turned[name] - direct[name])[far].norm() / direct[name][far].norm())
        assert 0.0 < error < 0.08, (name, error)  # measured 3-6 % on this 2.5 m grid


def test_each_ship_and_speed_is_solved_once_at_heading_zero():
    solves = []
    rotated = RotatedWakeSolver(_Counting(IntegralWakeSolver(), solves))
    for heading in (10.0, 75.0, 300.0):
        rotated.solve(SMALL_HULL, 6.0, heading, SMALL_GRID, MU)
    rotated.solve(SMALL_HULL, 7.0, 10.0, SMALL_GRID, MU)
    assert solves == [0.0, 0.0]


def test_a_heading_seen_with_another_ship_reuses_its_sampling_matrix_bit_for_bit():
    rotated = RotatedWakeSolver(IntegralWakeSolver(), heading_cache_size=2)
    built = []
    sampling_matrix = rotated.sampling_matrix
    rotated.sampling_matrix = lambda *args: built.append(args[0]) or sampling_matrix(*args)
    rotated.solve(SMALL_HULL, 6.0, 75.0, SMALL_GRID, MU)
    other = Hull(30.0, 6.0, 2.0)
    kept = rotated.solve(other, 5.0, 75.0, SMALL_GRID, MU)
    assert built == [75.0]  # the second ship's read was the first's matrix
    fresh = RotatedWakeSolver(IntegralWakeSolver()).solve(other, 5.0, 75.0, SMALL_GRID, MU)
    for name in WAKE_FIELDS:
        assert torch.equal(kept[name], fresh[name]), name
    for heading in (10.0, 20.0, 75.0):  # two kept: 75 deg went first and is built again
        rotated.solve(other, 5.0, heading, SMALL_GRID, MU)
    assert built == [75.0, 10.0, 20.0, 75.0]
    # Another grid, or another precision, at a kept heading has a matrix of its own.
    for grid in (WakeGrid(96, 2.5, torch.float64, "cpu", 4), WakeGrid(96, 2.5, torch.float32, "cpu", 8)):
        rotated.solve(other, 5.0, 75.0, grid, MU)
    assert built == [75.0, 10.0, 20.0, 75.0, 75.0, 75.0]


def test_the_heading_cache_size_is_checked_and_reaches_the_solver():
    assert solver_of("fft", WakeConfig(heading_cache_size=3))._sampling.capacity == 3
    with pytest.raises(ParameterError, match=r"sim\.wake\.heading_cache_size"):
        WakeConfig(heading_cache_size=-1)


class _Counting:
    def __init__(self, base, calls):
        self.base, self.calls = base, calls

    def solve(self, hull, speed, heading, grid, mu, fields=WAKE_FIELDS):
        self.calls.append(heading)
        return self.base.solve(hull, speed, heading, grid, mu, fields)


def test_the_hydrodynamic_parts_combine_to_the_mtf_of_any_look():
    kx, ky = torch.randn(50, dtype=torch.float64), torch.randn(50, dtype=torch.float64)
    k, omega = torch.hypot(kx, ky), torch.randn(50, dtype=torch.float64)
    parts = {
        n: field_transfer(n, kx, ky, k, omega, MU)
        for n in ("hydrodynamic_xx", "hydrodynamic_xy", "hydrodynamic")
    }
    angle = 0.7
    lx, ly = math.sin(angle), math.cos(angle)
    combined = (
        lx * lx * parts["hydrodynamic_xx"]
        + 2 * lx * ly * parts["hydrodynamic_xy"]
        + ly * ly * parts["hydrodynamic"]
    )
    # The MTF of a radar looking along l: the +y one of the wavevector turned so that l becomes +y.
    turned = field_transfer("hydrodynamic", kx * ly - ky * lx, kx * lx + ky * ly, k, omega, MU)
    assert torch.allclose(combined, turned, rtol=1e-12, atol=1e-12)
    assert set(parts) < set(SHIP_FRAME_FIELDS)


def test_rotation_is_the_fft_default_and_never_the_integral_one():
    assert isinstance(solver_of("fft", WakeConfig()), RotatedWakeSolver)
    assert isinstance(solver_of("integral", WakeConfig()), IntegralWakeSolver)
    assert isinstance(solver_of("fft", WakeConfig(rotate=False)), FFTWakeSolver)
    assert isinstance(solver_of("integral", WakeConfig(rotate=True)), RotatedWakeSolver)
    with pytest.raises(ParameterError, match=r"sim\.wake\.rotate"):
        WakeConfig(rotate="yes")


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_a_turned_wake_is_grid_samples_bicubic_read_of_the_combined_fields(dtype):
    # The reference: each scene-frame field formed on the ship grid in float64 (vectors turned
    # back by R^T, the MTF from its three parts), then read by grid_sample at R d.
    grid = WakeGrid(48, 5.0, dtype, "cpu", 8)  # rows and columns of different counts
    rotated = RotatedWakeSolver(IntegralWakeSolver())
    heading = 37.0
    turned = rotated.solve(SMALL_HULL, 6.0, heading, grid, MU)
    size = rotated.ship_grid(grid).size
    stacked = rotated.heading_zero(SMALL_HULL, 6.0, grid, MU).double()
    at = dict(zip(SHIP_FRAME_FIELDS, stacked.T.reshape(-1, size, size), strict=True))
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    expected = {
        "elevation": at["elevation"],
        "slope_x": c * at["slope_x"] - s * at["slope_y"],
        "slope_y": s * at["slope_x"] + c * at["slope_y"],
        "hydrodynamic": s * s * at["hydrodynamic_xx"]
        + 2 * s * c * at["hydrodynamic_xy"]
        + c * c * at["hydrodynamic"],
        "vertical_velocity": at["vertical_velocity"],
        "range_velocity": s * at["azimuth_velocity"] + c * at["range_velocity"],
    }
    dx, dy = scene_offsets(grid, torch.float64)
    x0, y0 = dx * c + dy * s, -dx * s + dy * c
    scale, centre = 2.0 / (grid.spacing * (size - 1)), size / (size - 1) - 1.0
    where = torch.stack([y0 * scale + centre, x0 * scale + centre], dim=-1)[None]
    fields = torch.stack([expected[name] for name in WAKE_FIELDS])[None]
    read = torch.nn.functional.grid_sample(fields, where, mode="bicubic", align_corners=True)[0]
    tolerance = 1e-12 if dtype == torch.float64 else 1e-6
    for name, reference in zip(WAKE_FIELDS, read, strict=True):
        assert turned[name].dtype == dtype
        error = float((turned[name].double() - reference).abs().max() / reference.abs().max())
        assert error < tolerance, (name, error)
