"""Bicubic reads as a sparse matrix: many fields read at the same points for the cost of one.

``torch.nn.functional.grid_sample`` (bicubic) works out the sixteen weights of every point
once per channel, in the fields' dtype. Here they are worked out once, from float64
positions, as the rows of a sparse (CSR) matrix W, and every field is read at once by the
product W X, X holding one field per column (docs/physics.md §3.6). The kernel is Keys' cubic
convolution with a = -0.75 (Keys 1981, IEEE Trans. ASSP 29(6)), grid_sample's, so the two
agree to float rounding (tested).
"""

import warnings

import torch
from torch import Tensor

KEYS_A = -0.75
"""The cubic convolution's free parameter, as image software and ``grid_sample`` take it."""


def keys_cubic_weights(fraction: Tensor) -> Tensor:
    """(4, ...) weights of the taps at -1, 0, 1, 2 of a point ``fraction`` in [0, 1) past tap 0.

    Keys' kernel: (a + 2)|x|^3 - (a + 3)|x|^2 + 1 for |x| <= 1, and
    a (|x|^3 - 5|x|^2 + 8|x| - 4) for 1 < |x| < 2, which at the outer taps reduces to
    a f g^2 and a g f^2 with g = 1 - f. The four weights sum to 1.
    """
    f, g = fraction, 1.0 - fraction
    a = KEYS_A
    inner = [x.mul(a + 2.0).sub_(a + 3.0).mul_(x).mul_(x).add_(1.0) for x in (f, g)]
    return torch.stack((f.mul(a).mul_(g).mul_(g), inner[0], inner[1], g.mul(a).mul_(f).mul_(f)))


def bicubic_sampling_matrix(rows: Tensor, cols: Tensor, shape: tuple[int, int], dtype: torch.dtype) -> Tensor:
    """(P, H W) sparse CSR matrix whose row p reads a flattened (H, W) field at (rows[p], cols[p]).

    Equal to ``grid_sample`` bicubic with ``align_corners=True`` and zero padding (taps off the
    field weigh 0). The positions stay in their own precision (float64, as the rotated wakes
    give them) until the fractions are taken, so float32 weights carry no float32 position
    error: that is ``grid_sample``'s in float32, about 1e-5 cells at 400 cells from the origin.

    Args:
        rows, cols: (P,) or any shape of P points, in index units of the field (0 to H - 1, W - 1).
        shape: (H, W) of the fields read.
        dtype: of the weights, the fields' dtype.
    """
    height, width = shape
    if height * width >= 2**31 or 16 * rows.numel() >= 2**31:
        raise ValueError(f"a {height} x {width} field read at {rows.numel()} points is past int32 indices")
    taps = torch.arange(-1, 3, dtype=torch.int32, device=rows.device)
    low_row, low_col = rows.reshape(-1).floor(), cols.reshape(-1).floor()
    row_weights = keys_cubic_weights((rows.reshape(-1) - low_row).to(dtype))
    col_weights = keys_cubic_weights((cols.reshape(-1) - low_col).to(dtype))
    inside = bool(low_row.min() >= 1 and low_row.max() <= height - 3) and bool(
        low_col.min() >= 1 and low_col.max() <= width - 3
    )
    count = row_weights.shape[1]
    if inside:
        # One base index per point and a fixed offset per tap: one pass over the indices.
        base = torch.addcmul(low_col, low_row, torch.tensor(float(width), dtype=low_row.dtype))
        offsets = (taps[:, None] * width + taps[None, :]).reshape(-1)
        columns = (base.to(torch.int32)[:, None] + offsets).reshape(-1)
    else:
        tap_rows = low_row.to(torch.int32)[None] + taps[:, None]
        tap_cols = low_col.to(torch.int32)[None] + taps[:, None]
        row_weights = row_weights * ((tap_rows >= 0) & (tap_rows < height))
        col_weights = col_weights * ((tap_cols >= 0) & (tap_cols < width))
        tap_rows, tap_cols = tap_rows.clamp(0, height - 1), tap_cols.clamp(0, width - 1)
        columns = (tap_rows.T[:, :, None] * width + tap_cols.T[:, None, :]).reshape(-1)
    values = _outer_rows(row_weights, col_weights)
    starts = torch.arange(0, 16 * count + 1, 16, dtype=torch.int32, device=rows.device)
    with warnings.catch_warnings():
        # torch calls its sparse CSR layout beta; the product used here is long established.
        warnings.filterwarnings("ignore", message="Sparse CSR tensor support", category=UserWarning)
        return torch.sparse_csr_tensor(
            starts, columns, values, (count, height * width), check_invariants=False
        )


def _outer_rows(row_weights: Tensor, col_weights: Tensor) -> Tensor:
    """(P 16,) the products row_weights[i, p] col_weights[j, p], ordered by p, then i, then j.

    Each factor is spread over the sixteen taps by a product with a 0/1 matrix: a broadcast
    product over dims of four is about twice as slow on the CPU.
    """
    pick = torch.eye(4, dtype=row_weights.dtype, device=row_weights.device)
    spread_rows = pick.repeat_interleave(4, dim=1)  # (4, 16): tap 4 i + j takes row i
    spread_cols = pick.repeat(1, 4)  # and column j
    return torch.mm(row_weights.T, spread_rows).mul_(torch.mm(col_weights.T, spread_cols)).reshape(-1)
