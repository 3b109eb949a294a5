"""calibrate_stereo: views -> quality checks -> each camera -> the pair (intrinsics fixed) -> all
parameters refined together -> stereoRectify."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Union

import cv2
import numpy as np

from ..errors import StereoError
from ..kernels.validate import flag, integer, positive_finite, real
from ._corners import _load_gray, _pattern, find_corners, image_sharpness, saturated_fraction
from ._edges import refine_from_edges
from ._result import StereoCalibration
from ._views import CalibrationView, RejectedView, RejectionReason

ImageInput = Union[np.ndarray, str, "os.PathLike[str]"]

_CALIB_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
# Flags that choose the distortion model: stereoCalibrate must be told the same model, or it
# reads a longer coefficient vector as the 5-term one.
_MODEL_FLAGS = cv2.CALIB_RATIONAL_MODEL | cv2.CALIB_THIN_PRISM_MODEL | cv2.CALIB_TILTED_MODEL
# Flags that need a starting camera matrix, which calibrate_stereo does not take.
_GUESS_FLAGS = cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_FOCAL_LENGTH
# The joint refinement is kept only if it moves no focal length by more than this fraction
# from its camera's own calibration: further means the fit went astray, not that it improved.
_JOINT_MAX_FOCAL_CHANGE = 0.02


def _distortion_length(flags: int) -> int:
    if flags & cv2.CALIB_TILTED_MODEL:
        return 14
    if flags & cv2.CALIB_THIN_PRISM_MODEL:
        return 12
    return 8 if flags & cv2.CALIB_RATIONAL_MODEL else 5


@dataclass
class _Candidate:
    index: int
    left_name: str
    right_name: str
    left: np.ndarray
    right: np.ndarray
    left_edges: np.ndarray | None = None  # the corners refined from the board lines
    right_edges: np.ndarray | None = None


def _keep_better_corners(
    usable: list[_Candidate], board: np.ndarray, size: tuple[int, int], camera_flags: int, joint: bool
) -> None:
    """Use the corners refined from the board lines in every view when the pair's model fits
    them at least as well as the ``cv2.cornerSubPix`` ones (a lower stereo RMS: the camera
    model explains them with less left over), else keep ``cornerSubPix``'s."""
    try:
        plain = _fit(usable, board, size, camera_flags, joint).rms
    except StereoError:
        return  # the fits below the outlier loop report it
    refined = [
        _Candidate(c.index, c.left_name, c.right_name, c.left_edges, c.right_edges)
        for c in usable
        if c.left_edges is not None and c.right_edges is not None
    ]
    if len(refined) != len(usable):
        return
    try:
        better = _fit(refined, board, size, camera_flags, joint).rms <= plain
    except StereoError:
        return
    if better:
        for c, r in zip(usable, refined, strict=True):
            c.left, c.right = r.left, r.right


def _assess(
    gray: np.ndarray, pattern: tuple[int, int], min_sharpness: float, max_saturated: float
) -> tuple[np.ndarray | None, RejectionReason | None, str]:
    """``cv2.cornerSubPix`` corners of one image, or the reason it is unusable (over-exposure
    first, then blur)."""
    corners = find_corners(gray, pattern, edges=False)
    sat = saturated_fraction(gray, corners, pattern)
    if sat > max_saturated:
        return None, RejectionReason.OVER_EXPOSED, f"{100 * sat:.1f} % saturated pixels > {100 * max_saturated:.1f} %"
    sharp = image_sharpness(gray, corners, pattern)
    if sharp < min_sharpness:
        where = "board" if corners is not None else "board not found; image"
        return None, RejectionReason.BLURRED, f"{where} sharpness {sharp:.1f} < {min_sharpness:g}"
    if corners is None:
        return None, RejectionReason.NOT_FOUND, "no chessboard"
    return corners, None, ""


