"""Disparity across a uniform band above the camera from its two ends (maps.uniform_bands)."""

from __future__ import annotations

import numpy as np
import pytest

from stereors import synthetic
from stereors.maps.ground import OBSTACLE
from stereors.maps.stereo_occupancy import ground_from_pose
from stereors.maps.uniform_bands import uniform_band_disparity, weak_texture

RIG = synthetic.seed000_rig()  # 320x240, f 428 px, B 0.07 m
GROUND = ground_from_pose(RIG, 0.4, 0.0)
FB = RIG.focal_px * RIG.baseline
ROWS, COLS = slice(40, 45), slice(100, 200)  # rows far above the horizon (cy 119.5)


def _scene(near: float = 16.0, left_end: float | None = None, inside: float = 7.0):
    """A textured wall at 7 px with a flat band (rows 40-44, columns 100-199) whose ends,
    four columns each side, are measured at ``near`` (``left_end`` on the left), the band at
    ``inside`` but for three unmatched columns at each end."""
    rng = np.random.default_rng(3)
    gray = rng.integers(0, 256, (RIG.height, RIG.width)).astype(np.uint8)
    gray[ROWS, COLS] = 120
    d = np.full(gray.shape, 7.0, np.float32)
    d[ROWS, COLS] = inside
    # The left-right check drops the pixels next to a near outline (occluded in one view).
    d[ROWS, 100:103] = d[ROWS, 197:200] = np.nan
    d[ROWS, 96:100] = near if left_end is None else left_end
    d[ROWS, 200:204] = near
    return gray, d, np.full(gray.shape, OBSTACLE, np.uint8)


def test_a_flat_band_between_two_near_ends_takes_their_disparity() -> None:
    gray, d, labels = _scene(near=16.0, left_end=14.0)
    band, carried = uniform_band_disparity(gray, d, labels, GROUND)
    # The flat run: the band but for the two columns each side the ends' texture reaches.
    inside = band[ROWS, 103:197]
    assert np.isfinite(inside).all()
    # Linear along the row from the left end's 14 px (column 99) to the right end's 16 px (200).
    expected = 14.0 + 2.0 * (np.arange(103, 197) - 99) / (200 - 99)
    np.testing.assert_allclose(inside[0], expected, atol=1e-4)
    outside = np.ones(band.shape, bool)
    outside[ROWS, COLS] = False
    assert not np.isfinite(band[outside]).any()
    assert not carried.any()  # the rows under the band are textured


def test_the_flat_rows_under_a_band_are_carried() -> None:
    gray, d, labels = _scene()
    gray[45:48, COLS] = 120  # the underside: flat, matched at the wall's disparity
    gray[45:48, 100:102] = 0  # with a shading step, so it is not taken as the face
    band, carried = uniform_band_disparity(gray, d, labels, GROUND)
    assert np.isfinite(band[ROWS, 110:190]).all()
    assert carried[45:48, 110:190].all()
    assert not carried[:45].any() and not carried[48:].any()


def test_a_band_the_matcher_measured_is_left_alone() -> None:
    gray, d, labels = _scene(near=16.0, inside=16.0)
    band, _ = uniform_band_disparity(gray, d, labels, GROUND)
    assert not np.isfinite(band).any()


def test_ends_at_very_different_depths_are_two_objects() -> None:
    # A leg 16 px away on the right and a far post at 9 px on the left: the wall between them.
    gray, d, labels = _scene(near=16.0, left_end=9.0)
    band, _ = uniform_band_disparity(gray, d, labels, GROUND)
    assert not np.isfinite(band).any()


def test_a_band_below_the_camera_is_left_alone() -> None:
    gray, d, labels = _scene()
    low = slice(180, 185)  # below the horizon: not a surface seen from below
    gray[low, COLS], d[low, COLS], d[low, 96:100], d[low, 200:204] = 120, 7.0, 16.0, 16.0
    gray[ROWS, COLS] = np.random.default_rng(4).integers(0, 256, (5, 100)).astype(np.uint8)
    band, _ = uniform_band_disparity(gray, d, labels, GROUND)
    assert not np.isfinite(band).any()


def test_weak_texture_looks_along_the_row_only() -> None:
    gray = np.zeros((20, 30), np.uint8)
    gray[:10] = np.tile(np.array([0, 0, 200, 200], np.uint8), (10, 8))[:, :30]  # strong stripes above
    weak = weak_texture(gray, 5, 8.0)
    assert not weak[:10, 3:-3].any()
    assert weak[10:].all()  # the flat row just under the stripes is flat itself


def test_bad_arguments_are_named() -> None:
    gray, d, labels = _scene()
    with pytest.raises(TypeError, match="gray"):
        uniform_band_disparity(gray.astype(np.float32), d, labels, GROUND)
    with pytest.raises(TypeError, match="disparity"):
        uniform_band_disparity(gray, d.astype(np.float64), labels, GROUND)
    with pytest.raises(ValueError, match="labels"):
        uniform_band_disparity(gray, d, labels[:-1], GROUND)
    with pytest.raises(TypeError, match="ground"):
        uniform_band_disparity(gray, d, labels, RIG)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="threshold"):
        uniform_band_disparity(gray, d, labels, GROUND, threshold=-1.0)
    with pytest.raises(ValueError, match="block"):
        uniform_band_disparity(gray, d, labels, GROUND, block=4)
    with pytest.raises(ValueError, match="tolerance"):
        uniform_band_disparity(gray, d, labels, GROUND, tolerance=float("nan"))
