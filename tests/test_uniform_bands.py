"""Disparity across a uniform band above the camera from its two ends (maps.uniform_bands)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stereors import synthetic
from stereors.maps.ground import OBSTACLE
from stereors.maps.stereo_occupancy import ground_from_pose
from stereors.maps.uniform_bands import uniform_band_disparity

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


def _row_sums(a: np.ndarray, block: int) -> np.ndarray:
    """Sums over ``block`` columns, borders replicated (int64)."""
    k = block // 2
    padded = np.pad(a.astype(np.int64), ((0, 0), (k, k)), mode="edge")
    return sum(padded[:, j : j + a.shape[1]] for j in range(block))


def _reference(gray, disparity, labels, ground, first_column=0, block=5, threshold=8.0, reach=4, min_length=6,
               above_camera=0.03, tolerance=1.0, step=8.0, max_rows=12, max_face=0.08, max_spread=0.2,
               face_rows=3):  # fmt: skip
    """The kernel's rule written plainly with numpy (see rust/src/mapping/uniform_bands.rs)."""
    h, w = disparity.shape
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    fb = rig.focal_px * rig.baseline
    lowest = ground.camera_height + above_camera
    d = np.where(np.isfinite(disparity) & (disparity > 0), disparity, np.nan).astype(np.float64)
    near = (labels == OBSTACLE) & np.isfinite(d)
    g = gray.astype(np.int64)
    diff = np.zeros((h, w), np.int64)
    diff[:, 1:-1] = np.abs(g[:, 2:] - g[:, :-2])
    weak = _row_sums(diff, block) < threshold * block
    smooth = _row_sums(g, block)
    vv, uu = np.mgrid[0:h, 0:w]
    rise = rot[2, 0] * ((uu - rig.cx) / rig.focal_px) + rot[2, 1] * ((vv - rig.cy) / rig.focal_px) + rot[2, 2]
    out = np.full((h, w), np.nan, np.float32)
    for v in range(h):
        u = 0
        while u < w:
            if not weak[v, u]:
                u += 1
                continue
            a = u
            while u < w and weak[v, u]:
                u += 1
            b = u
            if b - a < min_length or rise[v, a] <= 1e-9:
                continue
            lefts = [x for x in range(a - 1, max(a - reach, 0) - 1, -1) if near[v, x]]
            rights = [x for x in range(b, min(b + reach, w)) if near[v, x]]
            if not rights or (not lefts and a > first_column):
                continue
            r = rights[0]
            ul, dl = (lefts[0], d[v, lefts[0]]) if lefts else (a - 1, d[v, r])
            dr = d[v, r]
            seen = d[v, a:b][np.isfinite(d[v, a:b])]
            if seen.size and np.median(seen) > min(dl, dr) - tolerance:
                continue
            if abs(dl - dr) > tolerance + max_spread * min(dl, dr):
                continue
            fill = dl + (dr - dl) * ((np.arange(a, b) - ul) / max(r - ul, 1))
            if (rise[v, a:b] * (fb / fill) + t[2] >= lowest).all():
                out[v, a:b] = fill
    for u in range(w):
        v = 0
        while v < h:
            if not np.isfinite(out[v, u]):
                v += 1
                continue
            a = v
            while v < h and np.isfinite(out[v, u]):
                v += 1
            b = v
            if b - a < 2:
                continue
            jumps = np.abs(np.diff(smooth[a:b, u]))
            k = int(np.argmax(jumps))
            if jumps[k] >= step * block:
                out[a + k + 1 : b, u] = np.nan
                b = a + k + 1
            if (b - a) * fb / float(out[a:b, u].min()) / rig.focal_px > max_face:
                out[a:b, u] = np.nan
    filled = np.isfinite(out)
    flat = near & weak
    with np.errstate(invalid="ignore", divide="ignore"):
        faces = flat & (rise * (fb / d) + t[2] >= lowest)
    faces[:-1] &= ~(d[1:] >= d[:-1] - tolerance)
    faces[-1] = False
    for k in range(1, face_rows):
        shifted = np.zeros((h, w), bool)
        shifted[k:] = flat[:-k] & (np.abs(d[:-k] - d[k:]) <= tolerance)
        faces &= shifted
    carried = np.zeros((h, w), bool)
    for v in range(h - 1):
        for u in range(w):
            if not ((filled[v, u] and not filled[v + 1, u]) or faces[v, u]):
                continue
            nearest = float(out[v, u]) if filled[v, u] else d[v, u]
            r = v + 1
            while (
                r < h and r - v <= max_rows and weak[r, u] and not filled[r, u] and not d[r, u] >= nearest - tolerance
            ):
                if r > v + 1 and abs(int(gray[r, u]) - int(gray[r - 1, u])) >= step:
                    break
                r += 1
            if r < h and r - v <= max_rows and not weak[r, u]:
                carried[v + 1 : r, u] = True
    return out, carried


