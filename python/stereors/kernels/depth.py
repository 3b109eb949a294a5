"""Depth and 3-D points from disparity.

Depth Z = f * B / (d + doffs) is in the unit of the baseline (metres by convention); d is in
pixels and doffs, the x-difference of the principal points (0 unless a :class:`StereoRig`
says otherwise), too.
Points from :func:`reproject_image_to_3d` are in the left camera frame (x right, y down,
z forward), in the unit of the baseline encoded in Q.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core
from ..rig import focal_and_baseline
from .validate import array_2d, flag, positive_finite, real

__all__ = ["disparity_to_depth", "reproject_image_to_3d"]


def disparity_to_depth(
    disparity: np.ndarray,
    focal_px: Any,
    baseline: float | None = None,
    *,
    invalid: float = np.inf,
    scale: float | None = None,
) -> np.ndarray:
    """Depth map Z = f * B / (d + doffs).

    Parameters
    ----------
    disparity : numpy.ndarray
        (H, W) float32 disparity in pixels, or cv2-style int16 fixed point with ``scale=16``
        (also uint8/int32 with an explicit ``scale``).
    focal_px : float or StereoRig
        Focal length in pixels, or a :class:`~stereors.StereoRig` (then leave out ``baseline``;
        its ``doffs`` is honoured, 0 with two numbers).
    baseline : float
        Baseline in metres (the depth comes out in the same unit).
    invalid : float
        Value written where d <= 0, d + doffs <= 0 or d is NaN (default ``inf``).
    scale : float, optional
        Raw disparity units per pixel; required for integer disparity maps (16 for
        cv2.StereoBM/StereoSGBM output), 1 by default for float32.

    Returns
    -------
    numpy.ndarray
        float32 (H, W) depth, in the unit of ``baseline``. Computed in float32 as
        ``(f * B * scale) / (raw + doffs * scale)``: within 2 ulp (about 2.4e-7 relative) of
        the exact value when doffs = 0, a few ulp otherwise.

    Examples
    --------
    >>> d = np.array([[10.0, 0.0]], dtype=np.float32)
    >>> disparity_to_depth(d, 428.0, 0.07).round(4)
    array([[2.996,   inf]], dtype=float32)
    >>> disparity_to_depth(np.array([[160]], dtype=np.int16), 428.0, 0.07, scale=16).round(4)
    array([[2.996]], dtype=float32)
    >>> from stereors import StereoRig
    >>> rig = StereoRig(428.0, 0.07, 160.0, 120.0, 320, 240, doffs=2.0)
    >>> disparity_to_depth(np.array([[8.0]], dtype=np.float32), rig).round(4)  # f B / (8 + 2)
    array([[2.996]], dtype=float32)
    """
    disp = array_2d(disparity, "disparity", (np.float32, np.int16, np.uint8, np.int32))
    f, b = focal_and_baseline(focal_px, baseline)
    doffs = getattr(focal_px, "doffs", 0.0)
    if scale is None:
        if disp.dtype != np.float32:
            raise ValueError(f"scale is required for {disp.dtype} disparity (16 for cv2 StereoBM/StereoSGBM output)")
        scale = 1.0
    s = positive_finite(scale, "scale")
    inv = real(invalid, "invalid")
    return _core.disparity_to_depth(disp, f, b, s, inv, doffs)


def reproject_image_to_3d(disparity: np.ndarray, Q: Any, *, handle_missing_values: bool = False) -> np.ndarray:
    """3-D point per pixel, with the same numbers as ``cv2.reprojectImageTo3D``.

    ``[X Y Z W] = Q @ [x y d 1]`` and the point is ``(X/W, Y/W, Z/W)``. Integer disparity is
    used as it is, without scaling (divide cv2's x16 maps by 16 first, as with cv2).

    Parameters
    ----------
    disparity : numpy.ndarray
        (H, W) disparity, float32, int16, uint8 or int32 (the dtypes cv2 accepts).
    Q : array_like or StereoRig
        4x4 disparity-to-depth matrix (``cv2.stereoRectify``'s Q) or a rig.
    handle_missing_values : bool
        As cv2: pixels whose disparity equals the map's minimum get Z = 10000.

    Returns
    -------
    numpy.ndarray
        float32 (H, W, 3) points in the unit of the baseline.
    """
    from ..rig import StereoRig

    disp = array_2d(disparity, "disparity", (np.float32, np.int16, np.uint8, np.int32))
    if isinstance(Q, StereoRig):
        Q = Q.Q
    if not isinstance(Q, (np.ndarray, list, tuple)):
        raise TypeError(f"Q must be a 4x4 array or a StereoRig, got {type(Q).__name__}")
    try:
        q = np.asarray(Q, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"Q must be a 4x4 array of numbers: {exc}") from None
    if q.shape != (4, 4):
        raise ValueError(f"Q must be a 4x4 matrix, got shape {q.shape}")
    return _core.reproject_image_to_3d(disp, q.tolist(), flag(handle_missing_values, "handle_missing_values"))
