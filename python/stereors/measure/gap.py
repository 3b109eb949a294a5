"""How wide is the gap in front of the robot (metres)?

The steps follow the paper: disparity (a matcher of :mod:`stereors.matching`), a
morphological closing of the disparity map with a wide rectangular kernel (it fills holes
and favours horizontal structure), Canny, probabilistic Hough lines, only near-horizontal
lines kept. Where the paper kept the longest line (31 % automatic detection), each
candidate here is scored by the depth jump across it: the gap's near edge is the line below
which the surface is near and above which the view drops into the gap.

Measurement (the paper's second method, one edge only): the platform the robot stands on is
fitted as a plane to the reprojected points (Q matrix) just below the edge; the near edge is
where the rays through the edge line meet that plane. Above the line, points more than
``depth_tolerance`` below the plane are inside the gap; the upper half of them lie on the far
wall of the gap, whose distance from the near edge along the floor is the width. The ranges
(Euclidean, from the left camera) of the two edges are reported as the paper's "range just
before and just after the edge".

Camera frame: x right, y down, z forward (metres). Image rows grow downwards.

References
----------
.. [1] "Stereo vision in self-reconfigurable modular robots" (semester project on Roombots: the
   closing, Canny, probabilistic Hough, near-horizontal lines, 11 cm modules).
.. [2] J. Canny, "A Computational Approach to Edge Detection", IEEE Transactions on Pattern
   Analysis and Machine Intelligence, 1986.
.. [3] J. Matas, C. Galambos and J. Kittler, "Robust Detection of Lines Using the Progressive
   Probabilistic Hough Transform", Computer Vision and Image Understanding, 2000.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._io import write_image
from ..errors import boundary
from ..kernels.depth import reproject_image_to_3d
from ..kernels.validate import image_u8, positive_finite, positive_int, real, same_shape
from ..matching.registry import MatcherLike, resolve_matcher
from ..rig import StereoRig

__all__ = ["GapMeasurement", "GapFrame", "measure_gap", "draw_gap", "save_gap_picture"]

_BAND_BELOW = (3, 25)  # rows below the edge line used for the platform plane
_MIN_PLANE_POINTS = 200
_MIN_GAP_POINTS = 30
_MIN_COLUMNS = 8
_SAMPLE_STEP = 4  # columns between samples along a line
_RANSAC_TRIALS = 200
_MAX_PLANE_RANGE = 2.5  # metres: farther points are too noisy to pin the plane
_PLANE_TOLERANCE = 0.012  # metres: inlier distance of the platform plane


@dataclass(frozen=True)
class GapFrame:
    """What one stereo pair showed (metres; ``found`` False with a ``reason`` otherwise).

    ``line`` is the chosen near-edge segment (x1, y1, x2, y2) in left-image pixels,
    ``near_point`` and ``far_point`` the pixels (x, y) where the two ranges were taken.
    ``candidates`` is the number of near-horizontal Hough lines considered.
    """

    found: bool
    reason: str
    width: float = math.nan
    near_range: float = math.nan
    far_range: float = math.nan
    spread: float = math.nan
    columns: int = 0
    line: tuple[int, int, int, int] | None = None
    near_point: tuple[float, float] | None = None
    far_point: tuple[float, float] | None = None
    candidates: int = 0


@dataclass(frozen=True)
class GapMeasurement:
    """A gap width measured over one or more stereo pairs.

    Attributes
    ----------
    found : bool
        A gap edge was found in most frames and measured; if False, ``width`` is NaN and
        ``reason`` says why.
    reason : str
        Why nothing was measured (empty when ``found``).
    width : float
        Median width over the frames where the gap was found, metres, before quantisation.
    width_class : float
        ``width`` rounded to a multiple of ``module`` (half a module rounds up, as in the
        paper), metres; NaN when no module is given or nothing was found.
    modules : int
        ``width_class / module`` (0 if not quantised or not found).
    near_range, far_range : float
        Median Euclidean ranges from the left camera to the near edge and to the far side of
        the gap, metres.
    spread : float
        Standard deviation of the width: across frames when there are several, else across
        image columns, metres.
    confidence : float
        Fraction of frames that found a gap and (when quantised) fall in ``width_class``.
    frames : tuple of GapFrame
        Per-frame results, in order.
    """

    found: bool
    reason: str
    width: float
    width_class: float
    modules: int
    near_range: float
    far_range: float
    spread: float
    confidence: float
    module: float | None
    frames: tuple[GapFrame, ...] = field(default_factory=tuple)


def _disparity_image(disparity: np.ndarray, num_disparities: int, kernel: tuple[int, int]) -> np.ndarray:
    """8-bit disparity (0 = invalid) closed with a rectangular (width, height) kernel."""
    scaled = np.where(np.isfinite(disparity), disparity * (255.0 / num_disparities), 0.0)
    img = np.clip(scaled, 0, 255).astype(np.uint8)
    element = cv2.getStructuringElement(cv2.MORPH_RECT, kernel)
    return cv2.morphologyEx(img, cv2.MORPH_CLOSE, element)


def _candidate_lines(closed: np.ndarray, max_angle_deg: float) -> list[tuple[int, int, int, int]]:
    """Near-horizontal Hough segments, with the collinear pieces of one edge joined."""
    edges = cv2.Canny(closed, 20, 60)
    w = closed.shape[1]
    found = cv2.HoughLinesP(
        edges, 1, math.pi / 180, threshold=max(10, w // 20), minLineLength=max(10, w // 12), maxLineGap=max(5, w // 40)
    )
    if found is None:
        return []
    keep = []
    for x1, y1, x2, y2 in np.asarray(found).reshape(-1, 4):
        angle = math.degrees(math.atan2(abs(int(y2) - int(y1)), abs(int(x2) - int(x1))))
        if angle <= max_angle_deg:
            if x2 < x1:
                x1, y1, x2, y2 = x2, y2, x1, y1
            keep.append((int(x1), int(y1), int(x2), int(y2)))
    return _join_collinear(keep, max_angle_deg)


def _join_collinear(segments: list[tuple[int, int, int, int]], max_angle_deg: float) -> list[tuple[int, int, int, int]]:
    """Join segments whose rows agree within 3 px where they would meet; a depth edge a pixel
    or two wavy comes out of Hough as several short pieces."""
    groups: list[list[tuple[int, int, int, int]]] = []
    for seg in sorted(segments, key=lambda s: (s[1] + s[3]) / 2):
        for g in groups:
            xs = np.array([v for s in g for v in (s[0], s[2])], float)
            ys = np.array([v for s in g for v in (s[1], s[3])], float)
            slope, icpt = np.polyfit(xs, ys, 1) if np.ptp(xs) > 0 else (0.0, float(ys.mean()))
            if all(abs(slope * x + icpt - y) <= 3.0 for x, y in ((seg[0], seg[1]), (seg[2], seg[3]))):
                g.append(seg)
                break
        else:
            groups.append([seg])
    joined = []
    for g in groups:
        xs = np.array([v for s in g for v in (s[0], s[2])], float)
        ys = np.array([v for s in g for v in (s[1], s[3])], float)
        slope, icpt = np.polyfit(xs, ys, 1) if np.ptp(xs) > 0 else (0.0, float(ys.mean()))
        if math.degrees(math.atan(abs(slope))) > max_angle_deg:
            continue
        x1, x2 = int(xs.min()), int(xs.max())
        joined.append((x1, int(round(slope * x1 + icpt)), x2, int(round(slope * x2 + icpt))))
    return joined


def _line_rows(line: tuple[int, int, int, int], xs: np.ndarray) -> np.ndarray:
    x1, y1, x2, y2 = line
    if x2 == x1:
        return np.full(xs.shape, float(y1))
    return y1 + (xs - x1) * (y2 - y1) / (x2 - x1)


def _jump_score(line: tuple[int, int, int, int], rng: np.ndarray, offset: int) -> tuple[float, float]:
    """(fraction of samples with a range jump, median jump in metres) across ``line``:
    range ``offset`` rows above minus range ``offset`` rows below."""
    h, w = rng.shape
    xs = np.arange(line[0], line[2] + 1, _SAMPLE_STEP)
    ys = np.rint(_line_rows(line, xs)).astype(int)
    above, below = ys - offset, ys + offset
    ok = (above >= 0) & (below < h)
    if not ok.any():
        return 0.0, 0.0
    jump = rng[above[ok], xs[ok]] - rng[below[ok], xs[ok]]
    finite = np.isfinite(jump)
    if not finite.any():
        return 0.0, 0.0
    return float(np.mean(finite & (jump > 0.02))), float(np.median(jump[finite]))


def _plane_through(p: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane n.p = c (smallest singular vector), n oriented so that c > 0:
    from the camera (at the origin) towards the plane."""
    centre = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
    n = vt[2]
    c = float(n @ centre)
    return (-n, -c) if c < 0 else (n, c)


