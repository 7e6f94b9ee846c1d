"""The facet NRCS read back from its table over the slopes, and mixed with the wake's damping,
the breaking zones and the hydrodynamic modulation (R6-R8, R16; docs/physics.md §4.1-4.3).

``wakeml.simulator.backscatter`` evaluates the facets' returns on a table of nodes spanning a
scene's slopes; these are the per-pixel steps after it, as tensor operations (fused by
``sim.compile``). ``wakeml.physics.facet_table_native`` runs the same steps as one C loop.
"""

import torch
from torch import Tensor
from torch.nn import functional


def table_places(low: Tensor, span: Tensor) -> tuple[Tensor, Tensor]:
    """Where a slope lies across the nodes, as ``grid_sample`` takes it.

    Args:
        low, span: the lowest slope of the nodes and their span (B, 1, 1).

    Returns:
        (offset, scale) with which offset + s scale puts a slope s on [-1, 1] across the nodes.
    """
    scale = 2.0 / span
    return -1.0 - low * scale, scale


@torch.compiler.disable
def read_table(table: Tensor, where: Tensor) -> Tensor:
    """Bilinear reads of ``table`` (B, C, N, N) at ``where`` (B, rows, n, 2) in [-1, 1]: (B, C, rows, n).

    Kept out of ``sim.compile``: ATen's vectorised kernel is quicker than inductor's
    decomposition of it (measured at ``standard``).
    """
    return functional.grid_sample(table, where, mode="bilinear", padding_mode="border", align_corners=True)


def mixed_nrcs(
    parts: tuple[Tensor, ...],
    zones: Tensor | None,
    bragg_damping: Tensor | None,
    hydrodynamic: Tensor | None,
) -> Tensor:
    """sigma0 = [(1 - q') (1 - d) sigma_Bragg + q' r sigma_wb] (1 + h), q' = q (1 - d) (R6-R8, R16).

    Args:
        parts: sigma_Bragg and (with breaking zones) r sigma_wb of each facet.
        zones: the breaking zones' (q, r) (B, 2, 1), or None.
        bragg_damping: d, the fraction of the Bragg spectrum the turbulent wake removes, or None.
        hydrodynamic: h, the hydrodynamic modulation, or None.
    """
    sigma = parts[0]
    if bragg_damping is not None:
        sigma = sigma * (1.0 - bragg_damping)
    if zones is not None:
        fraction = zones[:, 0:1]
        if bragg_damping is not None:
            # Assumed: the turbulence that damps the Bragg waves damps the short breakers
            # as much (longer waves are damped less, so this may darken the band a little).
            fraction = fraction * (1.0 - bragg_damping)
        sigma = torch.lerp(sigma, parts[1], fraction)
    if hydrodynamic is not None:
        sigma = sigma * (1.0 + hydrodynamic).clamp_min(0.0)
    return sigma


def nrcs_from_table(
    slope_x: Tensor,
    slope_y: Tensor,
    log_table: Tensor,
    low_x: Tensor,
    span_x: Tensor,
    low_y: Tensor,
    span_y: Tensor,
    hydrodynamic: Tensor | None = None,
    zones: Tensor | None = None,
    bragg_damping: Tensor | None = None,
) -> Tensor:
    """sigma0 (B, rows, n) with the facets' returns read off their table, then mixed (``mixed_nrcs``).

    The returns are read by bilinear interpolation of their logarithm, which the tilt makes
    nearly linear in the slope; a slope outside the table's span reads its edge.

    Args:
        slope_x, slope_y: the sea's slopes (B, rows, n).
        log_table: ln of the returns on the nodes (B, C, N, N), C = 1, or 2 with breaking zones
            (ln r sigma_wb second); the first axis is slope_x's.
        low_x, span_x, low_y, span_y: the lowest slope and the span of each axis's nodes (B, 1, 1).
        hydrodynamic, zones, bragg_damping: as ``mixed_nrcs`` takes them, or None.
    """
    # grid_sample's (x, y) read the table's last and first axes.
    axes = [
        (slope, *table_places(low, span))
        for slope, low, span in ((slope_y, low_y, span_y), (slope_x, low_x, span_x))
    ]
    tracked = torch.is_grad_enabled() and any(
        t.requires_grad for t in (slope_x, slope_y, low_x, span_x, low_y, span_y)
    )
    if torch.compiler.is_compiling() or tracked:
        # Inductor writes the interleaved pairs in one fused pass; Dynamo cannot trace the
        # strided out= below, and would run this whole function eagerly; autograd refuses it.
        where = torch.stack([torch.addcmul(offset, slope, scale) for slope, offset, scale in axes], -1)
    else:
        # One pass per axis straight into the interleaved pairs: a third of the time of
        # three passes and a stack.
        where = slope_x.new_empty((*slope_x.shape, 2))
        for axis, (slope, offset, scale) in enumerate(axes):
            torch.addcmul(offset, slope, scale, out=where[..., axis])
    parts = tuple(read_table(log_table, where).exp().unbind(1))
    return mixed_nrcs(parts, zones, bragg_damping, hydrodynamic)


__all__ = ["mixed_nrcs", "nrcs_from_table", "read_table", "table_places"]
