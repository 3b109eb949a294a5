"""GED cell values that hold on real scenes: a robust low percentile of each cell's edge
depths, and which cells the matcher's search can reach at all.

The paper's plain cell minimum (seed 000) takes the nearest edge depth of a cell, so one
mismatched pixel decides the cell; on real pairs (Middlebury, ETH3D, KITTI, see
bench/accuracy_real.py) that makes the worst cells 23-85 % off. The cell value here is the
``percentile``-th percentile of the cell's measured edge depths, never below the
``min_pixels``-th smallest: the nearest surface still decides the cell as long as it shows a
percent of the cell's edges, and isolated wrong pixels do not. Depths in metres.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels.validate import array_2d, positive_int, real

__all__ = ["cell_low_percentile", "search_reach"]


def _splits(n: int, parts: int) -> np.ndarray:
    # numpy.array_split's cells (the first ones one pixel longer), as grid_reduce splits them.
    sizes = np.full(parts, n // parts) + (np.arange(parts) < n % parts)
    return np.concatenate([[0], np.cumsum(sizes)])


def cell_low_percentile(
    edge_depth: np.ndarray,
    rows: int = 5,
    cols: int = 5,
    *,
    percentile: float = 1.0,
    min_pixels: int = 1,
    far: float = 5.0,
) -> np.ndarray:
    """Per cell, the ``percentile``-th percentile of the edge depths nearer than ``far``.

    Of a cell's ``n`` edge pixels with a depth below ``far``, the value is the k-th smallest
    with ``k = max(min_pixels, ceil(percentile / 100 * n))``; a cell with fewer than
    ``min_pixels`` such pixels gets ``far``.

    Parameters
    ----------
    edge_depth : numpy.ndarray
        float32 (H, W) edge-depth image (:func:`stereors.edge_depth`): metres on edge pixels,
        ``far`` (or anything not finite) elsewhere.
    rows, cols : int
        Grid size; cells split as ``numpy.array_split`` does.
    percentile : float
        0 to 100; 0 is the ``min_pixels``-th smallest edge depth.
    min_pixels : int
        The fewest edge pixels that make an obstacle.
    far : float
        The "nothing found" value, metres.

    Returns
    -------
    numpy.ndarray
        float64 (rows, cols), metres.

    Examples
    --------
    >>> ed = np.full((2, 200), 5.0, dtype=np.float32)
    >>> ed[0, :100] = np.linspace(1.0, 2.0, 100); ed[1, 0] = 0.2  # one outlier
    >>> cell_low_percentile(ed, 1, 1, percentile=1.0, min_pixels=2, far=5.0).round(3)
    array([[1.]])
    """
    ed = array_2d(edge_depth, "edge_depth", (np.float32, np.float64))
    r, c = positive_int(rows, "rows"), positive_int(cols, "cols")
    if r > ed.shape[0] or c > ed.shape[1]:
        raise ValueError(f"a {r} x {c} grid does not fit in an edge_depth image of shape {ed.shape}")
    p = real(percentile, "percentile")
    if not 0 <= p <= 100:
        raise ValueError(f"percentile must be from 0 to 100, got {p}")
    k_min = positive_int(min_pixels, "min_pixels")
    f = real(far, "far")
    if math.isnan(f):
        raise ValueError("far must not be NaN")
    ys, xs = _splits(ed.shape[0], r), _splits(ed.shape[1], c)
    out = np.full((r, c), f, dtype=np.float64)
    for i in range(r):
        band = ed[ys[i] : ys[i + 1]]
        for j in range(c):
            cell = band[:, xs[j] : xs[j + 1]]
            v = cell[np.isfinite(cell) & (cell < f)]
            k = max(k_min, math.ceil(p / 100.0 * v.size))
            if v.size >= k:
                out[i, j] = float(np.partition(v, k - 1)[k - 1])
    return out


def search_reach(width: int, cols: int, *, num_disparities: int, block_size: int, reference: str) -> np.ndarray:
    """Which of ``cols`` grid columns the matcher's search reaches: bool (cols,).

    In the left view the first ``num_disparities + block_size // 2`` image columns have no
    partner for the whole search in the right image (for the right view, the last ones); a
    grid column is reached when at least half of its pixels lie outside that strip.

    Examples
    --------
    >>> search_reach(320, 5, num_disparities=48, block_size=25, reference="left")
    array([False,  True,  True,  True,  True])
    """
    w, c = positive_int(width, "width"), positive_int(cols, "cols")
    blind = positive_int(num_disparities, "num_disparities") + positive_int(block_size, "block_size") // 2
    if reference not in ("left", "right"):
        raise ValueError(f"reference must be 'left' or 'right', got {reference!r}")
    xs = _splits(w, c)
    if reference == "left":
        seen = [max(0, xs[j + 1] - max(xs[j], blind)) for j in range(c)]
    else:
        seen = [max(0, min(xs[j + 1], w - blind) - xs[j]) for j in range(c)]
    return np.asarray(seen) / np.diff(xs) >= 0.5
