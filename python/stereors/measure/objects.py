"""How far away and how big are the bright objects in view (metres)?

The paper's steps on each image of a rectified pair: gray, optional resize, median filter,
a global threshold (Otsu by default), a morphological opening and closing, blob detection
(connected components). Blobs of the two images are matched along rows (same row within a
tolerance, positive disparity, similar size, each blob used once); the disparity of the
centroids gives the distance Z = B * f / d and the pinhole model the size, width = w_px * Z / f.

Where the paper used the centroids of binary blobs, the centroid here is weighted by how
bright each pixel is above the background (the anti-aliased rim carries sub-pixel position),
and the extents are the largest row / column sums of that brightness fraction. A dense
disparity map (any matcher of :mod:`stereors.matching`) gives the robust alternative: the
median disparity inside the blob, and its spread the error bar ``sigma``.

Units: metres for distances and sizes, pixels for boxes and disparities (left image).

References
----------
.. [1] B. N. Arunakumari, R. Shashidhar, H. S. Naziya Farheen and M. Roopa, "Realtime Object
   Distance Measurement Using Stereo Vision Image Processing", in Big Data, Machine Learning,
   and Applications, Lecture Notes in Electrical Engineering 1053, Springer, 2024.
.. [2] N. Otsu, "A Threshold Selection Method from Gray-Level Histograms", IEEE Transactions on
   Systems, Man, and Cybernetics, 1979.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._io import write_image
from ..errors import boundary
from ..kernels.gray import gray_u8
from ..kernels.validate import integer, positive_finite, positive_int, real, same_shape
from ..matching.registry import MatcherLike, resolve_matcher
from ..rig import StereoRig

__all__ = [
    "ObjectMeasurement",
    "ObjectMeasurements",
    "Blob",
    "detect_blobs",
    "measure_objects",
    "draw_objects",
    "save_objects_picture",
]

_THRESHOLDS = ("otsu", "triangle")


@dataclass(frozen=True)
class Blob:
    """A bright region of one image (pixels of the image measured, before any resize)."""

    centroid: tuple[float, float]
    bbox: tuple[int, int, int, int]  # x, y, width, height
    area: int
    width_px: float
    height_px: float


@dataclass(frozen=True)
class ObjectMeasurement:
    """One object seen in both images.

    Attributes
    ----------
    distance : float
        Depth Z = B * f / d of the centroid (left camera z), metres.
    width, height : float
        Size by the pinhole model, metres.
    bbox : (int, int, int, int)
        x, y, width, height of the blob in the left image, pixels.
    sigma : float
        One-sigma error of ``distance``, metres, from the disparity spread.
    disparity : float
        Centroid disparity, pixels.
    dense_disparity, dense_distance : float
        Median dense disparity inside the blob (pixels) and its depth (metres); NaN if the
        matcher found too few pixels there.
    centroid_left, centroid_right : (float, float)
        Blob centroids (x, y), pixels.
    """

    distance: float
    width: float
    height: float
    bbox: tuple[int, int, int, int]
    sigma: float
    disparity: float
    dense_disparity: float
    dense_distance: float
    centroid_left: tuple[float, float]
    centroid_right: tuple[float, float]


class ObjectMeasurements(list[ObjectMeasurement]):
    """A list of :class:`ObjectMeasurement` (nearest first) that also says what it could not
    measure: ``unmatched_left`` / ``unmatched_right`` are the blobs without a partner in the
    other image, ``reason`` explains an empty list."""

    def __init__(
        self, items: list[ObjectMeasurement], unmatched_left: list[Blob], unmatched_right: list[Blob], reason: str
    ) -> None:
        super().__init__(items)
        self.unmatched_left = tuple(unmatched_left)
        self.unmatched_right = tuple(unmatched_right)
        self.reason = reason


def _gray(image: Any, name: str) -> np.ndarray:
    return np.ascontiguousarray(gray_u8(image, name))


def detect_blobs(
    image: np.ndarray,
    *,
    scale: float = 1.0,
    median: int = 5,
    threshold: str | int = "otsu",
    morphology: int = 3,
    min_area: int = 30,
) -> list[Blob]:
    """Bright blobs of one image by the paper's steps (gray, resize, median, threshold,
    opening + closing, connected components), in the pixels of ``image``.

    ``threshold`` is ``"otsu"``, ``"triangle"`` or a gray level 0..255; ``min_area`` is in
    pixels of ``image``. A threshold that leaves less than a hundredth of the contrast
    between dark and bright (a blank image) finds nothing.
    """
    gray = _gray(image, "image")
    s = positive_finite(scale, "scale")
    if s > 1.0:
        raise ValueError(f"scale must be in (0, 1] (a resize down), got {s}")
    k = positive_int(median, "median")
    if k % 2 == 0:
        raise ValueError(f"median must be an odd kernel size, got {k}")
    m = integer(morphology, "morphology")
    if m < 0:
        raise ValueError(f"morphology must be >= 0 (0 = none), got {m}")
    if m > 255:
        raise ValueError(f"morphology must be at most 255 pixels, got {m}")
    if k > 255:
        raise ValueError(f"median must be at most 255 (cv2.medianBlur's largest kernel on 8-bit images), got {k}")
    if min(gray.shape) * s < 1.0:
        raise ValueError(f"scale {s} shrinks the {gray.shape[1]}x{gray.shape[0]} image below one pixel")
    area = positive_int(min_area, "min_area")
    small = gray if s == 1.0 else cv2.resize(gray, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
    filtered = cv2.medianBlur(small, k) if k > 1 else small
    if isinstance(threshold, str):
        if threshold not in _THRESHOLDS:
            raise ValueError(f"threshold must be one of {_THRESHOLDS} or a gray level, got {threshold!r}")
        flag = cv2.THRESH_OTSU if threshold == "otsu" else cv2.THRESH_TRIANGLE
        level, mask = cv2.threshold(filtered, 0, 255, cv2.THRESH_BINARY | flag)
    else:
        level = integer(threshold, "threshold")
        if not 0 <= level <= 255:
            raise ValueError(f"threshold must be a gray level in 0..255, got {level}")
        _, mask = cv2.threshold(filtered, level, 255, cv2.THRESH_BINARY)
    lo, hi = np.percentile(filtered, [5, 99.9])
    if hi - lo < 10:  # no contrast: Otsu would split the noise
        return []
    if m > 0:
        element = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (m, m))
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, element)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, element)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    background = (
        float(np.median(gray[cv2.resize(mask, gray.shape[::-1], interpolation=cv2.INTER_NEAREST) == 0]))
        if (mask == 0).any()
        else 0.0
    )
    blobs = []
    for i in range(1, count):
        x, y, w, h, a = (int(v) for v in stats[i])
        if a < area * s * s:
            continue
        # Back to full resolution, one pixel of margin for the anti-aliased rim.
        x0, y0 = max(0, int(math.floor(x / s)) - 2), max(0, int(math.floor(y / s)) - 2)
        x1 = min(gray.shape[1], int(math.ceil((x + w) / s)) + 2)
        y1 = min(gray.shape[0], int(math.ceil((y + h) / s)) + 2)
        patch = gray[y0:y1, x0:x1].astype(np.float64)
        inside = (
            cv2.resize(
                (labels[y : y + h, x : x + w] == i).astype(np.uint8),
                None,
                fx=1 / s,
                fy=1 / s,
                interpolation=cv2.INTER_NEAREST,
            )
            if s != 1.0
            else (labels[y : y + h, x : x + w] == i)
        )
        # The component's mask sits at its own corner inside the patch (whose margin is clipped
        # at the image border); it may overhang the patch by a rounding pixel.
        oy, ox = int(round(y / s)) - y0, int(round(x / s)) - x0
        sub = inside[: max(0, patch.shape[0] - oy), : max(0, patch.shape[1] - ox)].astype(bool)
        region = patch[oy : oy + sub.shape[0], ox : ox + sub.shape[1]]
        top = float(np.median(region[sub])) if sub.any() else float(patch.max())
        if top - background < 10:
            continue
        frac = np.clip((patch - background) / (top - background), 0.0, 1.0)
        total = float(frac.sum())
        yy, xx = np.mgrid[y0:y1, x0:x1]
        cx, cy = float((frac * xx).sum() / total), float((frac * yy).sum() / total)
        box = (int(round(x / s)), int(round(y / s)), int(round(w / s)), int(round(h / s)))
        blobs.append(
            Blob((cx, cy), box, int(round(a / (s * s))), float(frac.sum(axis=1).max()), float(frac.sum(axis=0).max()))
        )
    return blobs


def _match(left: list[Blob], right: list[Blob], row_tolerance: float, max_disparity: float) -> list[tuple[int, int]]:
    """Pairs (i, j) by increasing cost; a pair needs the same row within ``row_tolerance``
    pixels, a disparity in (0, max_disparity] and areas within a factor of 2."""
    costs = []
    for i, a in enumerate(left):
        for j, b in enumerate(right):
            dy = abs(a.centroid[1] - b.centroid[1])
            d = a.centroid[0] - b.centroid[0]
            ratio = a.area / max(b.area, 1)
            if dy <= row_tolerance and 0 < d <= max_disparity and 0.5 <= ratio <= 2.0:
                costs.append((dy + abs(math.log(ratio)) * 10 + abs(a.height_px - b.height_px), i, j))
    used_l: set[int] = set()
    used_r: set[int] = set()
    pairs = []
    for _, i, j in sorted(costs):
        if i not in used_l and j not in used_r:
            used_l.add(i)
            used_r.add(j)
            pairs.append((i, j))
    return pairs


@boundary("measure_objects")
def measure_objects(
    left: np.ndarray,
    right: np.ndarray,
    rig: StereoRig,
    *,
    scale: float = 1.0,
    median: int = 5,
    threshold: str | int = "otsu",
    morphology: int = 3,
    min_area: int = 30,
    row_tolerance: float = 2.0,
    min_distance: float = 0.2,
    matcher: MatcherLike = None,
    dense: bool = True,
) -> ObjectMeasurements:
    """Distance and size of each bright object seen in both rectified images (Arunakumari et al.).

    Parameters
    ----------
    left, right : numpy.ndarray
        Rectified uint8 images, gray (H, W) or BGR (H, W, 3), of the rig's size.
    rig : StereoRig
        Focal length (pixels) and baseline (metres) of the rectified pair.
    scale, median, threshold, morphology, min_area
        Blob detection, see :func:`detect_blobs`.
    row_tolerance : float
        Largest row difference between matched centroids, pixels.
    min_distance : float
        Nearest distance considered, metres; it bounds the disparity of a match.
    matcher : None, str, cv2-style matcher or callable
        Dense matcher for the median-disparity alternative and the error bars.
    dense : bool
        Compute the dense disparity (False: centroid disparity only, sigma from the
        centroid precision alone).

    Returns
    -------
    ObjectMeasurements
        Nearest first; ``reason`` and ``unmatched_left`` / ``unmatched_right`` say what was
        not measured.

    Examples
    --------
    >>> from stereors import synthetic
    >>> scene = synthetic.blobs()
    >>> [round(o.distance, 1) for o in measure_objects(scene.left, scene.right, scene.rig)]
    [0.8, 1.1, 1.4, 2.0]
    """
    if not isinstance(rig, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig, got {type(rig).__name__}")
    gl, gr = _gray(left, "left"), _gray(right, "right")
    same_shape(gl, "left", gr, "right")
    if gl.shape != (rig.height, rig.width):
        raise ValueError(f"left must have the rig's size {(rig.height, rig.width)}, got {gl.shape}")
    tol = real(row_tolerance, "row_tolerance")
    if not (math.isfinite(tol) and tol >= 0):
        raise ValueError(f"row_tolerance must be a finite number >= 0 pixels, got {tol}")
    zmin = positive_finite(min_distance, "min_distance")
    if not isinstance(dense, bool):
        raise TypeError(f"dense must be a bool, got {type(dense).__name__}")
    bl, br = (
        detect_blobs(g, scale=scale, median=median, threshold=threshold, morphology=morphology, min_area=min_area)
        for g in (gl, gr)
    )
    fb = rig.focal_px * rig.baseline
    pairs = _match(bl, br, tol, fb / zmin)
    disparity = None
    if dense and pairs:
        num, _ = rig.disparity_range(zmin)
        # The search cannot be wider than the image: cap it (matches nearer than the cap's
        # distance keep their centroid disparity, without the dense alternative).
        num = min(num, max(16, (gl.shape[1] - 8) // 16 * 16))
        if num < gl.shape[1]:
            disparity = resolve_matcher(matcher, num_disparities=num, block_size=5)(gl, gr)
    out = []
    for i, j in pairs:
        a, b = bl[i], br[j]
        d = a.centroid[0] - b.centroid[0]
        z = fb / d
        dense_d, spread = math.nan, math.nan
        if disparity is not None:
            x, y, w, h = a.bbox
            inner = disparity[y : y + h, x : x + w]
            vals = inner[np.isfinite(inner)]
            if vals.size >= 10:
                dense_d = float(np.median(vals))
                spread = 1.4826 * float(np.median(np.abs(vals - dense_d))) / math.sqrt(vals.size)
        # Centroid precision: about a tenth of a pixel per image; the dense spread when larger.
        sigma_d = max(
            0.1 * math.sqrt(2.0),
            spread if math.isfinite(spread) else 0.0,
            abs(dense_d - d) if math.isfinite(dense_d) else 0.0,
        )
        out.append(
            ObjectMeasurement(
                distance=z,
                width=a.width_px * z / rig.focal_px,
                height=a.height_px * z / rig.focal_px,
                bbox=a.bbox,
                sigma=z * z / fb * sigma_d,
                disparity=d,
                dense_disparity=dense_d,
                dense_distance=fb / dense_d if math.isfinite(dense_d) and dense_d > 0 else math.nan,
                centroid_left=a.centroid,
                centroid_right=b.centroid,
            )
        )
    out.sort(key=lambda o: o.distance)
    matched_l, matched_r = {i for i, _ in pairs}, {j for _, j in pairs}
    un_l = [b for k, b in enumerate(bl) if k not in matched_l]
    un_r = [b for k, b in enumerate(br) if k not in matched_r]
    if not bl and not br:
        reason = "no blob in either image"
    elif not bl or not br:
        reason = f"no blob in the {'left' if not bl else 'right'} image"
    elif not out:
        reason = "no blob of the left image has a partner on the same rows of the right image"
    else:
        reason = ""
    return ObjectMeasurements(out, un_l, un_r, reason)


# Objects labelled in the picture; the rest are counted in the legend.
MAX_LABELS = 8


def draw_objects(left: np.ndarray, objects: ObjectMeasurements | list[ObjectMeasurement]) -> np.ndarray:
    """The left image (BGR) with each object's box and, for the nearest few, its distance and
    size on a backing box (labels never overlap: one that would is left out and counted);
    blobs without a partner are outlined in red and counted in the legend at the top."""
    from ..visualize import LabelPlacer

    base = left if left.ndim == 3 else cv2.cvtColor(left, cv2.COLOR_GRAY2BGR)
    scale = max(1, 640 // base.shape[1])
    img = cv2.resize(base, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    placer = LabelPlacer(img)
    for b in getattr(objects, "unmatched_left", ()):
        x, y, w, h = (v * scale for v in b.bbox)
        cv2.rectangle(img, (x, y), (x + w - 1, y + h - 1), (0, 0, 255), 1)
    legend = [f"{len(objects)} object(s) measured (green boxes: distance +/- 1 sigma, width x height)"]
    unmatched = len(getattr(objects, "unmatched_left", ()))
    if unmatched:
        legend.append(f"{unmatched} blob(s) without a partner in the right image (red boxes)")
    reason = getattr(objects, "reason", "")
    if reason:
        legend.append(reason)
    top = placer.legend(legend)
    placer.reserve((0, 0, img.shape[1], 2 * top // len(legend) + top))  # room for the "not labelled" line
    skipped = 0
    for k, o in enumerate(objects):
        x, y, w, h = (v * scale for v in o.bbox)
        cv2.rectangle(img, (x, y), (x + w - 1, y + h - 1), (0, 200, 0), 2)
        text = [f"{o.distance:.3f} +/- {o.sigma:.3f} m", f"{o.width:.3f} x {o.height:.3f} m"]
        if k >= MAX_LABELS or not placer.place(text, (x, y, w, h)):
            skipped += 1
    if skipped:
        placer.legend([f"{skipped} object(s) not labelled here (see the printed list)"], top=top)
    return img


def save_objects_picture(path: str | Path, left: np.ndarray, objects: ObjectMeasurements) -> Path:
    """Write :func:`draw_objects`'s picture atomically."""
    return write_image(path, draw_objects(left, objects))
