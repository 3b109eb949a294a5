"""Runs of unmatched rows under a surface seen from below (``underside_run_cells``).

The scene is built by hand for a level camera 0.3 m up (robot x = camera depth, y = -camera
x, z = 0.3 - camera y): a uniform underside 0.45 m up from 1.2 to 1.8 m ahead, whose only
measured row is its front edge (or whose rows the matcher smears), in front of a wall 3.5 m
away.
"""

from __future__ import annotations

import numpy as np
import pytest

from stereors import synthetic
from stereors.maps.ground import OBSTACLE, GroundPlane
from stereors.maps.stereo_occupancy import ground_from_pose
from stereors.maps.underside_runs import underside_run_cells

LIFT, NEAR, FAR, WALL = 0.15, 1.2, 1.8, 3.5
COLS = slice(100, 221)
ORIGIN, RES, SHAPE = (0.0, -3.0), 0.05, (120, 80)


def _scene(below_front_edge: str) -> tuple[np.ndarray, np.ndarray, GroundPlane]:
    rig = synthetic.seed000_rig()
    ground = ground_from_pose(rig, 0.3, 0.0)
    fb = rig.focal_px * rig.baseline
    v = np.mgrid[0 : rig.height, 0 : rig.width][0].astype(np.float64)
    up = (rig.cy - v) / rig.focal_px  # rise per metre ahead
    d = np.full((rig.height, rig.width), np.nan, np.float32)
    d[up > 0] = np.float32(fb / WALL)
    with np.errstate(divide="ignore"):
        ahead = np.where(up > 0, LIFT / up, np.inf)  # where each row meets the underside's plane
    under = (ahead >= NEAR) & (ahead <= FAR)
    under[:, : COLS.start] = False
    under[:, COLS.stop :] = False
    front = under & ~np.roll(under, 1, axis=0)  # the top row of the underside in each column
    if below_front_edge == "unmatched":
        d[under] = np.nan
    elif below_front_edge == "smeared":  # the window mixes the front edge into the rows behind it
        d[under] = (0.5 * (fb / NEAR + fb / ahead[under])).astype(np.float32)
    else:  # a vertical face at the front edge's depth, unmatched for three rows, then textured to the floor
        d[np.cumsum(under, axis=0) > 0] = np.float32(fb / NEAR)
        for k in (1, 2, 3):
            d[np.roll(front, k, axis=0)] = np.nan
    d[front] = (fb / ahead[front]).astype(np.float32)
    labels = np.where(np.isfinite(d), np.uint8(OBSTACLE), np.uint8(0))
    return labels, d, ground


def _cells(labels: np.ndarray, d: np.ndarray, ground: GroundPlane) -> np.ndarray:
    return underside_run_cells(labels, d, ground, origin=ORIGIN, resolution=RES, shape=SHAPE)


def _ahead_of_marked(cells: np.ndarray) -> np.ndarray:
    return (np.nonzero(cells)[1] + 0.5) * RES


def test_unmatched_rows_under_a_top_cover_it_back_to_where_the_view_passes_under() -> None:
    labels, d, ground = _scene("unmatched")
    cells = _cells(labels, d, ground)
    ahead = _ahead_of_marked(cells)
    assert ahead.size > 0
    assert ahead.min() < NEAR + 0.05 and ahead.max() > FAR - 0.1
    assert ahead.max() < FAR + 0.1  # nothing between the back edge and the wall
    # Every cell in the middle of the top, under the camera's view, is covered.
    row = int((0.0 - ORIGIN[1]) / RES)
    assert cells[row, int(1.3 / RES) : int(1.7 / RES)].all()
    # Without the see-through row the run is not taken: the wall's rows removed.
    unended = np.where(d == d[0, 0], np.float32(np.nan), d)  # row 0 is the wall
    assert not _cells(labels, unended, ground).any()


def test_a_vertical_face_below_the_edge_starts_no_run() -> None:
    labels, d, ground = _scene("face")
    assert not _cells(labels, d, ground).any()


def test_rows_smeared_by_the_window_under_a_grazing_top_cover_it_too() -> None:
    labels, d, ground = _scene("smeared")
    ahead = _ahead_of_marked(_cells(labels, d, ground))
    assert ahead.size > 0
    assert ahead.min() < NEAR + 0.05 and ahead.max() > FAR - 0.3
    assert ahead.max() < FAR + 0.1


@pytest.mark.parametrize(
    ("change", "err", "name"),
    [
        ({"labels": np.zeros((4, 4), np.uint8)}, ValueError, "labels"),
        ({"labels": "image"}, TypeError, "labels"),
        ({"disparity": np.zeros((240, 320))}, TypeError, "disparity"),
        ({"ground": None}, TypeError, "ground"),
        ({"origin": (0.0,)}, TypeError, "origin"),
        ({"origin": (np.nan, 0.0)}, ValueError, "origin"),
        ({"pose": (0.0, 0.0, np.inf)}, ValueError, "pose"),
        ({"resolution": 0.0}, ValueError, "resolution"),
        ({"shape": (0, 80)}, ValueError, "shape"),
        ({"shape": 80}, TypeError, "shape"),
        ({"min_height": 2.5}, ValueError, "min_height"),
        ({"max_range": -1.0}, ValueError, "max_range"),
        ({"max_depth": np.nan}, ValueError, "max_depth"),
        ({"tolerance": -0.5}, ValueError, "tolerance"),
        ({"above_camera": "high"}, TypeError, "above_camera"),
        ({"neighbours": -1}, ValueError, "neighbours"),
        ({"neighbours": 1.5}, TypeError, "neighbours"),
    ],
)
def test_bad_arguments_name_themselves(change: dict, err: type, name: str) -> None:
    labels, d, ground = _scene("unmatched")
    args = {"labels": labels, "disparity": d, "ground": ground}
    kwargs = {"origin": ORIGIN, "resolution": RES, "shape": SHAPE}
    for key, value in change.items():
        (args if key in args else kwargs)[key] = value
    with pytest.raises(err, match=name):
        underside_run_cells(args["labels"], args["disparity"], args["ground"], **kwargs)
