"""Disparity across a uniform band above the camera, from the band's two ends.

A horizontal-baseline matcher measures nothing along a horizontal edge: a tabletop's front
face and underside, seen from below at a grazing angle and nearly uniform, form a band a few
image rows tall whose top and bottom borders carry no disparity. The matcher fills the band
with the background's disparity carried in by its window from the textured rows above and
below, or leaves it unmatched. The band's left and right ends are vertical outlines of the
near surface, which the matcher does measure. Along one image row a plane's disparity is an
affine function of the column, so across a run of weakly textured pixels the disparity
between two measured ends on one surface is their linear interpolation (one end only, at the
matcher's unmatched left margin: that end's disparity); this is the plane-per-segment reading
of untextured regions of segment-based stereo (Tao, Sawhney and Kumar, "A global matching
framework for stereo computation", ICCV 2001). A run is filled only where the matcher has no
support of its own (weak horizontal texture in its window), both ends are nearer than what the
matcher measured inside the run (a near surface in front of the background it smeared in),
and the ends lie above the camera (a surface seen from below): the underside walk
(:mod:`stereors.maps.underside_runs`) then reaches from the band's front edge to its back
edge. Pixels; the robot frame is :mod:`stereors.stereo_occupancy`'s.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ..kernels.validate import array_2d, integer, odd_block, positive_finite, positive_int, real, same_shape
from .ground import OBSTACLE, GroundPlane

__all__ = ["uniform_band_disparity", "weak_texture"]


def weak_texture(gray: np.ndarray, block: int, threshold: float) -> np.ndarray:
    """bool (H, W): pixels whose own row is nearly flat across a matching window.

    The mean absolute central difference along the row, |I(u + 1) - I(u - 1)|, over ``block``
    columns centred on the pixel, grey levels, below ``threshold``. Only the pixel's row
    counts: a window-sized (2D) measure would call the rows next to a textured border
    textured, though the disparity a matcher gives them is the border's, carried in.
    """
    g = gray.astype(np.float32)
    diff = np.zeros_like(g)
    diff[:, 1:-1] = np.abs(g[:, 2:] - g[:, :-2])
    return cv2.blur(diff, (block, 1), borderType=cv2.BORDER_REPLICATE) < threshold


def uniform_band_disparity(
    gray: np.ndarray,
    disparity: np.ndarray,
    labels: np.ndarray,
    ground: GroundPlane,
    *,
    first_column: int = 0,
    block: int = 5,
    threshold: float = 8.0,
    reach: int = 4,
    min_length: int = 6,
    above_camera: float = 0.03,
    tolerance: float = 1.0,
    step: float = 8.0,
    max_rows: int = 12,
    max_face: float = 0.08,
    max_spread: float = 0.2,
    face_rows: int = 3,
) -> tuple[np.ndarray, np.ndarray]:
    """Disparity across uniform bands above the camera, and the flat rows under them.

    Parameters
    ----------
    gray : numpy.ndarray
        uint8 (H, W) left image the disparity was matched on.
    disparity, labels : numpy.ndarray
        float32 disparity, pixels, NaN where unmatched, and uint8 labels (``OBSTACLE``
        pixels are a run's possible ends), (H, W).
    ground : GroundPlane
        The rig and the camera's pose above the floor.
    first_column : int
        The matcher's first matched column (num_disparities + block // 2): a run reaching
        it may take its right end alone.
    block : int
        Matcher window side, pixels (the texture is averaged over this many columns).
    threshold : float
        Weak texture: mean |I(u + 1) - I(u - 1)| along the row below this, grey levels.
    reach : int
        How far outside a run its ends are looked for, pixels.
    min_length : int
        Shortest run filled, pixels.
    above_camera : float
        How far above the camera every filled point must lie, metres.
    tolerance : float
        Both ends must be nearer than the median of the matcher's disparities inside the
        run by this much, pixels.
    step : float
        Shading step down a filled column that ends its front face, grey levels.
    max_rows : int
        Most flat rows under a filled column marked carried, pixels.
    max_face : float
        Tallest filled column kept, metres at its depth (a tabletop edge is a few cm).
    max_spread : float
        Largest difference between the two ends' disparities, as a share of the smaller
        (plus ``tolerance``).

    Returns
    -------
    band : numpy.ndarray
        float32 (H, W) filled disparity, pixels, NaN where nothing was filled.
    carried : numpy.ndarray
        bool (H, W) flat rows under a filled column: their matched disparity is carried in.
    """
    gray = array_2d(gray, "gray", (np.uint8,))
    disparity = array_2d(disparity, "disparity", (np.float32,))
    labels = array_2d(labels, "labels", (np.uint8,))
    same_shape(gray, "gray", disparity, "disparity")
    same_shape(labels, "labels", disparity, "disparity")
    if not isinstance(ground, GroundPlane):
        raise TypeError(f"ground must be a GroundPlane, got {type(ground).__name__}")
    first_column = integer(first_column, "first_column")
    block = odd_block(block, "block", maximum=255)
    reach, min_length, max_rows = (
        positive_int(reach, "reach"),
        positive_int(min_length, "min_length"),
        positive_int(max_rows, "max_rows"),
    )
    threshold, step = positive_finite(threshold, "threshold"), positive_finite(step, "step")
    max_face, max_spread = positive_finite(max_face, "max_face"), positive_finite(max_spread, "max_spread")
    above_camera, tolerance = real(above_camera, "above_camera"), real(tolerance, "tolerance")
    for name, v in (("above_camera", above_camera), ("tolerance", tolerance)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v}")
    h, w = disparity.shape
    out = np.full((h, w), np.nan, np.float32)
    weak = weak_texture(gray, block, threshold)
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    fb = rig.focal_px * rig.baseline
    d = np.where(np.isfinite(disparity) & (disparity > 0), disparity, np.nan).astype(np.float64)
    near = (labels == OBSTACLE) & np.isfinite(d)
    lowest = ground.camera_height + above_camera
    # Ray of every pixel in the robot frame, per unit camera depth: its rise gives heights.
    vv, uu = np.mgrid[0:h, 0:w]
    rays = np.stack([(uu - rig.cx) / rig.focal_px, (vv - rig.cy) / rig.focal_px, np.ones((h, w))], axis=-1)
    rise = (rays @ rot.T)[..., 2]
    # Every flat run of every row at once: its first column and one past its last.
    padded = np.zeros((h, w + 2), np.int8)
    padded[:, 1:-1] = weak
    edges = np.diff(padded, axis=1)
    run_v, run_a = np.nonzero(edges == 1)
    _, run_b = np.nonzero(edges == -1)  # row-major order: the same runs, in the same order
    long_enough = (run_b - run_a >= min_length) & (rise[run_v, run_a] > 1e-9)
    for v, a, b in zip(run_v[long_enough], run_a[long_enough], run_b[long_enough], strict=True):
        up = rise[v]
        ends = []
        for side in (range(a - 1, max(a - 1 - reach, -1), -1), range(b, min(b + reach, w))):
            end = next((u for u in side if near[v, u]), None)
            ends.append(end)
        left, right = ends
        if left is None and a <= first_column:
            left = -1  # the run reaches the matcher's unmatched margin: one end only
        if left is None or right is None:
            continue
        dl = d[v, right] if left < 0 else d[v, left]
        dr = d[v, right]
        inside = d[v, a:b]
        seen = inside[np.isfinite(inside)]
        # The matcher's own disparities inside the run: the background smeared in.
        if seen.size and float(np.median(seen)) > min(dl, dr) - tolerance:
            continue
        # Two ends on one surface: a level edge's disparity changes slowly along a row;
        # ends far apart in depth are two objects with the background between them.
        if abs(dl - dr) > tolerance + max_spread * min(dl, dr):
            continue
        span = np.arange(a, b)
        ul = a - 1 if left < 0 else left
        f = (span - ul) / max(right - ul, 1)
        fill = dl + (dr - dl) * f
        z = fb / fill
        height = up[span] * z + t[2]
        if not (height >= lowest).all():
            continue
        out[v, a:b] = fill.astype(np.float32)
    out = _front_face_only(out, gray, block, step, fb, rig.focal_px, max_face)
    # Flat faces the matcher did measure, above the camera, with nothing as near below them.
    with np.errstate(invalid="ignore", divide="ignore"):
        heights = rise * (fb / d) + t[2]
    flat = near & weak
    faces = flat & (heights >= lowest)
    faces[:-1] &= ~(d[1:] >= d[:-1] - tolerance)
    faces[-1] = False
    # A face, not a flat patch of a wall: the rows above it flat too, at its disparity.
    for k in range(1, face_rows):
        faces[k:] &= flat[:-k] & (np.abs(d[:-k] - d[k:]) <= tolerance)
        faces[:k] = False
    return out, _carried_below(out, faces, d, weak, gray, max_rows, tolerance, step)


def _carried_below(
    out: np.ndarray,
    faces: np.ndarray,
    d: np.ndarray,
    weak: np.ndarray,
    gray: np.ndarray,
    max_rows: int,
    tolerance: float,
    step: float,
) -> np.ndarray:
    """bool (H, W): the flat rows under each filled column run and each flat measured face's
    bottom, down to the first textured row.

    Their disparity is the background's, carried in by the matcher's window from the first
    textured row below: they are unknown (the underside the view crosses), not background.
    """
    filled = np.isfinite(out)
    carried = np.zeros(out.shape, bool)
    h = out.shape[0]
    bottoms = np.zeros(out.shape, bool)
    bottoms[:-1] = (filled[:-1] & ~filled[1:]) | faces[:-1]
    for v, u in zip(*np.nonzero(bottoms), strict=True):
        near = out[v, u] if filled[v, u] else d[v, u]
        r = v + 1
        while r < h and r - v <= max_rows and weak[r, u] and not filled[r, u] and not d[r, u] >= near - tolerance:
            # One surface: after the first row (the face's edge) the shading changes slowly.
            if r > v + 1 and abs(float(gray[r, u]) - float(gray[r - 1, u])) >= step:
                break
            r += 1
        # Kept only when a textured row ends them: a flat region taller than that is no band.
        if r < h and r - v <= max_rows and not weak[r, u]:
            carried[v + 1 : r, u] = True
    return carried


def _front_face_only(
    out: np.ndarray, gray: np.ndarray, block: int, step: float, fb: float, focal: float, max_face: float
) -> np.ndarray:
    """Keep, down each column of a filled band, the rows above its largest shading step.

    A band's ends are often not its own outline lower down: a leg under the front corner
    hides the underside's side edge, so every row takes the front edge's disparity. The front
    face and the underside face different ways and are shaded differently; below the step
    the rows are the underside, left unknown for the underside walk to cross.
    """
    smooth = cv2.blur(gray.astype(np.float32), (block, 1), borderType=cv2.BORDER_REPLICATE)
    filled = np.isfinite(out)
    h, w = out.shape
    jumps = np.abs(np.diff(smooth, axis=0))  # jumps[v]: from row v to row v + 1
    # Every filled run of every column at once (column-major: the same runs, in order).
    padded = np.zeros((w, h + 2), np.int8)
    padded[:, 1:-1] = filled.T
    edges = np.diff(padded, axis=1)
    run_u, run_a = np.nonzero(edges == 1)
    _, run_b = np.nonzero(edges == -1)
    tall = run_b - run_a >= 2
    for u, a, b in zip(run_u[tall], run_a[tall], run_b[tall], strict=True):
        k = int(np.argmax(jumps[a : b - 1, u]))
        if jumps[a + k, u] >= step:
            out[a + k + 1 : b, u] = np.nan
            b = a + k + 1
        # A face taller than any tabletop's edge is a gap between two near objects (the
        # background seen between two legs), not one surface's band.
        if (b - a) * fb / float(np.nanmin(out[a:b, u])) / focal > max_face:
            out[a:b, u] = np.nan
    return out
