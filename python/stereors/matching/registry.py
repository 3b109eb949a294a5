"""One contract for stereo matchers and one registry of their names.

A **matcher** is any callable ``matcher(left, right) -> disparity``: a rectified uint8 gray
pair in, the left view's disparity out as float32 pixels with NaN where invalid
(:class:`Matcher`). A **factory** builds one from the two settings every pipeline has,
``factory(num_disparities, block_size) -> Matcher``; the built-in factories are the frozen
dataclasses of :mod:`stereors.matching.builtin` (or partials of them), so what they build
pickles and reaches process pools and Dask workers as plain data.

Names are case-insensitive. Built in:

* ``"sgbm"`` - cv2.StereoSGBM, full 8-path mode (MODE_HH), P1 = 8 b², P2 = 32 b²,
  uniqueness 5, speckle filter 50 px / 2 px, disp12MaxDiff 1 (the choice of "Stereo vision in
  modular robots"; the measurement applications' default);
* ``"sgbm_unique"`` - the same with uniqueness 15: a pixel whose best cost is not 15 % below
  every other disparity's is dropped, as on a nearly uniform face, where sensor noise decides
  the winner (the GED of :meth:`stereors.GEDMapper.for_robot`);
* ``"bm"`` - cv2.StereoBM with uniqueness 10 and a speckle filter 50 px / 2 px;
* ``"sad"`` - stereors' SAD block matcher ("Grid-Edge-Depth Map Building") with sub-pixel fitting;
* ``"sad_integer"`` - the same without sub-pixel fitting (whole pixels);
* ``"stereors_bm"`` / ``"cv2_bm"`` - :class:`stereors.StereoBM` / cv2.StereoBM with cv2's
  defaults (the same numbers);
* ``"stereors_sgbm"`` / ``"cv2_sgbm"`` - :class:`stereors.StereoSGBM` / cv2.StereoSGBM,
  3-way mode, P1 = 8 b², P2 = 32 b² (the same numbers);
* ``"stereors_sgbm_filled"`` - ``"stereors_sgbm"`` with speckles of up to 100 px dropped and
  every hole filled with its row's background (:class:`~stereors.matching.registry.Filled`):
  the depth matcher recommended on real scenes (bench/accuracy_real.py);
* ``"dense"`` / ``"dense_fast"`` - :class:`stereors.DenseStereo` with the ``quality`` /
  ``fast`` preset (census semi-global matching with hole filling; ``block_size`` unused).

:func:`register_matcher` adds a factory under a name, or under an importable path
``"package.module:factory"`` that any process (a Dask worker too) resolves by importing it.
:func:`resolve_matcher` turns whatever a user passes as ``matcher`` into a :class:`Matcher`;
every pipeline and application goes through it.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

import cv2
import numpy as np

from .. import _core
from ..errors import StereoError
from ..kernels.validate import array_2d, image_u8, integer, positive_int, real, same_shape
from .builtin import BlockMatcher, Refined, SadMatcher, SemiGlobalMatcher, cv_disparities, from_cv2_disparity
from .dense import DenseMatcher

__all__ = [
    "Matcher",
    "MatcherFactory",
    "MatcherLike",
    "MATCHERS",
    "DEFAULT_MATCHER",
    "register_matcher",
    "unregister_matcher",
    "get_matcher",
    "resolve_matcher",
    "build_matcher",
    "compute_disparity",
    "from_cv2_disparity",
    "right_disparity",
    "left_right_check",
    "drop_speckles",
    "Filled",
    "filled_stereors_sgbm",
]


@runtime_checkable
class Matcher(Protocol):
    """``(left, right) -> float32 disparity`` of the left view in pixels, NaN invalid."""

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray: ...


MatcherFactory = Callable[[int, int], Matcher]
# What a user may pass as ``matcher``: None, a registered name or importable path, a
# cv2-style object with compute(left, right), or a Matcher callable.
MatcherLike = None | str | Matcher | Any

DEFAULT_MATCHER = "sgbm"


# States of the Rust hole filler (rust/src/matching/dense/lr_fill.rs): VALID, OCCLUDED.
_VALID, _OCCLUDED = 0, 1


@dataclass(frozen=True)
class Filled:
    """``matcher``'s disparity with its small speckles dropped and every hole filled.

    Blobs of at most ``speckle_size`` pixels whose neighbours differ by at most
    ``speckle_range`` px (:func:`stereors.matching.drop_speckles`, cv2's speckle filter) are
    dropped first; then each pixel without a value takes the background of its row, the
    smaller of the nearest valid disparities to its left and right (near the image border
    the surface beside it continues): the occlusion filling of Hirschmüller's semi-global
    matching (PAMI 2008), the Rust kernel of :class:`stereors.DenseStereo`. A hole beside a
    depth edge is mostly the occluded background; one inside a surface (a uniqueness
    failure) lies between two values of that surface. On the real scenes of
    bench/accuracy_real.py this puts 91.6 % of the scored pixels within 1 px of the truth
    with ``stereors_sgbm`` (88.9 % without), no scene worse than without. The output has no
    NaN where a value could be filled; ``matcher``'s valid pixels outside the dropped
    speckles are unchanged.
    """

    matcher: object
    speckle_size: int = 100
    speckle_range: float = 1.0

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        d = np.asarray(self.matcher(left, right), dtype=np.float32)  # type: ignore[operator]
        if self.speckle_size > 0:
            d = drop_speckles(d, self.speckle_size, self.speckle_range)
        state = np.where(np.isfinite(d), _VALID, _OCCLUDED).astype(np.uint8)
        filled, _ = _core.dense_fill(np.ascontiguousarray(d), state, 0)
        return filled


def filled_stereors_sgbm(num_disparities: int, block_size: int) -> Filled:
    """The registry's ``"stereors_sgbm_filled"``: :class:`stereors.StereoSGBM` (3-way,
    P1 = 8 b², P2 = 32 b²) with its speckles dropped and its holes filled (:class:`Filled`)."""
    return Filled(SemiGlobalMatcher(num_disparities, block_size, implementation="stereors"))


_REGISTRY: dict[str, MatcherFactory | str] = {
    "sgbm": partial(
        SemiGlobalMatcher,
        mode=cv2.STEREO_SGBM_MODE_HH,
        uniqueness_ratio=5,
        disp12_max_diff=1,
        speckle_window_size=50,
        speckle_range=2,
    ),
    "sgbm_unique": partial(
        SemiGlobalMatcher,
        mode=cv2.STEREO_SGBM_MODE_HH,
        uniqueness_ratio=15,
        disp12_max_diff=1,
        speckle_window_size=50,
        speckle_range=2,
    ),
    "bm": partial(BlockMatcher, uniqueness_ratio=10, speckle_window_size=50, speckle_range=2),
    "sad": SadMatcher,
    "sad_integer": partial(SadMatcher, subpixel=False),
    "stereors_bm": partial(BlockMatcher, implementation="stereors"),
    "cv2_bm": BlockMatcher,
    "stereors_sgbm": partial(SemiGlobalMatcher, implementation="stereors"),
    "cv2_sgbm": SemiGlobalMatcher,
    "stereors_sgbm_filled": filled_stereors_sgbm,
    "dense": partial(DenseMatcher, preset="quality"),
    "dense_fast": partial(DenseMatcher, preset="fast"),
}
#: The registered names (case-folded) and their factories, read-only; add with
#: :func:`register_matcher`.
MATCHERS: Mapping[str, MatcherFactory | str] = MappingProxyType(_REGISTRY)


def register_matcher(name: str, factory: MatcherFactory | str) -> None:
    """Make ``factory(num_disparities, block_size) -> Matcher`` available to every pipeline
    as ``name`` (case-insensitive).

    ``factory`` may also be an importable path ``"package.module:attribute"``: it is imported
    when first used, in whichever process uses it, so the name works on process-pool and Dask
    workers as long as they are given the path. A factory object given directly reaches such
    workers only if it pickles (a module-level function or class does; a lambda does not).
    """
    if not isinstance(name, str) or not name.strip():
        raise TypeError(f"name must be a non-empty str, got {name!r}")
    if isinstance(factory, str):
        if ":" not in factory:
            raise ValueError(f"factory must be callable or a 'package.module:attribute' path, got {factory!r}")
    elif not callable(factory):
        raise TypeError(
            f"factory must be callable (num_disparities, block_size) -> matcher, got {type(factory).__name__}"
        )
    _REGISTRY[name.strip().casefold()] = factory


def unregister_matcher(name: str) -> None:
    """Remove the matcher registered as ``name`` (case-insensitive); a KeyError if none is."""
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {type(name).__name__}")
    key = name.strip().casefold()
    if key not in _REGISTRY:
        raise KeyError(f"no matcher is registered as {name!r}")
    del _REGISTRY[key]


def _import_path(path: str, what: str) -> Any:
    module, _, attr = path.partition(":")
    try:
        obj: Any = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"{what} {path!r} cannot be imported: {e}") from None
    if not callable(obj):
        raise TypeError(f"{what} {path!r} is not callable")
    return obj


def get_matcher(name: str) -> MatcherFactory:
    """The factory registered as ``name`` (case-insensitive), or imported from a
    ``"package.module:factory"`` path."""
    if not isinstance(name, str):
        raise TypeError(f"matcher must be a str naming a matcher, got {type(name).__name__}")
    key = name.strip().casefold()
    if key in _REGISTRY:
        entry = _REGISTRY[key]
        return _import_path(entry, f"matcher {name!r} factory") if isinstance(entry, str) else entry
    if ":" in name:
        return _import_path(name, "matcher")
    raise ValueError(f"matcher must be one of {sorted(_REGISTRY)} or a 'package.module:factory' path, got {name!r}")


@dataclass(frozen=True)
class _Checked:
    """Any matcher's output held to the contract: float32 (H, W) like the input, NaN where
    the matcher marked no match (non-finite, or <= 0: cv2 writes minDisparity - 1, and zero
    disparity has no finite depth)."""

    matcher: Any
    cv_compute: bool = False

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        try:
            if self.cv_compute:
                raw = np.asarray(self.matcher.compute(left, right))
                # 1/16 px to px in one pass (times 1/16 is exactly the division by 16).
                d = np.multiply(raw, np.float32(0.0625), dtype=np.float32) if raw.dtype == np.int16 else raw
            else:
                d = self.matcher(left, right)
        except cv2.error as exc:
            if isinstance(exc, StereoError):
                raise
            detail = " ".join(str(getattr(exc, "err", "") or exc).split())[:300]
            raise StereoError(
                f"the matcher refused the {left.shape[1]}x{left.shape[0]} pair (is the image narrower than "
                f"the disparity range the depth range needs?): {detail}"
            ) from None
        d = np.asarray(d, dtype=np.float32)
        if d.ndim == 3 and d.shape[2] == 1:
            d = d[:, :, 0]
        if d.shape != left.shape[:2]:
            raise ValueError(f"matcher must return a disparity map of shape {left.shape[:2]}, got {d.shape}")
        return np.where(np.isfinite(d) & (d > 0), d, np.float32(np.nan)).astype(np.float32, copy=False)


def resolve_matcher(
    matcher: MatcherLike, *, num_disparities: int = 64, block_size: int = 5, refine: bool = False
) -> Matcher:
    """The :class:`Matcher` for whatever a user passes as ``matcher``.

    Parameters
    ----------
    matcher : None, str, cv2-style matcher or callable
        ``None`` (``"sgbm"``), a registered name (any case) or ``"package.module:factory"``
        path, an object with a cv2-style ``compute(left, right)`` (int16 output is read as
        1/16 pixel), or a callable ``f(left, right)`` returning disparity in pixels (values
        <= 0 or NaN are invalid).
    num_disparities : int
        Disparities searched by the named matchers (cv2's rounded up to a multiple of 16), pixels.
    block_size : int
        Odd window side of the named matchers, pixels.
    refine : bool
        Refine the matcher's output with :func:`stereors.kernels.refine_disparity`
        (removes the pull towards whole pixels; about as costly as SGBM itself).

    Returns
    -------
    Matcher
        A picklable callable ``(left, right) -> float32 disparity`` (pixels, NaN invalid),
        when what it wraps pickles.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> right = rng.integers(0, 256, (60, 120), dtype=np.uint8)
    >>> left = np.roll(right, 7, axis=1)
    >>> d = resolve_matcher("SGBM", num_disparities=16)(left, right)
    >>> float(np.nanmedian(d))
    7.0
    """
    if not isinstance(refine, bool):
        raise TypeError(f"refine must be a bool, got {type(refine).__name__}")
    n = positive_int(num_disparities, "num_disparities")
    b = positive_int(block_size, "block_size")
    if b % 2 == 0:
        raise ValueError(f"block_size must be odd, got {b}")
    if matcher is None or isinstance(matcher, str):
        fn: Any = _Checked(get_matcher(DEFAULT_MATCHER if matcher is None else matcher)(cv_disparities(n), b))
    elif isinstance(matcher, _Checked) or getattr(matcher, "_stereors_checked", False) is True:
        # Already held to the contract (a resolved matcher, or the live pipeline's shared
        # match, which hands out such a matcher's output): checking again would only copy.
        fn = matcher
    elif hasattr(matcher, "compute") and callable(matcher.compute):
        fn = _Checked(matcher, cv_compute=True)
    elif callable(matcher):
        fn = _Checked(matcher)
    else:
        raise TypeError(
            f"matcher must be None, a name in {sorted(_REGISTRY)}, an object with compute(left, right) "
            f"or a callable, got {type(matcher).__name__}"
        )
    return Refined(fn) if refine else fn


def build_matcher(matcher: MatcherLike, num_disparities: int, block_size: int) -> Matcher:
    """The matcher a map pipeline runs: a registered name (or None) is built by its factory
    with exactly these settings, keeping its raw output (e.g. SAD's zero disparities, which a
    map reads as "far"); anything else goes through :func:`resolve_matcher`."""
    if matcher is None or isinstance(matcher, str):
        return get_matcher(DEFAULT_MATCHER if matcher is None else matcher)(int(num_disparities), int(block_size))
    return resolve_matcher(matcher)


def right_disparity(matcher: Matcher, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The right view's disparity with any left-reference matcher: match the mirrored pair
    (the mirrored right image is the left image of a rig with the same baseline), mirror back."""
    flipped = matcher(np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1]))
    return np.ascontiguousarray(flipped[:, ::-1])


