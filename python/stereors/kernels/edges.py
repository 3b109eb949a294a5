"""Sobel edges of a gray image, as MATLAB's ``edge(I, 'sobel')`` (the tool "Grid-Edge-Depth Map Building" used)."""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from .validate import image_u8, real

__all__ = ["sobel_edges"]


def sobel_edges(image: np.ndarray, *, threshold: float | None = None) -> np.ndarray:
    """Binary edge mask from the Sobel gradient magnitude, with thinning.

    The gradient is MATLAB's: the image scaled to [0, 1], the Sobel kernels divided by 8,
    replicated borders, so a ``threshold`` from MATLAB's ``edge(I, 'sobel', T)`` means the
    same here (gradient magnitude, 1 = the largest possible step over a pixel). With no
    threshold the cutoff on the squared magnitude is 4x its mean over the image (MATLAB's
    default). Thinning keeps a pixel only where it is a maximum across the edge: across the
    row where |gx| >= |gy| (greater than the left neighbour, at least the right one), across
    the column where |gy| >= |gx| (greater than the one above, at least the one below).

    Differences from MATLAB: none known in the rule; MATLAB works in floating point, this in
    exact integers, so pixels lying exactly on the cutoff may differ.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 gray (H, W) or (H, W, 1), or BGR / BGRA (converted as cv2.cvtColor does,
        :func:`stereors.kernels.gray.gray_u8`).
    threshold : float, optional
        Gradient-magnitude threshold >= 0 in MATLAB's units; ``None`` for the automatic one.

    Returns
    -------
    numpy.ndarray
        bool (H, W) edge mask.

    Examples
    --------
    >>> img = np.zeros((6, 16), dtype=np.uint8); img[:, 8:] = 200
    >>> np.flatnonzero(sobel_edges(img)[2])
    array([7])
    """
    img = image_u8(image, "image")
    t = None
    if threshold is not None:
        t = real(threshold, "threshold")
        if not math.isfinite(t) or t < 0:
            raise ValueError(f"threshold must be a finite number >= 0 or None, got {t}")
    return _core.sobel_edges(img, t)
