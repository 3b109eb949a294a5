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

import numpy as np

from .. import _core
from ..kernels.validate import array_2d, integer, odd_block, positive_finite, positive_int, real, same_shape
from .ground import GroundPlane

__all__ = ["uniform_band_disparity"]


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
    face_rows : int
        Rows a flat measured face must span at one disparity (within ``tolerance``) for the
        flat rows under it to be carried.

    Returns
    -------
    band : numpy.ndarray
        float32 (H, W) filled disparity, pixels, NaN where nothing was filled.
    carried : numpy.ndarray
        bool (H, W) flat rows under a filled column: their matched disparity is carried in.

    Notes
    -----
    The kernel is rust/src/mapping/uniform_bands.rs; labels equal to ``OBSTACLE`` (2) are a
    run's possible ends.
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
    reach, min_length, max_rows, face_rows = (
        positive_int(reach, "reach"),
        positive_int(min_length, "min_length"),
        positive_int(max_rows, "max_rows"),
        positive_int(face_rows, "face_rows"),
    )
    if face_rows > 1 << 16:
        raise ValueError(f"face_rows must be at most 65536 rows, got {face_rows}")
    threshold, step = positive_finite(threshold, "threshold"), positive_finite(step, "step")
    max_face, max_spread = positive_finite(max_face, "max_face"), positive_finite(max_spread, "max_spread")
    above_camera, tolerance = real(above_camera, "above_camera"), real(tolerance, "tolerance")
    for name, v in (("above_camera", above_camera), ("tolerance", tolerance)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v}")
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    band, carried = _core.uniform_bands(
        gray,
        disparity,
        labels,
        (rig.focal_px, rig.baseline, rig.cx, rig.cy),
        rot[2].tolist(),
        float(t[2]),
        ground.camera_height + above_camera,
        first_column,
        block,
        threshold,
        reach,
        min_length,
        tolerance,
        step,
        max_rows,
        max_face,
        max_spread,
        face_rows,
    )
    return band, carried
