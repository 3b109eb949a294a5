"""The stereo matchers every pipeline and application can use: one registry of names, and
:func:`resolve_matcher` for anything a user may pass as ``matcher``.

A named matcher takes a rectified uint8 gray pair, ``num_disparities`` and ``block_size`` and
returns the left-view disparity as float32 pixels with NaN where invalid. Built in:

* ``"sgbm"`` - cv2.StereoSGBM, full 8-path mode, P1 = 8 b^2, P2 = 32 b^2, uniqueness 5,
  speckle filter, disp12MaxDiff 1 (seed 001's choice; the measurement applications' default);
* ``"bm"`` - cv2.StereoBM with uniqueness 10 and a speckle filter;
* ``"sad"`` - stereors' SAD block matcher (seed 000), with sub-pixel refinement;
* ``"sad_integer"`` - the same without sub-pixel refinement (the paper's whole pixels);
* ``"stereors_bm"`` - :class:`stereors.StereoBM`, the drop-in with cv2.StereoBM's numbers;
* ``"cv2_bm"`` - cv2.StereoBM (numDisparities rounded up to a multiple of 16, blockSize
  clipped to 5..255);
* ``"stereors_sgbm"`` - :class:`stereors.StereoSGBM` with the settings of ``"cv2_sgbm"``;
* ``"cv2_sgbm"`` - cv2.StereoSGBM, 3-way mode, P1 = 8 b^2, P2 = 32 b^2;
* ``"dense"`` / ``"dense_fast"`` - :class:`stereors.DenseStereo` with the ``quality`` /
  ``fast`` preset (census semi-global matching with hole filling; ``block_size`` unused).

:func:`register_matcher` adds another.
"""

from __future__ import annotations

from typing import Any, Callable, Union

import math

import cv2
import numpy as np

from . import _core
from ._validate import array_2d, image_u8, positive_int, real, same_shape
from .disparity import sad_disparity
from .subpixel import refine_disparity

__all__ = [
    "NamedMatcher",
    "Matcher",
    "MATCHERS",
    "register_matcher",
    "get_matcher",
    "resolve_matcher",
    "compute_disparity",
    "from_cv2_disparity",
    "right_disparity",
    "left_right_check",
    "drop_speckles",
]

NamedMatcher = Callable[[np.ndarray, np.ndarray, int, int], np.ndarray]
# What a user may pass as ``matcher``: None, a registered name, a cv2-style object with
# compute(left, right), or a callable (left, right) -> disparity in pixels.
Matcher = Union[None, str, Callable[[np.ndarray, np.ndarray], np.ndarray], Any]
DisparityFn = Callable[[np.ndarray, np.ndarray], np.ndarray]
_CV2_SCALE = 16.0  # cv2 matchers return disparity in 1/16 pixel


def from_cv2_disparity(raw: np.ndarray, min_disparity: int = 0) -> np.ndarray:
    """cv2's int16 fixed-point disparity (1/16 px) as float32 pixels, NaN where cv2 marked
    the pixel invalid (below ``min_disparity``)."""
    d = raw.astype(np.float32) / 16.0
    d[raw < min_disparity * 16] = np.nan
    return d


