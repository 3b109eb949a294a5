"""Post-processing of disparity maps with cv2's names, arguments and numbers, shared by the
StereoBM (and later StereoSGBM) drop-ins: :func:`filterSpeckles`, :func:`validateDisparity`,
:func:`getValidDisparityROI`, and snake_case aliases.

Disparities are int16 in 1/16 px as cv2's matchers return them (uint8 images are accepted by
filterSpeckles, as in cv2). Both filters work in place and return their input array.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from .. import _core
from .compat import c_int, cv_error, output_layout_ok, rect

__all__ = [
    "filterSpeckles",
    "filter_speckles",
    "getValidDisparityROI",
    "get_valid_disparity_roi",
    "validateDisparity",
    "validate_disparity",
]


def _c_round(value: Any, name: str) -> int:
    """cvRound of a real argument: round half to even."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"Argument '{name}' must be a real number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"Argument '{name}' must be finite, got {v}")
    return round(v)


def _wrap(v: int, signed16: bool) -> int:
    """v cast to int16 (signed16) or uint8 as C does."""
    if signed16:
        v &= 0xFFFF
        return v - 0x10000 if v >= 0x8000 else v
    return v & 0xFF


def _in_out_image(img: Any, name: str, func: str, dtypes: tuple[type, ...], assertion: str) -> np.ndarray:
    """The 2-D view of an in/out image cv2 would modify in place (2-D or (H, W, 1))."""
    if not isinstance(img, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, got {type(img).__name__}")
    if not img.flags.writeable:
        raise cv_error(
            -5, f"{name} marked as output argument, but provided NumPy array marked as readonly", func, type_error=True
        )
    if not output_layout_ok(img):
        raise cv_error(-5, f"Layout of the output array {name} is incompatible with cv::Mat", func, type_error=True)
    single = img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 1)
    if not single or img.dtype.type not in dtypes:
        raise cv_error(
            -215, assertion, func, type_error=True, hint=f"{name} has dtype {img.dtype} and shape {img.shape}"
        )
    return img if img.ndim == 2 else img[:, :, 0]