def _check_sequences(left_images: Any, right_images: Any) -> tuple[Sequence[Any], Sequence[Any]]:
    for name, seq in (("left_images", left_images), ("right_images", right_images)):
        if isinstance(seq, (str, bytes, os.PathLike, np.ndarray)) or not isinstance(seq, Sequence):
            raise TypeError(f"{name} must be a list of images or image paths, got {type(seq).__name__}")
    if len(left_images) != len(right_images):
        raise ValueError(
            f"left_images and right_images must pair up one to one, got {len(left_images)} and {len(right_images)}"
        )
    if len(left_images) == 0:
        raise ValueError("left_images and right_images must not be empty")
    return left_images, right_images


def _board_points(pattern: tuple[int, int], square_size: float) -> np.ndarray:
    cols, rows = pattern
    grid = np.zeros((rows * cols, 3), np.float32)
    grid[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_size
    return grid


@dataclass(frozen=True)
class _Fit:
    rms_left: float
    rms_right: float
    rms: float
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    E: np.ndarray
    F: np.ndarray
    per_view: np.ndarray  # (views, 2) stereo re-projection RMS of the left and right image


def _fit(
    usable: list[_Candidate], board: np.ndarray, size: tuple[int, int], camera_flags: int, joint: bool = True
) -> _Fit:
    """Each camera alone, then the pair with the intrinsics fixed ("Stereo vision in modular
    robots"), then (``joint``) every parameter refined together from there."""
    objects = [board] * len(usable)
    left = [c.left.reshape(-1, 1, 2) for c in usable]
    right = [c.right.reshape(-1, 1, 2) for c in usable]
    try:
        mono = []
        for points in (left, right):
            rms, k, d, *_ = cv2.calibrateCameraExtended(
                objects,
                points,
                size,
                np.eye(3),
                np.zeros((1, _distortion_length(camera_flags))),
                flags=camera_flags,
                criteria=_CALIB_CRITERIA,
            )
            mono.append((float(rms), np.asarray(k), np.asarray(d)))
        (rms_l, k1, d1), (rms_r, k2, d2) = mono
        rms, _, _, _, _, r, t, e, f, _, _, per_view = cv2.stereoCalibrateExtended(
            objects,
            left,
            right,
            k1,
            d1,
            k2,
            d2,
            size,
            np.eye(3),
            np.zeros((3, 1)),
            flags=cv2.CALIB_FIX_INTRINSIC | (camera_flags & _MODEL_FLAGS),
            criteria=_CALIB_CRITERIA,
        )
    except cv2.error as exc:
        raise StereoError(f"OpenCV could not calibrate from these {len(usable)} views: {exc.err}") from exc
    if joint:
        refined = _joint_refinement(objects, left, right, (k1, d1, k2, d2), size, camera_flags, float(rms))
        if refined is not None:
            rms, k1, d1, k2, d2, r, t, e, f, per_view = refined
    return _Fit(
        rms_l,
        rms_r,
        float(rms),
        k1,
        d1,
        k2,
        d2,
        np.asarray(r),
        np.asarray(t),
        np.asarray(e),
        np.asarray(f),
        np.asarray(per_view).reshape(-1, 2),
    )


def _joint_refinement(
    objects: list[np.ndarray],
    left: list[np.ndarray],
    right: list[np.ndarray],
    start: tuple[np.ndarray, ...],
    size: tuple[int, int],
    camera_flags: int,
    rms_fixed: float,
) -> tuple[Any, ...] | None:
    """``cv2.stereoCalibrate`` over all parameters, started from each camera's own fit.

    With the intrinsics fixed, each camera's errors in its principal point and focal length
    pass whole into R (at 320x240 a principal point 0.5 px off turns R by about 0.07
    degrees); a joint fit sees every board pose through both cameras at once and lets the
    pair correct them. Started from the separate fits it stays near them; it is kept only
    when it lowers the stereo RMS and no focal length moves by more than
    :data:`_JOINT_MAX_FOCAL_CHANGE` (the divergence "Stereo vision in modular robots" warns of
    in a joint fit started from nothing); otherwise ``None``.
    """
    k1, d1, k2, d2 = (np.array(a, copy=True) for a in start)
    try:
        out = cv2.stereoCalibrateExtended(
            objects,
            left,
            right,
            k1,
            d1,
            k2,
            d2,
            size,
            np.eye(3),
            np.zeros((3, 1)),
            flags=cv2.CALIB_USE_INTRINSIC_GUESS | (camera_flags & ~_GUESS_FLAGS),
            criteria=_CALIB_CRITERIA,
        )
    except cv2.error:
        return None
    rms, jk1, jd1, jk2, jd2, r, t, e, f, _, _, per_view = out
    values = (jk1, jd1, jk2, jd2, r, t)
    if not (math.isfinite(rms) and rms <= rms_fixed and all(np.all(np.isfinite(v)) for v in values)):
        return None
    for k, k0 in ((jk1, start[0]), (jk2, start[2])):
        if max(abs(k[i, i] / k0[i, i] - 1) for i in (0, 1)) > _JOINT_MAX_FOCAL_CHANGE:
            return None
    return (
        float(rms),
        np.asarray(jk1),
        np.asarray(jd1),
        np.asarray(jk2),
        np.asarray(jd2),
        np.asarray(r),
        np.asarray(t),
        np.asarray(e),
        np.asarray(f),
        np.asarray(per_view).reshape(-1, 2),
    )


def calibrate_stereo(
    left_images: Sequence[ImageInput],
    right_images: Sequence[ImageInput],
    *,
    pattern: tuple[int, int],
    square_size: float,
    alpha: float = 0.0,
    camera_flags: int = 0,
    min_sharpness: float = 100.0,
    max_saturated: float = 0.25,
    outlier_factor: float = 3.0,
    outlier_floor: float = 1.0,
    min_views: int = 3,
    drop_outliers: bool = True,
    joint: bool = True,
    edges: bool = True,
    progress: Callable[[int, int], object] | None = None,
) -> StereoCalibration:
    """Calibrate a stereo pair from views of a chessboard and rectify it.

    Each camera is calibrated on its own first, then the pair with the intrinsics fixed
    (``CALIB_FIX_INTRINSIC``; "Stereo vision in modular robots": a joint fit of all parameters
    started from nothing may diverge), then every parameter is refined together from there
    (``joint``), then ``cv2.stereoRectify`` with ``CALIB_ZERO_DISPARITY``. On random distorted
    board sets the corners refined from the board lines (:func:`find_corners`) and the joint
    step bring the rotation error to under 0.1 degrees at 320x240, 640x480 and 1280x720
    (``examples/calibration_accuracy.py``).

    Parameters
    ----------
    left_images, right_images : sequence of numpy.ndarray or path
        The views, pair by pair: uint8 arrays (gray or BGR) or image file paths. All images
        must have the same size.
    pattern : (int, int)
        Inner corners per row and per column, e.g. (9, 6).
    square_size : float
        Side of a board square, in the unit wanted for ``T`` and depths (e.g. metres).
    alpha : float
        ``stereoRectify`` scaling: 0 (default) keeps only valid pixels (no black borders),
        1 keeps every source pixel, -1 is OpenCV's default.
    camera_flags : int
        ``cv2.CALIB_*`` flags for each camera's calibration (0: k1, k2, p1, p2, k3 free).
    min_sharpness : float
        Views whose :func:`image_sharpness` is below this are rejected as blurred.
    max_saturated : float
        Views with a larger :func:`saturated_fraction` (0..1) are rejected as over-exposed.
    outlier_factor, outlier_floor : float
        A view whose stereo re-projection error exceeds both ``outlier_factor`` times the
        median view error and ``outlier_floor`` pixels is rejected as an outlier (the worst
        one at a time, re-fitting after each).
    min_views : int
        The fewest usable pairs accepted (at least 3).
    drop_outliers : bool
        Set to False to keep every view whose board was found.
    joint : bool
        Refine the intrinsics of both cameras, R and T together after the fit with the
        intrinsics fixed (``cv2.stereoCalibrate`` with ``CALIB_USE_INTRINSIC_GUESS`` and
        ``camera_flags``). The refinement is kept only when it lowers the stereo RMS and moves
        no focal length by more than 2 %; set to False for the fixed-intrinsics fit alone.
    edges : bool
        Also refine each corner from the board lines through it (:func:`find_corners`'s
        ``edges``) and use those corners when the pair's model fits them at least as well
        (a stereo RMS no higher on all the usable views) as the ``cv2.cornerSubPix`` ones;
        set to False for ``cv2.cornerSubPix`` alone.
    progress : callable, optional
        Called as ``progress(done, total)`` after each view is examined.

    Returns
    -------
    StereoCalibration

    Raises
    ------
    StereoError
        When the pattern is never found or fewer than ``min_views`` pairs are usable.
    FileNotFoundError, ValueError, TypeError
        For missing or unreadable files, mismatched counts or sizes, and bad arguments.
    """
    left_images, right_images = _check_sequences(left_images, right_images)
    cols_rows = _pattern(pattern)
    square = positive_finite(square_size, "square_size")
    alpha = real(alpha, "alpha")
    if not (alpha == -1.0 or 0.0 <= alpha <= 1.0):
        raise ValueError(f"alpha must be -1 or in [0, 1], got {alpha}")
    camera_flags = integer(camera_flags, "camera_flags")
    if camera_flags < 0:
        raise ValueError(f"camera_flags must be a non-negative combination of cv2.CALIB_* flags, got {camera_flags}")
    if camera_flags & _GUESS_FLAGS:
        raise ValueError(
            "camera_flags must not hold CALIB_USE_INTRINSIC_GUESS or CALIB_FIX_FOCAL_LENGTH: "
            "calibrate_stereo starts without a camera matrix"
        )
    min_sharpness = real(min_sharpness, "min_sharpness")
    max_saturated = real(max_saturated, "max_saturated")
    if not (math.isfinite(min_sharpness) and min_sharpness >= 0):
        raise ValueError(f"min_sharpness must be a finite number >= 0, got {min_sharpness}")
    if not 0.0 <= max_saturated <= 1.0:
        raise ValueError(f"max_saturated must be a fraction in [0, 1], got {max_saturated}")
    outlier_factor = positive_finite(outlier_factor, "outlier_factor")
    outlier_floor = real(outlier_floor, "outlier_floor")
    if not (math.isfinite(outlier_floor) and outlier_floor >= 0):
        raise ValueError(f"outlier_floor must be a finite number >= 0 (pixels), got {outlier_floor}")
    min_views = integer(min_views, "min_views")
    if min_views < 3:
        raise ValueError(f"min_views must be at least 3, got {min_views}")
    drop_outliers = flag(drop_outliers, "drop_outliers")
    joint = flag(joint, "joint")
    edges = flag(edges, "edges")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable, got {type(progress).__name__}")

    total = len(left_images)
    size: tuple[int, int] | None = None
    size_from = ""
    usable: list[_Candidate] = []
    rejected: list[RejectedView] = []
    boards_seen = 0
    for i in range(total):
        lname_arg, rname_arg = f"left_images[{i}]", f"right_images[{i}]"
        left, lname = _load_gray(left_images[i], lname_arg)
        right, rname = _load_gray(right_images[i], rname_arg)
        for gray, who in ((left, lname_arg), (right, rname_arg)):
            this = (gray.shape[1], gray.shape[0])
            if size is None:
                size, size_from = this, who
            elif this != size:
                raise ValueError(
                    f"{who} ({lname if who == lname_arg else rname}) is {this[0]}x{this[1]} but {size_from} is "
                    f"{size[0]}x{size[1]}: all images must have the same size"
                )
        lc, lwhy, ldetail = _assess(left, cols_rows, min_sharpness, max_saturated)
        rc, rwhy, rdetail = _assess(right, cols_rows, min_sharpness, max_saturated)
        boards_seen += (lc is not None) + (rc is not None)
        if lc is not None and rc is not None:
            if np.dot(rc[-1] - rc[0], lc[-1] - lc[0]) < 0:
                rc = np.ascontiguousarray(rc[::-1])  # same corner order in both images
            candidate = _Candidate(i, lname, rname, lc, rc)
            if edges:
                candidate.left_edges = refine_from_edges(left, lc, cols_rows)
                candidate.right_edges = refine_from_edges(right, rc, cols_rows)
            usable.append(candidate)
        else:
            # Report the left image's problem first, naming the image it is about.
            why, detail = (lwhy, f"left: {ldetail}") if lwhy is not None else (rwhy, f"right: {rdetail}")
            if lwhy is not None and rwhy is not None:
                detail = f"left: {ldetail}; right: {rdetail}"
            assert why is not None
            rejected.append(RejectedView(i, lname, rname, why, detail))
        if progress is not None:
            progress(i + 1, total)
    assert size is not None

    if not usable and all(r.reason is RejectionReason.NOT_FOUND for r in rejected):
        raise StereoError(
            f"the {cols_rows[0]}x{cols_rows[1]} chessboard was not found in both images of any of the {total} "
            f"views (found in {boards_seen} of {2 * total} images); check pattern (inner corners per row and "
            "column, e.g. (9, 6) for a board of 10x7 squares)"
        )
    board = _board_points(cols_rows, square)
    if edges and usable:
        _keep_better_corners(usable, board, size, camera_flags, joint)
    while True:
        if len(usable) < min_views:
            summary = "; ".join(
                f"view {r.index} ({r.left_name}, {r.right_name}): {r.reason.value} - {r.detail}" for r in rejected
            )
            raise StereoError(
                f"only {len(usable)} of {total} stereo pairs are usable, at least {min_views} are needed. "
                f"Rejected: {summary}"
            )
        fit = _fit(usable, board, size, camera_flags, joint)
        worst_per_view = fit.per_view.max(axis=1)
        worst = int(np.argmax(worst_per_view))
        limit = max(outlier_factor * float(np.median(worst_per_view)), outlier_floor)
        if not drop_outliers or worst_per_view[worst] <= limit or len(usable) <= min_views:
            break
        c = usable.pop(worst)
        rejected.append(
            RejectedView(
                c.index,
                c.left_name,
                c.right_name,
                RejectionReason.OUTLIER,
                f"error {worst_per_view[worst]:.3f} px > {limit:.3f} px",
            )
        )
    r1, r2, p1, p2, q, roi1, roi2 = cv2.stereoRectify(
        fit.K1, fit.D1, fit.K2, fit.D2, size, fit.R, fit.T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=alpha
    )
    views = tuple(
        CalibrationView(c.index, c.left_name, c.right_name, c.left, c.right, float(err[0]), float(err[1]))
        for c, err in zip(usable, fit.per_view, strict=False)
    )
    return StereoCalibration(
        image_size=size,
        pattern=cols_rows,
        square_size=square,
        K1=fit.K1,
        D1=fit.D1.reshape(1, -1),
        K2=fit.K2,
        D2=fit.D2.reshape(1, -1),
        R=fit.R,
        T=fit.T.reshape(3, 1),
        E=fit.E,
        F=fit.F,
        R1=r1,
        R2=r2,
        P1=p1,
        P2=p2,
        Q=q,
        roi_left=(int(roi1[0]), int(roi1[1]), int(roi1[2]), int(roi1[3])),
        roi_right=(int(roi2[0]), int(roi2[1]), int(roi2[2]), int(roi2[3])),
        rms_left=fit.rms_left,
        rms_right=fit.rms_right,
        rms=fit.rms,
        alpha=alpha,
        views=views,
        rejected=tuple(sorted(rejected, key=lambda v: v.index)),
    )
