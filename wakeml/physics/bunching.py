"""Velocity bunching: the azimuth displacement of moving scatterers (docs/physics.md §4.4)."""

import torch
from torch import Tensor

_MIN_WIDTH_CELLS = 0.05


def azimuth_displacement(range_to_velocity: Tensor, radial_velocity: Tensor) -> Tensor:
    """Azimuth shift xi = beta u_r [m] (R11), u_r positive toward the radar, platform along +x."""
    return range_to_velocity * radial_velocity


def velocity_bunching(sigma: Tensor, displacement: Tensor, spacing: float) -> Tensor:
    """Mass-conserving mapping of each cell to its displaced azimuth extent (R12, "push").

    Cell i of a range line spans [i - 1/2, i + 1/2] (in cells); its edges move
    with the displacement interpolated there, and its return is spread
    uniformly over the displaced interval. Spreading over intervals, rather
    than pushing points, keeps the result exact for piecewise-linear
    displacements (no spikes where the shift crosses whole cells), and folds
    (a reversed interval) are handled the same way. The azimuth axis wraps
    periodically, as the FFT-synthesised sea does, so the total return of each
    range line is conserved exactly.

    The uniform spread is deposited as +m/w and -m/w at the two interval ends,
    with linear weights, and summed along azimuth once: that sum is the
    amount each bin receives. Accumulation is in the working precision: the running sum stays of the order of one bin

    Args:
        sigma: (B, Nx, Ny) return per cell (any linear unit).
        displacement: (B, Nx, Ny) azimuth shift xi [m].
        spacing: grid spacing [m].

    Returns:
        (B, Nx, Ny) bunched return per cell, in the unit and dtype of ``sigma``.
    """
    batch, nx, ny = sigma.shape
    shift = displacement.to(sigma.dtype) / spacing
    edge_shift = 0.5 * (shift + torch.roll(shift, 1, dims=1))  # at the lower edge of each cell
    cell = torch.arange(nx, dtype=sigma.dtype, device=sigma.device)[:, None]
    start = edge_shift + (cell - 0.5)
    end = torch.roll(edge_shift, -1, dims=1) + (cell + 0.5)
    low = torch.minimum(start, end)
    width = (torch.maximum(start, end) - low).clamp_min(_MIN_WIDTH_CELLS)
    density = sigma / width
    high = low + width
    # Index arithmetic in floating point (exact for integers below 2^24 in float32) is much
    # cheaper than in int64; one conversion per end.
    index_dtype = sigma.dtype if (nx + 1) * ny < 2**24 else torch.float64
    column = torch.arange(ny, dtype=index_dtype, device=sigma.device)
    indices, shares = [], []
    for end_point, weight in ((low, density), (high, -density)):
        # Edge e_j = j - 1/2 carries index j; a point p lies between edges floor(p + 1/2) and the next.
        position = end_point + 0.5
        lower = torch.floor(position)
        upper_share = weight * (position - lower)
        row = torch.remainder(lower, nx).to(index_dtype)  # wrapped into [0, nx)
        indices.append(torch.add(column, row, alpha=ny).to(torch.int64).reshape(batch, -1))
        shares += [(weight - upper_share).reshape(batch, -1), upper_share.reshape(batch, -1)]
    # One row past the last: a deposit on edge nx is one on edge 0, folded back onto it.
    deposits = _deposited(batch, (nx + 1) * ny, ny, indices, shares).reshape(batch, nx + 1, ny)
    deposits[:, 0] += deposits[:, nx]
    # Second difference of the cumulative mass = the deposits; one running sum gives bin masses,
    # up to a constant per range line (intervals that wrap past edge 0), fixed by conservation.
    bins = torch.cumsum(deposits[:, :nx], dim=1)
    offset = (sigma.sum(dim=1, keepdim=True) - bins.sum(dim=1, keepdim=True)) / nx
    return (bins + offset).to(sigma.dtype)


@torch.compiler.disable
def _deposited(batch: int, size: int, row: int, indices: list[Tensor], shares: list[Tensor]) -> Tensor:
    """(batch, size) zeros with shares (lower, upper) of each end added at its index and one row on.

    Kept out of ``sim.compile``: ATen's scatter-add is quicker than inductor's (measured at
    ``standard``), and the elementwise work on either side still fuses.
    """
    deposits = torch.zeros(batch, size, dtype=shares[0].dtype, device=shares[0].device)
    for end, index in enumerate(indices):
        deposits.scatter_add_(1, index, shares[2 * end])
        deposits.scatter_add_(1, index + row, shares[2 * end + 1])
    return deposits
