"""Which stereo matcher the measurement applications use, and how it is run.

The applications (:mod:`stereors.gap`, :mod:`stereors.objects`, :mod:`stereors.terrain`) take
a ``matcher`` argument and turn it into one function ``(left, right) -> disparity`` with
:func:`resolve_matcher`. Disparity is float32 in pixels, NaN where the matcher found none.

A matcher is any of:

* ``None`` or ``"sgbm"``: ``cv2.StereoSGBM`` (full 8-path mode, P1 = 8 b^2, P2 = 32 b^2,
  uniqueness 5, speckle filter), seed 001's choice;
* ``"bm"``: ``cv2.StereoBM``; ``"sad"``: :func:`stereors.sad_disparity` with sub-pixel
  refinement (seed 000);
* an object with a cv2-style ``compute(left, right)`` method (``cv2.StereoBM``,
  ``cv2.StereoSGBM`` and the stereors drop-ins): int16 output is read as 1/16 pixel;
* a callable ``f(left, right)`` returning disparity in pixels (float; values <= 0 or NaN
  are invalid).
"""

from __future__ import annotations

from typing import Any, Callable, Union

import cv2
import numpy as np

from ._validate import image_u8, positive_int, same_shape
from .disparity import sad_disparity
from .subpixel import refine_disparity

__all__ = ["Matcher", "MATCHER_NAMES", "resolve_matcher", "compute_disparity"]

Matcher = Union[None, str, Callable[[np.ndarray, np.ndarray], np.ndarray], Any]
DisparityFn = Callable[[np.ndarray, np.ndarray], np.ndarray]
MATCHER_NAMES = ("sgbm", "bm", "sad")

_CV2_SCALE = 16.0  # cv2 matchers return disparity in 1/16 pixel


def _cv2_matcher(name: str, num_disparities: int, block_size: int) -> Any:
    if name == "bm":
        bm = cv2.StereoBM.create(numDisparities=num_disparities, blockSize=max(5, block_size | 1))
        bm.setUniquenessRatio(10)
        bm.setSpeckleWindowSize(50)
        bm.setSpeckleRange(2)
        return bm
    b = block_size
    return cv2.StereoSGBM.create(
        minDisparity=0, numDisparities=num_disparities, blockSize=b, P1=8 * b * b, P2=32 * b * b,
        disp12MaxDiff=1, uniquenessRatio=5, speckleWindowSize=50, speckleRange=2,
        mode=cv2.STEREO_SGBM_MODE_HH,
    )


def _from_compute(matcher: Any) -> DisparityFn:
    def run(left: np.ndarray, right: np.ndarray) -> np.ndarray:
        raw = np.asarray(matcher.compute(left, right))
        d = raw.astype(np.float32) / _CV2_SCALE if raw.dtype == np.int16 else raw.astype(np.float32)
        return _clean(d, left.shape)

    return run


def _clean(d: Any, shape: tuple[int, ...]) -> np.ndarray:
    d = np.asarray(d, dtype=np.float32)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[:, :, 0]
    if d.shape != shape:
        raise ValueError(f"matcher must return a disparity map of shape {shape}, got {d.shape}")
    # cv2 marks invalid pixels with minDisparity - 1; zero disparity has no finite depth.
    return np.where(np.isfinite(d) & (d > 0), d, np.nan).astype(np.float32)


def resolve_matcher(
    matcher: Matcher, *, num_disparities: int = 64, block_size: int = 5, refine: bool = False
) -> DisparityFn:
    """The function ``(left, right) -> float32 disparity (pixels, NaN invalid)`` for ``matcher``.

    Parameters
    ----------
    matcher : None, str, cv2-style matcher or callable
        See the module docstring.
    num_disparities : int
        Disparities searched by the named matchers (rounded up to a multiple of 16), pixels.
    block_size : int
        Odd window side of the named matchers, pixels.
    refine : bool
        Refine the matcher's output with :func:`stereors.subpixel.refine_disparity`
        (removes the pull towards whole pixels; about as costly as SGBM itself).

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> right = rng.integers(0, 256, (60, 120), dtype=np.uint8)
    >>> left = np.roll(right, 7, axis=1)
    >>> d = resolve_matcher("sgbm", num_disparities=16)(left, right)
    >>> float(np.nanmedian(d))
    7.0
    """
    if not isinstance(refine, bool):
        raise TypeError(f"refine must be a bool, got {type(refine).__name__}")
    fn = _resolve(matcher, num_disparities, block_size)
    if not refine:
        return fn
    return lambda left, right: refine_disparity(left, right, fn(left, right))


def _resolve(matcher: Matcher, num_disparities: int, block_size: int) -> DisparityFn:
    n = positive_int(num_disparities, "num_disparities")
    n = -(-n // 16) * 16
    b = positive_int(block_size, "block_size")
    if b % 2 == 0:
        raise ValueError(f"block_size must be odd, got {b}")
    if matcher is None or isinstance(matcher, str):
        name = "sgbm" if matcher is None else matcher.lower()
        if name not in MATCHER_NAMES:
            raise ValueError(f"matcher must be one of {MATCHER_NAMES}, a cv2-style matcher or a callable, got {matcher!r}")
        if name == "sad":
            return lambda left, right: _clean(
                sad_disparity(left, right, num_disparities=n, block_size=max(b, 5), subpixel=True), left.shape
            )
        return _from_compute(_cv2_matcher(name, n, b))
    if hasattr(matcher, "compute") and callable(matcher.compute):
        return _from_compute(matcher)
    if callable(matcher):
        return lambda left, right: _clean(matcher(left, right), left.shape)
    raise TypeError(
        f"matcher must be None, a name in {MATCHER_NAMES}, an object with compute(left, right) "
        f"or a callable, got {type(matcher).__name__}"
    )


def compute_disparity(left: Any, right: Any, matcher: Matcher = None, **options: Any) -> np.ndarray:
    """Disparity of a rectified pair (float32 pixels, NaN invalid) with ``matcher``.

    ``left`` and ``right`` are uint8 gray (H, W) images of equal shape; ``options`` go to
    :func:`resolve_matcher`.
    """
    left = image_u8(left, "left")
    right = image_u8(right, "right")
    same_shape(left, "left", right, "right")
    return resolve_matcher(matcher, **options)(left, right)
