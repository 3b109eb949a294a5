"""The GED's edge filters (stereors.maps.ged_filters) against plain per-pixel loops, and the
mapper settings that use them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stereors import GEDMapper, synthetic
from stereors.cli.demo import true_cell_depths
from stereors.maps.ged_filters import epipolar_texture, face_tops, obstacle_feet, supported_edges


def _disparities(draw, h: int, w: int) -> np.ndarray:
    values = draw(st.lists(st.sampled_from([np.nan, 3.0, 3.25, 3.5, 4.0, 6.0]), min_size=h * w, max_size=h * w))
    return np.array(values, np.float32).reshape(h, w)


@st.composite
def _maps(draw):
    h, w = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    d = _disparities(draw, h, w)
    mask = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    return d, mask


@given(_maps(), st.integers(1, 5), st.sampled_from([0.0, 0.3, 1.0]), st.integers(1, 3))
def test_obstacle_feet_is_the_count_of_agreeing_obstacle_pixels_above(dm, rows, tol, count) -> None:
    d, obstacle = dm
    h, w = d.shape
    want = np.zeros((h, w), bool)
    for y in range(h):
        for x in range(w):
            agree = sum(
                1 for k in range(1, rows + 1) if y - k >= 0 and obstacle[y - k, x] and abs(d[y - k, x] - d[y, x]) <= tol
            )
            want[y, x] = agree >= count and not obstacle[y, x]
    np.testing.assert_array_equal(obstacle_feet(d, obstacle, rows, tol, count), want)


@given(_maps(), st.integers(0, 2), st.integers(1, 4), st.sampled_from([0.0, 0.5, 1.0]))
def test_supported_edges_counts_agreeing_edge_pixels_in_the_window(dm, radius, count, tol) -> None:
    d, edges = dm
    h, w = d.shape
    want = np.zeros((h, w), bool)
    for y in range(h):
        for x in range(w):
            if not (edges[y, x] and np.isfinite(d[y, x])):
                continue
            n = 0
            for yy in range(max(0, y - radius), min(h, y + radius + 1)):
                for xx in range(max(0, x - radius), min(w, x + radius + 1)):
                    n += bool(edges[yy, xx] and abs(d[yy, xx] - d[y, x]) <= tol)
            want[y, x] = n >= count
    np.testing.assert_array_equal(supported_edges(d, edges, radius, count, tol), want)


def _face_tops_loop(d, face, edges, rows: int, tol: float, smooth) -> np.ndarray:
    # Each column walked upwards with one carried face: a face of at least 3 rows carries its
    # disparity across a gap of at most `rows` non-edge pixels to the first 1-2 edge rows
    # (a face pixel that is not smooth starts its 3 rows again).
    out = d.copy()
    h, w = d.shape
    for x in range(w):
        carried, streak, gap, run = None, 0, 0, 0
        for y in range(h - 1, -1, -1):
            v = float(d[y, x])
            active = carried is not None and streak >= 3
            if face[y, x] and not np.isnan(v) and not (active and v < carried - tol):
                carried, streak, gap, run = v, (streak + 1 if smooth[y, x] else 0), 0, 0
                continue
            if not active:
                carried, streak = None, 0
                continue
            if edges[y, x]:
                if np.isnan(v) or v < carried - tol:
                    out[y, x] = carried
                run += 1
                ended = run >= 2
            else:
                gap += 1
                ended = run > 0 or gap > rows
            if ended:
                carried, streak, gap, run = None, 0, 0, 0
    return out


@st.composite
def _columns(draw):
    h, w = draw(st.integers(1, 12)), draw(st.integers(1, 3))
    d = np.array(
        draw(st.lists(st.sampled_from([np.nan, 3.0, 3.5, 6.0, 6.5, 9.0]), min_size=h * w, max_size=h * w)), np.float32
    ).reshape(h, w)
    edges = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    smooth = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    return d, d >= 6.0, edges, smooth


@given(_columns(), st.integers(0, 4), st.sampled_from([0.0, 0.5, 1.0]))
def test_face_tops_carries_a_face_to_its_first_outline_above(case, rows, tol) -> None:
    d, face, edges, smooth = case
    np.testing.assert_array_equal(
        face_tops(d, face, edges, rows, tol, smooth), _face_tops_loop(d, face, edges, rows, tol, smooth)
    )
    every = np.ones_like(smooth)
    np.testing.assert_array_equal(
        face_tops(d, face, edges, rows, tol), _face_tops_loop(d, face, edges, rows, tol, every)
    )


def test_face_tops_outline_of_a_uniform_face_under_a_textured_wall() -> None:
    # A face at 12 px from row 6 down; its top rows read the wall (4 px) or nothing; the
    # outline (rows 3-4) takes the face's disparity, the wall's texture above (row 1) does not.
    d = np.full((12, 2), 4.0, np.float32)
    d[6:] = 12.0
    d[4:6, 0] = np.nan
    edges = np.zeros((12, 2), bool)
    edges[[1, 3, 4], :] = True
    got = face_tops(d, d > 8, edges, 3, 1.0)
    assert got[3:5].tolist() == [[12.0, 12.0], [12.0, 12.0]]
    assert got[1].tolist() == [4.0, 4.0] and np.isnan(got[5, 0]) and got[5, 1] == 4.0


@pytest.mark.parametrize(("seed", "cell"), [(12, (0, 3)), (23, (0, 3)), (39, (0, 3))])
def test_a_cell_holding_only_a_uniform_faces_top_reads_the_obstacle(seed, cell) -> None:
    # Tuning rooms where the top rows of an obstacle reach into a cell whose rest is the wall
    # behind: without the face tops the window's background wins there and the cell reads the wall.
    frame = synthetic.random_room(seed)
    t = frame.truth
    robot = GEDMapper.for_robot(
        frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], reference="left"
    )
    truth = true_cell_depths(frame)[cell]
    with_tops = robot.compute(frame.left, frame.right).min_depth[cell]
    without = GEDMapper(frame.rig, config=robot.config, top_rows=0).compute(frame.left, frame.right).min_depth[cell]
    assert without > 1.5 * truth
    assert abs(with_tops - truth) / truth < 0.05, (with_tops, truth)


def test_epipolar_texture_sees_vertical_steps_only() -> None:
    img = np.zeros((20, 20), np.uint8)
    img[:, 10:] = 100
    vertical = epipolar_texture(img, 5)
    horizontal = epipolar_texture(np.ascontiguousarray(img.T), 5)
    assert vertical[10, 10] > 10 and np.all(horizontal == 0)
    # The mean of |I[x+1] - I[x-1]| / 2 (Sobel's 1-2-1 rows, divided by 8) over the window.
    assert vertical[10, 9] == pytest.approx(2 * 50 / 5, rel=1e-5)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("foot_rows", -1),
        ("foot_rows", 1.5),
        ("support_radius", -2),
        ("support_radius", True),
        ("edge_texture", -1.0),
        ("top_rows", -1),
        ("top_rows", True),
    ],
)
def test_bad_filter_settings_are_named(name, value) -> None:
    frame = synthetic.room_with_obstacles()
    with pytest.raises(ValueError, match=name):
        GEDMapper(frame.rig, **{name: value})


def test_the_filters_only_remove_edges() -> None:
    frame = synthetic.random_room(3)
    t = frame.truth
    plain = GEDMapper.for_robot(frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], reference="left")
    base = plain.compute(frame.left, frame.right)
    for extra in ({"edge_texture": 4.0}, {"support_radius": 2}):
        other = GEDMapper(frame.rig, config=plain.config, **extra).compute(frame.left, frame.right)
        assert not np.any(other.edges & ~base.edges), extra
    no_feet = GEDMapper(frame.rig, config=plain.config, foot_rows=0).compute(frame.left, frame.right)
    assert not np.any(no_feet.edges & ~base.edges)  # the feet add floor-removed edges back


def test_face_tops_names_a_bad_argument() -> None:
    d = np.full((6, 4), 5.0, np.float32)
    mask = np.zeros((6, 4), bool)
    with pytest.raises(TypeError, match="disparity must have dtype"):
        face_tops(d.astype(np.int16), mask, mask, 3, 1.0)
    with pytest.raises(TypeError, match="edges must have dtype bool"):
        face_tops(d, mask, mask.astype(np.uint8), 3, 1.0)
    with pytest.raises(ValueError, match="disparity and face must have the same shape"):
        face_tops(d, mask[:5], mask, 3, 1.0)
    with pytest.raises(ValueError, match="disparity and smooth must have the same shape"):
        face_tops(d, mask, mask, 3, 1.0, mask[:, :3])
    with pytest.raises(TypeError, match="rows must be an integer"):
        face_tops(d, mask, mask, 2.5, 1.0)
    with pytest.raises(ValueError, match="rows must be an integer >= 0"):
        face_tops(d, mask, mask, -1, 1.0)
    with pytest.raises(ValueError, match="tolerance must be a finite number >= 0"):
        face_tops(d, mask, mask, 3, float("nan"))
