"""stereors.measure.terrain on the "Terrain Mapping System" turret sweep of the synthetic room: map accuracy against
the scene's true surfaces, PLY round trip, occupancy, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereors import synthetic
from stereors.cli.terrain import yaw_pairs
from stereors.measure.terrain import PAPER_BINS, DistanceBin, TerrainMapper

ANGLES = [k * math.pi / 6 for k in range(12)]  # 30-degree steps: the views overlap


@pytest.fixture(scope="module")
def sweep():
    views = synthetic.turret_sweep(ANGLES, seed=2)
    mapper = TerrainMapper(views[0].rig, turret_offset=(0.0, 0.0, 0.3), pitch=math.radians(3.0), min_range=0.5)
    for v in views:
        mapper.add(v.left_bgr, v.right_bgr, v.truth["yaw"])
    return views, mapper


def _distance_to_truth(scene, points):
    solid = [o for o in scene.objects if o.kind != "floor"]
    return np.array([min(float(np.linalg.norm(o.nearest_point(p) - p)) for o in solid) for p in points])


def test_walls_and_boxes_within_3cm_up_to_2m(sweep):
    views, mapper = sweep
    obs = mapper.obstacle_points()
    near = obs[np.hypot(obs[:, 0], obs[:, 1]) <= 2.0]
    sample = near[np.random.default_rng(0).choice(len(near), 1500, replace=False)]
    d = _distance_to_truth(views[0].scene, sample)
    # Measured: median 0.5 mm (6 mm without the sub-pixel refinement), 99.9 % within 3 cm.
    assert np.median(d) < 0.003
    assert np.mean(d <= 0.03) >= 0.995


def test_every_box_within_2m_is_on_the_map(sweep):
    views, mapper = sweep
    obs = mapper.obstacle_points()
    for o in views[0].scene.objects:
        if o.kind != "obstacle":
            continue
        lo, hi = o.bounds()
        if math.hypot(*((lo[:2] + hi[:2]) / 2)) > 2.0:
            continue
        inside = np.all((obs >= lo - 0.03) & (obs <= hi + 0.03), axis=1)
        assert inside.sum() >= 50, o.name


def test_floor_points_lie_on_the_floor(sweep):
    _, mapper = sweep
    p = mapper.points
    floor = p[np.abs(p[:, 2]) < 0.05]
    assert len(floor) > 1000 and abs(float(np.median(floor[:, 2]))) < 0.01


def test_ply_reloads_with_the_same_points(sweep, tmp_path):
    _, mapper = sweep
    path = mapper.save_ply(tmp_path / "map.ply")
    data = path.read_bytes()
    head, body = data.split(b"end_header\n", 1)
    lines = head.decode("ascii").splitlines()
    assert lines[0] == "ply" and "format binary_little_endian 1.0" in lines
    n = int([line for line in lines if line.startswith("element vertex")][0].split()[2])
    props = [line.split()[1:] for line in lines if line.startswith("property")]
    assert props == [
        ["float", "x"],
        ["float", "y"],
        ["float", "z"],
        ["uchar", "red"],
        ["uchar", "green"],
        ["uchar", "blue"],
    ]
    rec = np.frombuffer(body, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    assert len(rec) == n == len(mapper.points)
    xyz = np.stack([rec["x"], rec["y"], rec["z"]], axis=1)
    np.testing.assert_array_equal(xyz, mapper.points.astype(np.float32))
    np.testing.assert_array_equal(np.stack([rec["b"], rec["g"], rec["r"]], axis=1), mapper.colours)
    assert not list(tmp_path.glob(".*.tmp"))


def test_occupancy_grid_marks_boxes_and_free_floor(sweep):
    _, mapper = sweep
    occ = mapper.occupancy_grid()
    grid, (x0, y0) = occ.data, occ.origin
    cell = lambda x, y: grid[int((y - y0) // mapper.cell_size), int((x - x0) // mapper.cell_size)]  # noqa: E731
    assert cell(1.11, 0.0) == 100  # front face of table 1 (x from 1.1 to 1.5 m)
    assert cell(1.0, 0.0) == 0  # floor in front of it (the camera sees the floor from 0.89 m)
    assert cell(0.5, 0.0) == -1  # below the view: unknown, not free
    assert set(np.unique(grid)) <= {-1, 0, 100}


def test_pictures(sweep, tmp_path):
    _, mapper = sweep
    top = mapper.top_down(size=400)
    assert top.shape == (400, 400, 3)
    assert tuple(top[200, 200]) == (255, 0, 0)  # the robot, a blue dot at the centre
    colours = {tuple(c) for c in top.reshape(-1, 3)}
    assert {b.bgr for b in PAPER_BINS} & colours
    views = sweep[0]
    assert mapper.overlay(0).shape == (480, 640, 3)
    np.testing.assert_array_equal(mapper.overlay(views[3].left_bgr), mapper.overlay(3))
    with pytest.raises(ValueError, match="not the left image"):
        mapper.overlay(np.zeros_like(views[0].left))
    with pytest.raises(ValueError, match="index"):
        mapper.overlay(99)
    with pytest.raises(TypeError, match="left"):
        mapper.overlay("first")
    files = mapper.save_pictures(tmp_path)
    assert all(p.stat().st_size > 0 for p in files.values())


def test_custom_bins():
    views = synthetic.turret_sweep([0.0])
    m = TerrainMapper(views[0].rig, pitch=math.radians(3))
    m.add(views[0].left, views[0].right, 0.0)
    bins = (DistanceBin(1.0, (1, 2, 3), "near"), DistanceBin(math.inf, (4, 5, 6), "far"))
    colours = {tuple(c) for c in m.top_down(bins=bins).reshape(-1, 3)}
    assert (1, 2, 3) in colours and (4, 5, 6) in colours
    with pytest.raises(ValueError, match="bins"):
        m.top_down(bins=(DistanceBin(1.0, (0, 0, 0), "a"),))
    with pytest.raises(TypeError, match="bins"):
        m.top_down(bins=[(1.0, (0, 0, 0))])


def test_bad_input():
    views = synthetic.turret_sweep([0.0])
    v = views[0]
    m = TerrainMapper(v.rig)
    with pytest.raises(ValueError, match="no turret position"):
        m.top_down()
    with pytest.raises(ValueError, match="no turret position"):
        m.save_ply("/nonexistent/never.ply")
    m.add(v.left, v.right, 0.0)
    with pytest.raises(ValueError, match="already added"):
        m.add(v.left, v.right, 2 * math.pi)
    with pytest.raises(ValueError, match="rig's size"):
        m.add(v.left[:100], v.right[:100], 1.0)
    with pytest.raises(ValueError, match="same shape"):
        m.add(v.left, v.right[:, :100], 1.0)
    with pytest.raises(TypeError, match="yaw"):
        m.add(v.left, v.right, "90")
    with pytest.raises(ValueError, match="yaw"):
        m.add(v.left, v.right, float("nan"))
    with pytest.raises(TypeError, match="left"):
        m.add(v.left.astype(np.float32), v.right, 1.0)
    with pytest.raises(TypeError, match="rig"):
        TerrainMapper("rig")
    with pytest.raises(ValueError, match="turret_offset"):
        TerrainMapper(v.rig, turret_offset=(0.0, 0.0))
    with pytest.raises(ValueError, match="pitch"):
        TerrainMapper(v.rig, pitch=2.0)
    with pytest.raises(TypeError, match="subpixel"):
        TerrainMapper(v.rig, subpixel=1)
    with pytest.raises(ValueError, match="max_range"):
        TerrainMapper(v.rig, min_range=2.0, max_range=1.0)
    assert len(m.frames) == 1  # failed adds leave the map as it was


def test_yaw_from_file_names_and_csv(tmp_path):
    for name in ("left_yaw000.png", "right_yaw000.png", "left_yaw090.png", "right_yaw090.png"):
        (tmp_path / name).write_bytes(b"")
    items = yaw_pairs(tmp_path)
    assert [round(math.degrees(y)) for _, _, y in items] == [0, 90]
    (tmp_path / "left_yaw180.png").write_bytes(b"")
    with pytest.raises(ValueError, match="not both"):
        yaw_pairs(tmp_path)
    (tmp_path / "right_yaw180.png").write_bytes(b"")
    (tmp_path / "left_view.png").write_bytes(b"")
    with pytest.raises(ValueError, match="no yaw"):
        yaw_pairs(tmp_path)
    csv = tmp_path / "sweep.csv"
    csv.write_text("left,right,yaw_deg\na.png,b.png,0\nc.png,d.png,360\n")
    with pytest.raises(ValueError, match="twice"):
        yaw_pairs(csv)
    csv.write_text("left,right\na.png,b.png\n")
    with pytest.raises(ValueError, match="yaw_deg"):
        yaw_pairs(csv)
    csv.write_text("left,right,yaw_deg\na.png,b.png,north\n")
    with pytest.raises(ValueError, match="not a number"):
        yaw_pairs(csv)
