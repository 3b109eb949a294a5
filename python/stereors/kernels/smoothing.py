"""Vyroubalová's disparity clean-up: bilateral pre-smoothing of the pair and an edge-aware
weighted-least-squares post-filter of the disparity (the fast global smoother that
cv2.ximgproc's DisparityWLSFilter uses), guided by the left image.

Disparities are float32 pixels with NaN for invalid; images are uint8.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .. import _core
from .validate import array_2d, image_u8, integer, positive_finite, real, same_shape

__all__ = ["wls_filter", "bilateral_smooth"]


def _gray_guide(guide: np.ndarray) -> np.ndarray:
    return image_u8(guide, "guide")  # gray, BGR or BGRA (gray_u8's rule)


def wls_filter(
    disparity: np.ndarray,
    guide: np.ndarray,
    *,
    lam: float = 8000.0,
    sigma_color: float = 1.5,
    iterations: int = 3,
    attenuation: float = 0.25,
) -> np.ndarray:
    """Edge-aware smoothing of a disparity map that fills its holes along the guide's edges.

    Solves, by alternating exact 1-D solves along rows and columns (Min et al. 2014, the
    solver of cv2.ximgproc's DisparityWLSFilter), the weighted least-squares problem that
    keeps the output close to the valid disparities and smooth wherever the guide image is
    smooth: neighbours p, q are tied with weight ``lam * exp(-|g_p - g_q| / sigma_color)``.
    Invalid pixels carry no weight (the map is filtered as ``smooth(c * d) / smooth(c)`` with
    confidence c = 1 on valid pixels, 0 on invalid ones), so holes are filled from the
    disparities on the same side of the guide's edges. ``lam`` is divided by 1/``attenuation``
    after each of the ``iterations`` row + column passes (cv2's schedule).

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) disparity in pixels, NaN (or inf) where invalid. For cv2's int16
        output use ``raw.astype(np.float32) / 16`` with ``raw < min_disparity * 16`` set to NaN.
    guide : numpy.ndarray
        uint8 (H, W) gray or (H, W, 3) BGR image the disparity belongs to (the left view).
    lam : float
        Smoothness weight >= 0 (cv2's default 8000); 0 returns the input with holes kept.
    sigma_color : float
        Guide-intensity scale of the edge weights, 0..255 units (> 0; cv2's default 1.5).
    iterations : int
        Row + column passes, 1 to 100.
    attenuation : float
        Factor on ``lam`` after each pass, in (0, 1].

    Returns
    -------
    numpy.ndarray
        float32 (H, W) disparity in pixels; NaN only where no valid disparity is reachable
        (smoothed confidence below 1e-3), e.g. everywhere when the input has no valid pixel.

    Examples
    --------
    >>> d = np.full((8, 8), 4.0, np.float32); d[3, 3] = np.nan
    >>> g = np.zeros((8, 8), np.uint8)
    >>> float(wls_filter(d, g)[3, 3])
    4.0
    """
    d = array_2d(disparity, "disparity", (np.float32,))
    g = _gray_guide(guide)
    same_shape(d, "disparity", g, "guide")
    lam_v = real(lam, "lam")
    if not math.isfinite(lam_v) or lam_v < 0:
        raise ValueError(f"lam must be a finite number >= 0, got {lam_v}")
    sigma = positive_finite(sigma_color, "sigma_color")
    n = integer(iterations, "iterations")
    if not 1 <= n <= 100:
        raise ValueError(f"iterations must be from 1 to 100, got {n}")
    att = positive_finite(attenuation, "attenuation")
    if att > 1:
        raise ValueError(f"attenuation must be in (0, 1], got {att}")
    return _core.wls_filter(d, g, lam_v, sigma, n, att)


def bilateral_smooth(
    image: np.ndarray, *, diameter: int = 5, sigma_color: float = 25.0, sigma_space: float = 5.0
) -> np.ndarray:
    """Edge-preserving smoothing of one image of the pair before matching (cv2.bilateralFilter).

    Parameters
    ----------
    image : numpy.ndarray
        uint8 (H, W) gray or (H, W, 3) BGR image.
    diameter : int
        Neighbourhood diameter in pixels, 1 to 31.
    sigma_color, sigma_space : float
        Intensity (0..255 units) and spatial (pixels) scales, > 0.

    Returns
    -------
    numpy.ndarray
        uint8 image of the same shape.

    Examples
    --------
    >>> img = np.zeros((10, 10), np.uint8); img[:, 5:] = 200
    >>> out = bilateral_smooth(img)
    >>> int(out[5, 0]), int(out[5, 9])
    (0, 200)
    """
    if isinstance(image, np.ndarray) and image.ndim == 3 and image.shape[2] == 3:
        if image.dtype != np.uint8:
            raise TypeError(f"image must have dtype uint8, got {image.dtype}")
        img = image
    else:
        img = image_u8(image, "image")
    dia = integer(diameter, "diameter")
    if not 1 <= dia <= 31:
        raise ValueError(f"diameter must be from 1 to 31 pixels, got {dia}")
    sc = positive_finite(sigma_color, "sigma_color")
    ss = positive_finite(sigma_space, "sigma_space")
    return cv2.bilateralFilter(np.ascontiguousarray(img), dia, sc, ss)