def _fit_platform(
    band: np.ndarray, scene: np.ndarray, tolerance: float, rng: np.random.Generator
) -> tuple[np.ndarray, float] | None:
    """The platform's plane: RANSAC hypotheses from three points of ``band`` (just below the
    edge, where the robot stands), scored by their inliers over all ``scene`` points, then
    refitted to those inliers. The band alone is a short strip seen at a steep angle whose
    tilt the matcher's noise can turn by several degrees; a level far side of the gap lies
    in the same plane and pins the tilt down."""
    if len(band) < _MIN_PLANE_POINTS:
        return None
    idx = rng.integers(0, len(band), size=(_RANSAC_TRIALS, 3))
    a, b, c3 = band[idx[:, 0]], band[idx[:, 1]], band[idx[:, 2]]
    normals = np.cross(b - a, c3 - a)
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-9
    if not ok.any():
        return None
    normals = normals[ok] / norm[ok, None]
    offsets = np.einsum("ij,ij->i", normals, a[ok])
    # The camera looks down on the platform: its normal is within 60 degrees of image-down (+y).
    floorlike = np.abs(normals[:, 1]) > 0.5
    if not floorlike.any():
        return None
    normals, offsets = normals[floorlike], offsets[floorlike]
    sample = scene if len(scene) <= 3000 else scene[rng.choice(len(scene), 3000, replace=False)]
    band_sample = band if len(band) <= 2000 else band[rng.choice(len(band), 2000, replace=False)]
    score = (np.abs(sample @ normals.T - offsets) < tolerance).sum(axis=0)
    score += (np.abs(band_sample @ normals.T - offsets) < tolerance).sum(axis=0)
    best = int(np.argmax(score))
    n, c = normals[best], float(offsets[best])
    for _ in range(2):
        pts = np.concatenate([band[np.abs(band @ n - c) < tolerance], scene[np.abs(scene @ n - c) < tolerance]])
        if len(pts) < _MIN_PLANE_POINTS // 2:
            return None
        n, c = _plane_through(pts)
    return n, c