@st.composite
def band_scenes(draw):
    """Small images with flat patches, near posts and a far wall, the camera pitched or level."""
    h, w = draw(st.integers(3, 24)), draw(st.integers(3, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    gray = rng.integers(0, 256, (h, w)).astype(np.uint8)
    for _ in range(draw(st.integers(0, 4))):  # flat patches
        v, u = rng.integers(0, h), rng.integers(0, w)
        gray[v : v + rng.integers(1, 6), u : u + rng.integers(3, 30)] = rng.integers(0, 256)
    d = np.full((h, w), np.float32(draw(st.floats(2.0, 10.0))))
    d += rng.normal(0, draw(st.floats(0, 1.0)), (h, w)).astype(np.float32)
    for _ in range(draw(st.integers(0, 4))):  # near posts
        u = rng.integers(0, w)
        d[:, u : u + rng.integers(1, 5)] = rng.uniform(8.0, 30.0)
    d[rng.random((h, w)) < draw(st.floats(0, 0.3))] = np.nan
    labels = rng.choice(np.array([0, 1, 2, 2, 2, 3], np.uint8), (h, w))
    rig = synthetic.seed000_rig(32, 24)
    ground = ground_from_pose(rig, draw(st.floats(0.1, 0.6)), math.radians(draw(st.floats(-2.0, 10.0))))
    return gray, d, labels, ground


@given(
    band_scenes(),
    st.integers(0, 20),
    st.sampled_from([1, 3, 5]),
    st.floats(1.0, 40.0),
    st.integers(1, 6),
    st.integers(1, 8),
    st.floats(0.0, 2.0),
    st.floats(1.0, 30.0),
    st.integers(1, 6),
    st.floats(0.01, 1.0),
    st.integers(1, 4),
)
def test_kernel_matches_reference(scene, first, block, threshold, reach, length, tol, step, rows, face, face_rows):
    gray, d, labels, ground = scene
    kw = dict(first_column=first, block=block, threshold=threshold, reach=reach, min_length=length,
              tolerance=tol, step=step, max_rows=rows, max_face=face, face_rows=face_rows)  # fmt: skip
    band, carried = uniform_band_disparity(gray, d, labels, ground, **kw)
    ref_band, ref_carried = _reference(gray, d, labels, ground, **kw)
    assert band.dtype == np.float32 and carried.dtype == np.bool_
    np.testing.assert_array_equal(np.isfinite(band), np.isfinite(ref_band))
    np.testing.assert_allclose(band[np.isfinite(band)], ref_band[np.isfinite(ref_band)], rtol=1e-6)
    np.testing.assert_array_equal(carried, ref_carried)


def test_kernel_matches_reference_on_a_random_table():
    frame = synthetic.random_table(39)
    from stereors import StereoOccupancyMapper

    res = StereoOccupancyMapper(frame.rig).compute_all(frame.left, frame.right)
    args = (frame.left, res.disparity, res.labels, res.ground.plane)
    band, carried = uniform_band_disparity(*args, first_column=50)
    ref_band, ref_carried = _reference(*args, first_column=50)
    np.testing.assert_array_equal(np.isfinite(band), np.isfinite(ref_band))
    np.testing.assert_allclose(band[np.isfinite(band)], ref_band[np.isfinite(ref_band)], rtol=1e-6)
    np.testing.assert_array_equal(carried, ref_carried)
    assert np.isfinite(band).any() and carried.any()  # the comparison saw both
