"""The GED grid: edge-depth substitution and per-cell reductions (metres in, metres out).

References
----------
"Grid-Edge-Depth Map Building Employing SAD with Sobel Edge Detector" (the GED map).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from .validate import array_2d, positive_int, real, same_shape

__all__ = ["edge_depth", "grid_reduce", "REDUCTIONS"]

REDUCTIONS = ("min", "max", "mean", "count_finite")


def edge_depth(depth: np.ndarray, edges: np.ndarray, *, far: float = 5.0) -> np.ndarray:
    """Depth on edge pixels, ``far`` elsewhere ("Grid-Edge-Depth Map Building", equation 3).

    Parameters
    ----------
    depth : numpy.ndarray
        float32 (H, W) depth in metres; non-finite values count as no measurement.
    edges : numpy.ndarray
        bool (H, W) edge mask of the reference image, or uint8 with non-zero = edge (as
        cv2.Canny writes).
    far : float
        Value for non-edge pixels and for edge pixels without a finite depth, metres
        (the paper's 500 cm).

    Returns
    -------
    numpy.ndarray
        float32 (H, W).

    Examples
    --------
    >>> z = np.array([[1.5, 2.0], [np.inf, 3.0]], dtype=np.float32)
    >>> e = np.array([[True, False], [True, True]])
    >>> edge_depth(z, e, far=5.0)
    array([[1.5, 5. ],
           [5. , 3. ]], dtype=float32)
    """
    z = array_2d(depth, "depth", (np.float32,))
    e = array_2d(edges, "edges", (np.bool_, np.uint8))
    same_shape(z, "depth", e, "edges")
    f = real(far, "far")
    if math.isnan(f):
        raise ValueError("far must not be NaN")
    # A bool array is a 0/1 byte array: the view costs nothing.
    return _core.edge_depth(z, e.view(np.uint8), f)


def grid_reduce(values: np.ndarray, rows: int = 5, cols: int = 5, *, reduce: str = "min") -> np.ndarray:
    """Reduce an image to a rows x cols grid of cells, ignoring NaN.

    Cells split as ``numpy.array_split`` does: when the size does not divide, the first
    cells are one pixel longer. An all-NaN cell gives NaN (0 for ``count_finite``).

    Parameters
    ----------
    values : numpy.ndarray
        float32 or float64 (H, W) image (e.g. depth in metres).
    rows, cols : int
        Grid size, 1 to H and 1 to W.
    reduce : {"min", "max", "mean", "count_finite"}
        The per-cell reduction; mean sums in float64.

    Returns
    -------
    numpy.ndarray
        float64 (rows, cols); int64 for ``count_finite``.

    Examples
    --------
    >>> grid_reduce(np.arange(12.0).reshape(3, 4), 1, 2)
    array([[0., 2.]])
    """
    v = array_2d(values, "values", (np.float32, np.float64))
    r = positive_int(rows, "rows")
    c = positive_int(cols, "cols")
    if r > v.shape[0]:
        raise ValueError(f"rows must be at most the image height {v.shape[0]}, got {r}")
    if c > v.shape[1]:
        raise ValueError(f"cols must be at most the image width {v.shape[1]}, got {c}")
    if not isinstance(reduce, str):
        raise TypeError(f"reduce must be a str, got {type(reduce).__name__}")
    if reduce not in REDUCTIONS:
        raise ValueError(f"reduce must be one of {REDUCTIONS}, got {reduce!r}")
    out = _core.grid_reduce(v, r, c, reduce)
    return out.astype(np.int64) if reduce == "count_finite" else out