def _measure_frame(
    left: np.ndarray,
    right: np.ndarray,
    rig: StereoRig,
    fn: Any,
    num_disparities: int,
    max_angle_deg: float,
    kernel: tuple[int, int],
    depth_tolerance: float,
) -> GapFrame:
    disparity = fn(left, right)
    pts = reproject_image_to_3d(np.nan_to_num(disparity, nan=0.0).astype(np.float32), rig.Q)
    pts[~np.isfinite(disparity)] = np.nan
    rng = np.linalg.norm(pts, axis=2)
    closed = _disparity_image(disparity, num_disparities, kernel)
    lines = _candidate_lines(closed, max_angle_deg)
    if not lines:
        return GapFrame(False, "no near-horizontal line in the closed disparity map")
    scored = []
    for line in lines:
        frac, jump = _jump_score(line, rng, 4)
        length = math.hypot(line[2] - line[0], line[3] - line[1])
        if frac >= 0.5 and jump > 0.02:
            scored.append((frac * length, line))
    if not scored:
        return GapFrame(False, "no line with a depth jump across it (no gap edge in view)", candidates=len(lines))
    # The most convincing edge: the widest span of columns that see a drop behind the line.
    best = max(scored)[1]
    return _measure_along(best, pts, rng, rig, depth_tolerance, len(lines))


