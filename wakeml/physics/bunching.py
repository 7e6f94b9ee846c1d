"""Velocity bunching: the azimuth displacement of moving scatterers (docs/physics.md §4.4)."""

import math

import torch
from torch import Tensor

MIN_WIDTH_CELLS = 0.05
"""The narrowest a displaced cell is taken to be [cells]: a fold's return spreads over at least this."""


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
    nx = sigma.shape[1]
    shift = displacement.to(sigma.dtype)
    # Edge e_j = j - 1/2 (in cells) is at position j on the edges' own index; its displaced
    # position is j plus the shift interpolated there (periodic: one concatenation, not two rolls).
    around = torch.cat((shift[:, -1:], shift, shift[:, :1]), dim=1)
    edge_index = torch.arange(nx + 1, dtype=sigma.dtype, device=sigma.device)[:, None]
    position = (around[:, :-1] + around[:, 1:]).mul_(0.5 / spacing).add_(edge_index)
    start, end = position[:, :nx], position[:, 1:]
    low = torch.minimum(start, end)
    width = torch.maximum(start, end).sub_(low).clamp_min_(MIN_WIDTH_CELLS)
    density = sigma / width
    high = low + width
    # Each end's share lies between the edge below it, floor(p), and the next; the lower end
    # adds the density, the upper one takes it away again.
    low_edge, high_edge = torch.floor(low), torch.floor(high)
    low_upper = low.sub_(low_edge).mul_(density)
    high_upper = high.sub_(high_edge).mul_(density)
    shares = [density - low_upper, low_upper, high_upper - density, high_upper.neg_()]
    # Second difference of the cumulative mass = the deposits; one running sum gives bin masses,
    # up to a constant per range line (intervals that wrap past edge 0), fixed by conservation.
    bins = running_sum_(_deposited(nx, [low_edge, high_edge], shares))
    offset = (sigma.sum(dim=1, keepdim=True) - bins.sum(dim=1, keepdim=True)) / nx
    return (bins + offset).to(sigma.dtype)


@torch.compiler.disable
def _deposited(rows: int, edges: list[Tensor], shares: list[Tensor]) -> Tensor:
    """(B, rows, Ny) deposits: the shares (lower, upper) of each end added on its edge and the
    next, edges wrapped periodically onto [0, rows).

    The deposits go into a buffer that spans every edge reached, not wrapped one by one, and
    the rows outside [0, rows) are then folded back (a few rows, where each one's remainder
    was a pass over the grid). Kept out of ``sim.compile``: ATen's scatter-add is quicker than
    inductor's (measured at ``standard``), and the elementwise work on either side still fuses.

    Args:
        rows: the period in azimuth (dim 1), Nx.
        edges: per end, the edge each share of it falls on, (B, Nx, Ny), whole numbers as floats;
            the first end's never above the last one's (so those two bound them all).
        shares: per end, its lower and upper share, each (B, Nx, Ny).

    Raises:
        ValueError: a shift that is not finite, which would index nowhere.
    """
    lowest = float(edges[0].detach().amin())  # whole numbers: no gradient to keep
    highest = float(edges[-1].detach().amax()) + 1.0  # the upper share's edge
    if not (math.isfinite(lowest) and math.isfinite(highest)):
        raise ValueError("velocity bunching: an azimuth shift is not finite")
    below = max(0, -int(lowest))
    batch, _, columns = edges[0].shape
    span = max(int(highest) + 1, rows) + below
    flat = torch.zeros(batch, span * columns, dtype=shares[0].dtype, device=shares[0].device)
    # Flat indices (a scatter along one dim of a 3-d tensor is 1.6 times slower), built in
    # floating point (exact below 2^24 in float32; cheaper than int64 arithmetic); the upper
    # shares go through a view one row on, with the same index.
    index_dtype = edges[0].dtype if span * columns < 2**24 else torch.float64
    column = torch.arange(columns, dtype=index_dtype, device=flat.device) + below * columns
    for end, edge in enumerate(edges):
        index = torch.add(column, edge.to(index_dtype), alpha=columns).to(torch.int64).reshape(batch, -1)
        flat.scatter_add_(1, index, shares[2 * end].reshape(batch, -1))
        flat[:, columns:].scatter_add_(1, index, shares[2 * end + 1].reshape(batch, -1))
    buffer = flat.reshape(batch, span, columns)
    deposits = buffer[:, below : below + rows]
    for begin, stop in ((0, below), (below + rows, span)):  # the rows outside, a period at a time
        for start in range(begin, stop, rows):
            chunk = buffer[:, start : min(start + rows, stop)]
            offset = (start - below) % rows  # where the chunk's first edge wraps to
            head = min(rows - offset, chunk.shape[1])
            deposits[:, offset : offset + head] += chunk[:, :head]
            if head < chunk.shape[1]:
                deposits[:, : chunk.shape[1] - head] += chunk[:, head:]
    return deposits


@torch.compiler.disable
def running_sum_(values: Tensor, block: int = 8) -> Tensor:
    """The inclusive running sum of (B, N, M) ``values`` along dim 1, in place; returns them.

    Rows are summed within blocks of ``block`` rows, each step one pass over every block at
    once, and each block then adds the running total of those before it: about a third of the
    time of ``torch.cumsum`` along dim 1, which walks the rows one element at a time
    (1.07 against 0.38 ms at 640 x 512). Equal to it to float rounding (tested). Kept out of
    ``sim.compile``, where the running sum falls back to that same kernel.
    """
    rows = values.shape[1]
    full = rows - rows % block if rows >= 2 * block else 0
    if full:
        blocks = values[:, :full].unflatten(1, (full // block, block))
        for i in range(1, block):
            blocks[:, :, i] += blocks[:, :, i - 1]
        before = blocks[:, :-1, -1].cumsum(dim=1)
        blocks[:, 1:] += before[:, :, None]
    if full < rows:
        tail = values[:, full:].cumsum(dim=1)
        if full:
            tail += values[:, full - 1 : full]
        values[:, full:] = tail
    return values