def _sad(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    return sad_disparity(left, right, num_disparities=n, block_size=b, subpixel=True)


def _sad_integer(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    return sad_disparity(left, right, num_disparities=n, block_size=b, subpixel=False)


def _cv2_bm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    bm = cv2.StereoBM.create(numDisparities=-(-n // 16) * 16, blockSize=min(255, max(5, b)))
    return from_cv2_disparity(bm.compute(left, right))


def _cv2_sgbm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    sgbm = cv2.StereoSGBM.create(
        minDisparity=0,
        numDisparities=-(-n // 16) * 16,
        blockSize=b,
        P1=8 * b * b,
        P2=32 * b * b,
        mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
    )
    return from_cv2_disparity(sgbm.compute(left, right))


def _stereors_bm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    from .stereo_bm import StereoBM

    bm = StereoBM.create(numDisparities=-(-n // 16) * 16, blockSize=min(255, max(5, b)))
    return from_cv2_disparity(bm.compute(left, right))


def _stereors_sgbm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    from .stereo_sgbm import StereoSGBM

    sgbm = StereoSGBM.create(
        minDisparity=0,
        numDisparities=-(-n // 16) * 16,
        blockSize=b,
        P1=8 * b * b,
        P2=32 * b * b,
        mode=StereoSGBM.MODE_SGBM_3WAY,
    )
    return from_cv2_disparity(sgbm.compute(left, right))


def _cv2_sgbm_filtered(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    sgbm = cv2.StereoSGBM.create(
        minDisparity=0, numDisparities=-(-n // 16) * 16, blockSize=b, P1=8 * b * b, P2=32 * b * b,
        disp12MaxDiff=1, uniquenessRatio=5, speckleWindowSize=50, speckleRange=2,
        mode=cv2.STEREO_SGBM_MODE_HH,
    )
    return from_cv2_disparity(sgbm.compute(left, right))


def _cv2_bm_filtered(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    bm = cv2.StereoBM.create(numDisparities=-(-n // 16) * 16, blockSize=min(255, max(5, b | 1)))
    bm.setUniquenessRatio(10)
    bm.setSpeckleWindowSize(50)
    bm.setSpeckleRange(2)
    return from_cv2_disparity(bm.compute(left, right))


MATCHERS: dict[str, NamedMatcher] = {
    "sgbm": _cv2_sgbm_filtered,
    "bm": _cv2_bm_filtered,
    "sad": _sad,
    "sad_integer": _sad_integer,
    "stereors_bm": _stereors_bm,
    "cv2_bm": _cv2_bm,
    "stereors_sgbm": _stereors_sgbm,
    "cv2_sgbm": _cv2_sgbm,
}


def _register_dense() -> None:
    from .dense import dense_matcher

    MATCHERS["dense"] = dense_matcher("quality")
    MATCHERS["dense_fast"] = dense_matcher("fast")


_register_dense()


def register_matcher(name: str, matcher: NamedMatcher) -> None:
    """Make ``matcher(left, right, num_disparities, block_size) -> float32 disparity`` (NaN
    invalid) available to the pipelines as ``name``."""
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty str, got {name!r}")
    if not callable(matcher):
        raise TypeError(f"matcher must be callable, got {type(matcher).__name__}")
    MATCHERS[name] = matcher


def get_matcher(name: str) -> NamedMatcher:
    if not isinstance(name, str):
        raise TypeError(f"matcher must be a str naming a matcher, got {type(name).__name__}")
    if name not in MATCHERS:
        raise ValueError(f"matcher must be one of {sorted(MATCHERS)}, got {name!r}")
    return MATCHERS[name]


def right_disparity(matcher: NamedMatcher, left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    """The right view's disparity with any left-reference matcher: match the mirrored pair
    (the mirrored right image is the left image of a rig with the same baseline), mirror back."""
    flipped = matcher(np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1]), n, b)
    return np.ascontiguousarray(flipped[:, ::-1])


def left_right_check(left_disparity: np.ndarray, right_disparity: np.ndarray, tolerance: float = 1.0) -> np.ndarray:
    """``left_disparity`` with NaN where it disagrees with the right view's disparity at the
    matched pixel (x - round(d), rounding half away from zero) by more than ``tolerance``
    pixels, or where that pixel is outside the image: occlusions and mismatches, which a
    single view cannot tell from surfaces. Where the right view has no disparity at the
    matched pixel (e.g. the strip at its right border that a block matcher cannot search) the
    left value cannot be checked and is kept. Rust kernel (rust/src/lr_check.rs).

    Both maps are float32 (H, W) pixels with NaN invalid; ``tolerance`` >= 0 pixels.
    """
    left = array_2d(left_disparity, "left_disparity", (np.float32,))
    right = array_2d(right_disparity, "right_disparity", (np.float32,))
    same_shape(left, "left_disparity", right, "right_disparity")
    tol = real(tolerance, "tolerance")
    if not (tol >= 0 and math.isfinite(tol)):
        raise ValueError(f"tolerance must be a finite number of pixels >= 0, got {tol}")
    return _core.left_right_check(left, right, tol)


def drop_speckles(disparity: np.ndarray, max_size: int, max_diff: float) -> np.ndarray:
    """``disparity`` (float32 pixels, NaN invalid) with NaN over each connected blob of at most
    ``max_size`` pixels whose neighbours differ by at most ``max_diff`` pixels within it
    (:func:`stereors.filterSpeckles` on the 1/16-pixel map): isolated patches of a wrong
    disparity."""
    from .disparity_post import filterSpeckles

    raw = np.where(np.isfinite(disparity), np.rint(np.clip(disparity, -2047, 2047) * 16), -32768).astype(np.int16)
    filterSpeckles(raw, -32768, int(max_size), int(round(max_diff * 16)))
    return np.where(raw == -32768, np.float32(np.nan), raw.astype(np.float32) / 16).astype(np.float32)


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
        ``None`` (``"sgbm"``), a name in :data:`MATCHERS`, an object with a cv2-style
        ``compute(left, right)`` (int16 output is read as 1/16 pixel), or a callable
        ``f(left, right)`` returning disparity in pixels (values <= 0 or NaN are invalid).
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
        if name not in MATCHERS:
            raise ValueError(
                f"matcher must be one of {sorted(MATCHERS)}, a cv2-style matcher or a callable, got {matcher!r}"
            )
        named = MATCHERS[name]
        return lambda left, right: _clean(named(left, right, n, b), left.shape)
    if hasattr(matcher, "compute") and callable(matcher.compute):
        return _from_compute(matcher)
    if callable(matcher):
        return lambda left, right: _clean(matcher(left, right), left.shape)
    raise TypeError(
        f"matcher must be None, a name in {sorted(MATCHERS)}, an object with compute(left, right) "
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