def filterSpeckles(
    img: np.ndarray, newVal: float, maxSpeckleSize: int, maxDiff: float, buf: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Paint small blobs of similar disparity with ``newVal`` (cv2.filterSpeckles), in place.

    Parameters
    ----------
    img : numpy.ndarray
        int16 disparity (1/16 px for the matchers' output) or uint8 image, (H, W) or (H, W, 1).
        Modified in place.
    newVal : float
        Value painted over speckles, rounded half to even and wrapped to the image type (as cv2).
    maxSpeckleSize : int
        Blobs of at most this many pixels are painted.
    maxDiff : float
        4-neighbours belong to one blob when their values differ by at most this (rounded and
        cast to the image type, as cv2), in the image's units (1/16 px for matcher output).
    buf : numpy.ndarray, optional
        cv2's scratch buffer. The kernel keeps its own scratch memory; ``buf`` is returned as
        cv2 returns it: the same array when it is a (1, N) uint8 row large enough for cv2
        (N >= 13 H W + 64 bytes), otherwise a new zeroed row of that size.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``img`` itself and the buffer, as cv2 returns them.

    Examples
    --------
    >>> d = np.zeros((4, 4), np.int16); d[0, 0] = 80
    >>> filterSpeckles(d, 0, 1, 16)[0][0, 0]
    np.int16(0)
    """
    view = _in_out_image(img, "img", "filterSpeckles", (np.int16, np.uint8), "type == CV_8UC1 || type == CV_16SC1")
    # cv2 casts newVal and maxDiff to the pixel type (a C cast: they wrap).
    signed = view.dtype == np.int16
    nv = _wrap(_c_round(newVal, "newVal"), signed)
    size = c_int(maxSpeckleSize, "maxSpeckleSize")
    diff = _wrap(_c_round(maxDiff, "maxDiff"), signed)
    _core.filter_speckles(view, nv, size, diff)
    return img, _speckle_buffer(buf, view.shape[0] * view.shape[1])


def _speckle_buffer(buf: Any, pixels: int) -> np.ndarray:
    """The scratch row cv2.filterSpeckles hands back: 13 bytes a pixel (a Point2s, an int
    label and a uint8 flag, each rounded up to cv2's alignment) plus 64 bytes of padding."""
    need = 13 * pixels + 64
    if (
        isinstance(buf, np.ndarray)
        and buf.dtype == np.uint8
        and buf.ndim == 2
        and buf.shape[0] == 1
        and buf.shape[1] >= need
        and buf.flags.c_contiguous
        and buf.flags.writeable
    ):
        return buf
    return np.zeros((1, need), np.uint8)


def validateDisparity(
    disparity: np.ndarray, cost: np.ndarray, minDisparity: int, numberOfDisparities: int, disp12MaxDisp: int = 1
) -> np.ndarray:
    """Left-right consistency check of ``disparity`` using its matching ``cost`` (cv2.validateDisparity), in place.

    A pixel becomes ``16 * (minDisparity - 1)`` when the right-image pixels it matched (at
    ``floor`` and ``ceil`` of its disparity) were won by disparities more than ``disp12MaxDisp``
    pixels away.

    Parameters
    ----------
    disparity : numpy.ndarray
        int16 (H, W) or (H, W, 1) disparity in 1/16 px; modified in place.
    cost : numpy.ndarray
        int16 or int32 (H, W) matching cost of each pixel's disparity.
    minDisparity, numberOfDisparities : int
        The search range the disparity came from (pixels).
    disp12MaxDisp : int
        Largest allowed left-right difference, pixels.

    Returns
    -------
    numpy.ndarray
        ``disparity`` itself.

    Examples
    --------
    >>> d = np.array([[-16, -16, 16, 32, -16]], np.int16)
    >>> validateDisparity(d, np.array([[0, 0, 9, 3, 0]], np.int32), 0, 2, 0)
    array([[-16, -16, -16,  32, -16]], dtype=int16)
    """
    md = c_int(minDisparity, "minDisparity")
    nd = c_int(numberOfDisparities, "numberOfDisparities")
    d12 = c_int(disp12MaxDisp, "disp12MaxDisp")
    assertion = (
        "numberOfDisparities > 0 && disp.type() == CV_16S && (costType == CV_16S || costType == CV_32S) "
        "&& disp.size() == cost.size()"
    )
    if not isinstance(cost, np.ndarray):
        raise TypeError(f"cost must be a numpy.ndarray, got {type(cost).__name__}")
    view = _in_out_image(disparity, "disparity", "validateDisparity", (np.int16,), assertion)
    c = cost[:, :, 0] if cost.ndim == 3 and cost.shape[2] == 1 else cost
    if nd <= 0 or c.ndim != 2 or c.dtype.type not in (np.int16, np.int32) or c.shape != view.shape:
        raise cv_error(-215, assertion, "validateDisparity", hint=f"cost has dtype {c.dtype} and shape {c.shape}")
    if not c.dtype.isnative:
        c = c.astype(c.dtype.newbyteorder("="))
    _core.validate_disparity(view, c, md, nd, d12)
    return disparity


def getValidDisparityROI(
    roi1: Any, roi2: Any, minDisparity: int, numberOfDisparities: int, blockSize: int
) -> tuple[int, int, int, int]:
    """The rectangle (x, y, width, height) of the left image where a block matcher's disparity
    is valid, given the valid rectangles of the rectified left (``roi1``) and right (``roi2``)
    images (cv2.getValidDisparityROI); (0, 0, 0, 0) when empty.

    Examples
    --------
    >>> getValidDisparityROI((0, 0, 640, 480), (0, 0, 640, 480), 0, 64, 21)
    (73, 10, 557, 460)
    """
    r1, r2 = rect(roi1, "roi1"), rect(roi2, "roi2")
    args = (
        c_int(minDisparity, "minDisparity"),
        c_int(numberOfDisparities, "numberOfDisparities"),
        c_int(blockSize, "blockSize"),
    )
    x, y, w, h = _core.valid_disparity_roi(r1, r2, *args)
    return (int(x), int(y), int(w), int(h))


filter_speckles = filterSpeckles
validate_disparity = validateDisparity
get_valid_disparity_roi = getValidDisparityROI