def _measure_along(
    line: tuple[int, int, int, int], pts: np.ndarray, rng: np.ndarray, rig: StereoRig, tol: float, n_lines: int
) -> GapFrame:
    h, w = rng.shape
    xs = np.arange(line[0], line[2] + 1)
    ys = _line_rows(line, xs)
    # The platform below the edge.
    below = []
    for x, y in zip(xs, ys, strict=False):
        r0, r1 = int(math.ceil(y)) + _BAND_BELOW[0], min(h, int(math.ceil(y)) + _BAND_BELOW[1])
        below.append(pts[r0:r1, x])
    plane_pts = np.concatenate(below) if below else np.empty((0, 3))
    plane_pts = plane_pts[np.all(np.isfinite(plane_pts), axis=1)]
    if len(plane_pts) < _MIN_PLANE_POINTS:
        return GapFrame(False, "too few valid points on the platform below the edge", candidates=n_lines, line=line)
    valid = np.all(np.isfinite(pts), axis=2)
    scene_pts = pts[valid]
    scene_pts = scene_pts[np.linalg.norm(scene_pts, axis=1) < _MAX_PLANE_RANGE]
    fit = _fit_platform(plane_pts, scene_pts, _PLANE_TOLERANCE, np.random.default_rng(0))
    if fit is None:
        return GapFrame(False, "the platform below the edge is not planar", candidates=n_lines, line=line)
    n, c = fit
    # Near edge: rays through the line pixels meet the platform plane.
    rays = np.stack([(xs - rig.cx) / rig.focal_px, (ys - rig.cy) / rig.focal_px, np.ones_like(ys)], axis=1)
    denom = rays @ n
    if np.any(denom <= 1e-9):
        return GapFrame(False, "the edge line does not meet the platform plane", candidates=n_lines, line=line)
    edge = rays * (c / denom)[:, None]
    e_dir = edge[-1] - edge[0]
    e_dir -= (e_dir @ n) * n
    if np.linalg.norm(e_dir) < 1e-6:
        return GapFrame(False, "the edge line is degenerate", candidates=n_lines, line=line)
    e_dir /= np.linalg.norm(e_dir)
    ahead = np.cross(n, e_dir)
    if ahead @ (edge.mean(axis=0) - c * n) < 0:  # point away from the camera's foot
        ahead = -ahead
    origin = edge.mean(axis=0)
    # Above the edge, column by column (rows index the image, columns the line's pixels):
    # how far below the platform plane each point is, and how far beyond the edge.
    tops = np.maximum(0, np.floor(ys).astype(int) - 1)
    height = int(tops.max())
    if height < 3:
        return GapFrame(False, "the edge is at the top of the image: nothing beyond it", candidates=n_lines, line=line)
    block = pts[:height, xs].astype(np.float64)
    rows = np.arange(height)[:, None]
    valid = np.all(np.isfinite(block), axis=2) & (rows < tops[None, :])
    block = np.where(valid[:, :, None], block, 0.0)
    below = block @ n - c  # > 0 below the platform surface
    beyond = (block - origin) @ ahead
    in_gap = valid & (below > tol)
    level = valid & ~in_gap
    # Walking up from the edge, the gap ends at the first point level with the platform.
    last_level = np.where(level, rows, -1).max(axis=0)
    run = in_gap & (rows > last_level[None, :])
    starts_at_edge = (in_gap & (rows >= tops[None, :] - 8)).any(axis=0)
    ok = starts_at_edge & (run.sum(axis=0) >= 2)
    if ok.sum() < _MIN_COLUMNS:
        return GapFrame(
            False, "no surface drops below the platform above the edge (no gap)", candidates=n_lines, line=line
        )
    run, below, beyond, cols = run[:, ok], below[:, ok], beyond[:, ok], np.flatnonzero(ok)
    # The upper half of the drop is the far wall (the floor of a deep gap is the lower half).
    deepest = np.where(run, below, -np.inf).max(axis=0)
    wall = run & (below <= 0.5 * deepest + 0.5 * tol)
    wall = np.where(wall.any(axis=0)[None, :], wall, run)
    widths = np.nanmedian(np.where(wall, beyond, np.nan), axis=0)
    width = float(np.median(widths))
    mid = len(xs) // 2
    k = int(np.argmin(np.abs(widths - width)))
    wall_rows = np.flatnonzero(wall[:, k])
    far_row = int(wall_rows[len(wall_rows) // 2])
    far_col = int(xs[cols[k]])
    far_pt = pts[far_row, far_col]
    return GapFrame(
        True,
        "",
        width=width,
        # The ranges of the two marked points: the line's middle and the far wall's column
        # whose width is the median.
        near_range=float(np.linalg.norm(edge[mid])),
        far_range=float(np.linalg.norm(far_pt)),
        spread=float(np.std(widths)),
        columns=len(widths),
        line=line,
        near_point=(float(xs[mid]), float(ys[mid])),
        far_point=(float(far_col), float(far_row)),
        candidates=n_lines,
    )


def _pair(value: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{name} must be a (left, right) pair of images, got {type(value).__name__}")
    return image_u8(value[0], f"{name}[0]"), image_u8(value[1], f"{name}[1]")


@boundary("measure_gap")
def measure_gap(
    left: np.ndarray,
    right: np.ndarray,
    rig: StereoRig,
    *,
    module: float | None = 0.11,
    max_angle_deg: float = 5.0,
    frames: Sequence[tuple[np.ndarray, np.ndarray]] | None = None,
    matcher: MatcherLike = None,
    min_range: float = 0.25,
    kernel: tuple[int, int] = (15, 5),
    depth_tolerance: float = 0.02,
    subpixel: bool = True,
) -> GapMeasurement:
    """Measure the width of the gap ahead from one or more rectified stereo pairs.

    Parameters
    ----------
    left, right : numpy.ndarray
        Rectified uint8 gray images (H, W) of the first pair.
    rig : StereoRig
        The rectified rig (its ``Q`` reprojects the disparity); image size must match.
    module : float or None
        Quantise the width to multiples of this many metres ("Stereo vision in modular robots": an 11 cm Roombot
        module); None for no quantisation.
    max_angle_deg : float
        Only lines within this many degrees of horizontal are candidate edges.
    frames : sequence of (left, right), optional
        More pairs of the same scene; the width is the median over all frames.
    matcher : None, str, cv2-style matcher or callable
        See :mod:`stereors.matching` (default cv2.StereoSGBM).
    min_range : float
        Nearest range the matcher must reach, metres (sets the disparity search).
    kernel : (int, int)
        Width and height of the rectangular closing element, pixels.
    depth_tolerance : float
        How far below the platform a point must be to count as inside the gap, metres.
    subpixel : bool
        Refine the disparity with :func:`stereors.kernels.subpixel.refine_disparity` first: the
        matchers' pull towards whole pixels would otherwise cost up to 3 cm of width on the
        far wall of a wide gap.

    Returns
    -------
    GapMeasurement
        ``found`` False with a ``reason`` when no gap edge could be measured.

    Examples
    --------
    >>> from stereors import synthetic
    >>> scene = synthetic.gap(0.22, 0.3)
    >>> m = measure_gap(scene.left, scene.right, scene.rig)
    >>> m.found, m.width_class
    (True, 0.22)
    """
    if not isinstance(rig, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig, got {type(rig).__name__}")
    pairs = [(image_u8(left, "left"), image_u8(right, "right"))]
    if frames is not None:
        if isinstance(frames, (str, bytes)) or not isinstance(frames, Sequence):
            raise TypeError(f"frames must be a sequence of (left, right) pairs, got {type(frames).__name__}")
        pairs += [_pair(f, f"frames[{i}]") for i, f in enumerate(frames)]
    for i, (l, r) in enumerate(pairs):
        name = "left" if i == 0 else f"frames[{i - 1}][0]"
        same_shape(l, name, r, name.replace("left", "right").replace("[0]", "[1]"))
        if l.shape != (rig.height, rig.width):
            raise ValueError(f"{name} must have the rig's size {(rig.height, rig.width)}, got {l.shape}")
    mod = None if module is None else positive_finite(module, "module")
    angle = real(max_angle_deg, "max_angle_deg")
    if not 0.0 <= angle < 45.0:
        raise ValueError(f"max_angle_deg must be in [0, 45) degrees, got {angle}")
    zmin = positive_finite(min_range, "min_range")
    tol = positive_finite(depth_tolerance, "depth_tolerance")
    if not isinstance(kernel, (tuple, list)) or len(kernel) != 2:
        raise TypeError(f"kernel must be a (width, height) pair of ints, got {kernel!r}")
    kw, kh = positive_int(kernel[0], "kernel[0]"), positive_int(kernel[1], "kernel[1]")
    num, _ = rig.disparity_range(zmin)
    if not isinstance(subpixel, bool):
        raise TypeError(f"subpixel must be a bool, got {type(subpixel).__name__}")
    fn = resolve_matcher(matcher, num_disparities=num, block_size=5, refine=subpixel)
    results = tuple(_measure_frame(l, r, rig, fn, num, angle, (kw, kh), tol) for l, r in pairs)
    return _combine(results, mod)


def _combine(results: tuple[GapFrame, ...], module: float | None) -> GapMeasurement:
    good = [r for r in results if r.found]
    if 2 * len(good) <= len(results):  # a gap seen in at most half the frames is not trusted
        reasons = sorted({r.reason for r in results if not r.found})
        return GapMeasurement(
            False,
            "; ".join(reasons) or "no gap found",
            math.nan,
            math.nan,
            0,
            math.nan,
            math.nan,
            math.nan,
            len(good) / len(results),
            module,
            results,
        )
    widths = np.array([r.width for r in good])
    width = float(np.median(widths))
    spread = float(np.std(widths)) if len(good) > 1 else good[0].spread
    if module is not None:
        modules = int(math.floor(width / module + 0.5))
        width_class = round(modules * module, 10)
        agree = sum(1 for w in widths if int(math.floor(w / module + 0.5)) == modules)
    else:
        modules, width_class, agree = 0, math.nan, len(good)
    return GapMeasurement(
        True,
        "",
        width,
        width_class,
        modules,
        float(np.median([r.near_range for r in good])),
        float(np.median([r.far_range for r in good])),
        spread,
        agree / len(results),
        module,
        results,
    )


def draw_gap(left: np.ndarray, measurement: GapMeasurement | GapFrame) -> np.ndarray:
    """The left image (BGR) with the chosen edge line and the two range points marked, their
    ranges and the result written on backing boxes, with a legend (metres)."""
    from ..visualize import LabelPlacer

    frame = measurement.frames[0] if isinstance(measurement, GapMeasurement) and measurement.frames else measurement
    base = left if left.ndim == 3 else cv2.cvtColor(left, cv2.COLOR_GRAY2BGR)
    scale = max(1, 640 // base.shape[1])
    img = cv2.resize(base, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    placer = LabelPlacer(img)
    if isinstance(measurement, GapMeasurement):
        if measurement.found:
            cls = f", class {measurement.width_class:.2f} m" if measurement.module else ""
            text = f"gap width {measurement.width:.3f} m +/- {measurement.spread:.3f} m{cls}"
        else:
            text = f"no gap measured: {measurement.reason}"
    else:
        text = f"gap width {frame.width:.3f} m" if frame.found else f"no gap: {frame.reason}"
    legend = [text, "yellow line: near edge of the gap (red: rejected)"]
    if isinstance(frame, GapFrame) and frame.found:
        legend.append("green dot: near edge range, blue dot: far side range")
    top = placer.legend(legend)
    placer.reserve((0, 0, img.shape[1], top))
    if isinstance(frame, GapFrame) and frame.line is not None:
        x1, y1, x2, y2 = (v * scale for v in frame.line)
        cv2.line(img, (x1, y1), (x2, y2), (0, 255, 255) if frame.found else (0, 0, 255), 2, cv2.LINE_AA)
    if isinstance(frame, GapFrame) and frame.found and frame.near_point and frame.far_point:
        for (x, y), colour, label in (
            (frame.near_point, (0, 200, 0), f"near edge {frame.near_range:.3f} m"),
            (frame.far_point, (255, 128, 0), f"far side {frame.far_range:.3f} m"),
        ):
            p = (int(round(x * scale)), int(round(y * scale)))
            cv2.circle(img, p, 7, (0, 0, 0), -1, cv2.LINE_AA)
            cv2.circle(img, p, 5, colour, -1, cv2.LINE_AA)
            placer.place([label], (p[0] - 7, p[1] - 7, 14, 14), colour=colour)
    return img


def save_gap_picture(path: str | Path, left: np.ndarray, measurement: GapMeasurement) -> Path:
    """Write :func:`draw_gap`'s picture atomically."""
    return write_image(path, draw_gap(left, measurement))