def left_right_check(left_disparity: np.ndarray, right_disparity: np.ndarray, tolerance: float = 1.0) -> np.ndarray:
    """``left_disparity`` with NaN where it disagrees with the right view's disparity at the
    matched pixel (x - round(d), rounding half away from zero) by more than ``tolerance``
    pixels, or where that pixel is outside the image: occlusions and mismatches, which a
    single view cannot tell from surfaces. Where the right view has no disparity at the
    matched pixel (e.g. the strip at its right border that a block matcher cannot search) the
    left value cannot be checked and is kept. Rust kernel (rust/src/post/lr_check.rs).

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
    (cv2.filterSpeckles on the 1/16-pixel map, values clipped to +-2047 px, read back on the
    1/16-pixel grid): isolated patches of a wrong disparity. Rust kernel
    (rust/src/post/speckle_float.rs)."""
    d = array_2d(disparity, "disparity", (np.float32, np.float64))
    size = integer(max_size, "max_size")
    diff = real(max_diff, "max_diff")
    if not math.isfinite(diff):
        raise ValueError(f"max_diff must be a finite number of pixels, got {diff}")
    # cv2 takes both as C ints and casts the difference to the map's int16 (a C cast: it wraps).
    size = max(-(2**31), min(2**31 - 1, size))
    diff16 = (round(diff * 16) + 0x8000) % 0x10000 - 0x8000
    return _core.drop_speckles(d.astype(np.float32, copy=False), size, diff16)


def compute_disparity(left: Any, right: Any, matcher: MatcherLike = None, **options: Any) -> np.ndarray:
    """Disparity of a rectified pair (float32 pixels, NaN invalid) with ``matcher``.

    ``left`` and ``right`` are uint8 gray (H, W) images of equal shape; ``options`` go to
    :func:`resolve_matcher`.
    """
    left = image_u8(left, "left")
    right = image_u8(right, "right")
    same_shape(left, "left", right, "right")
    return resolve_matcher(matcher, **options)(left, right)
