"""Depth and 3-D points from disparity.

Depth Z = f * B / (d + doffs) is in the unit of the baseline (metres by convention); d is in
pixels and doffs, the x-difference of the principal points (0 unless a :class:`StereoRig`
says otherwise), too.
Points from :func:`reproject_image_to_3d` are in the left camera frame (x right, y down,
z forward), in the unit of the baseline encoded in Q.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from .. import _core
from ..errors import StereoError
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


# cv2's ddepth codes for the output of reprojectImageTo3D (CV_16S, CV_32S, CV_32F).
_DDEPTHS = {-1: np.float32, 3: np.int16, 4: np.int32, 5: np.float32}
# cv2's saturate_cast<int>(float) clamps to the largest float below 2**31 (NaN too).
_INT32_TOP = 2147483520.0


def reproject_image_to_3d(
    disparity: np.ndarray,
    Q: Any,
    _3dImage: np.ndarray | None = None,  # noqa: N803 (cv2's argument names)
    handleMissingValues: Any = None,  # noqa: N803
    ddepth: Any = -1,
    *,
    handle_missing_values: bool | None = None,
) -> np.ndarray:
    """3-D point per pixel, with the same numbers as ``cv2.reprojectImageTo3D``.

    ``[X Y Z W] = Q @ [x y d 1]`` and the point is ``(X/W, Y/W, Z/W)``. Integer disparity is
    used as it is, without scaling (divide cv2's x16 maps by 16 first, as with cv2). cv2's
    call forms work unchanged: ``(disparity, Q, None, True)``, ``handleMissingValues=``,
    ``ddepth=`` and an output array to fill.

    Parameters
    ----------
    disparity : numpy.ndarray
        (H, W) or (H, W, 1) disparity in pixels, float32, int16, uint8 or int32 (the dtypes
        cv2 accepts); a 1-D map of W values is one row, as in cv2.
    Q : array_like or StereoRig
        4x4 disparity-to-depth matrix (``cv2.stereoRectify``'s Q) or a rig.
    _3dImage : numpy.ndarray, optional
        cv2's output argument: an (H, W, 3) array of the result's dtype is filled in place
        and returned; any other array is left untouched and a new one is returned.
    handleMissingValues : bool, optional
        cv2's name of ``handle_missing_values`` (ints are taken as cv2 takes them).
    ddepth : int
        Output depth as cv2's codes: -1 or ``cv2.CV_32F`` (float32), ``cv2.CV_16S`` (int16),
        ``cv2.CV_32S`` (int32); integer outputs are rounded half to even and saturated as cv2
        does.
    handle_missing_values : bool
        As cv2: pixels whose disparity equals the map's minimum get Z = 10000.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) points in the unit of the baseline ((1, W, 3) for a 1-D map), float32
        unless ``ddepth`` says otherwise.

    Examples
    --------
    >>> q = np.array([[1, 0, 0, -1], [0, 1, 0, -1], [0, 0, 0, 100], [0, 0, 0.5, 0]], float)
    >>> reproject_image_to_3d(np.array([[2.0, 4.0]], np.float32), q)
    array([[[ -1. ,  -1. , 100. ],
            [  0. ,  -0.5,  50. ]]], dtype=float32)
    """
    from ..rig import StereoRig

    if isinstance(disparity, np.ndarray) and disparity.ndim == 1:
        disparity = disparity.reshape(1, -1)
    disp = array_2d(disparity, "disparity", (np.float32, np.int16, np.uint8, np.int32), allow_channel=True)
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
    missing = _missing_flag(handleMissingValues, handle_missing_values)
    out_type = _out_type(ddepth)
    points = _core.reproject_image_to_3d(disp, q.tolist(), missing)
    result = points if out_type is np.float32 else _saturate(points, out_type)
    if isinstance(_3dImage, np.ndarray) and _3dImage.shape == result.shape and _3dImage.dtype == result.dtype:
        if _3dImage.flags.writeable:
            _3dImage[...] = result
            return _3dImage
    return result


def _missing_flag(cv_value: Any, value: bool | None) -> bool:
    """handle_missing_values from either spelling (both given: they must agree)."""
    ours = None if value is None else flag(value, "handle_missing_values")
    theirs = None
    if cv_value is not None:
        if not isinstance(cv_value, (numbers.Integral, np.bool_)):
            raise TypeError(f"handleMissingValues must be a bool, got {type(cv_value).__name__}")
        theirs = bool(cv_value)
    if ours is not None and theirs is not None and ours != theirs:
        raise ValueError("handleMissingValues and handle_missing_values disagree; give one of them")
    return bool(ours if ours is not None else theirs)


def _out_type(ddepth: Any) -> type:
    if isinstance(ddepth, (bool, np.bool_)) or not isinstance(ddepth, numbers.Integral):
        raise TypeError(
            f"ddepth must be an int (-1, cv2.CV_16S, cv2.CV_32S or cv2.CV_32F), got {type(ddepth).__name__}"
        )
    if int(ddepth) not in _DDEPTHS:
        raise StereoError(
            "(-215:Assertion failed) dtype == CV_16SC3 || dtype == CV_32SC3 || dtype == CV_32FC3 in function "
            f"'reprojectImageTo3D' (ddepth {int(ddepth)}; -1, 3 = CV_16S, 4 = CV_32S or 5 = CV_32F expected)"
        )
    return _DDEPTHS[int(ddepth)]


def _saturate(points: np.ndarray, dtype: type) -> np.ndarray:
    """cv2's saturate_cast from float: round half to even, clamp to the type (NaN to the top)."""
    info = np.iinfo(dtype)
    top = _INT32_TOP if dtype is np.int32 else float(info.max)
    clamped = np.clip(np.nan_to_num(points.astype(np.float64), nan=top), float(info.min), top)
    return np.rint(clamped).astype(dtype)
