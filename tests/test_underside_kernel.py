"""The underside-run kernel (Rust) against its numpy reference, and its bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference_underside as ref
from stereors import StereoRig, _core
from stereors.maps.ground import OBSTACLE, ground_from_pose
from test_underside_runs import _scene


def _args(labels, d, ground, yaw=0.0, robot=(0.0, 0.0), above=0.03, heights=(0.05, 2.0), rng=3.0, tol=1.0, depth=1.5):
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    c, s = math.cos(yaw), math.sin(yaw)
    to_map = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rot, t = to_map @ rot, to_map @ t + np.array([robot[0], robot[1], 0.0])
    lowest = ground.camera_height + above
    return (labels, d, (rig.focal_px, rig.baseline, rig.cx, rig.cy), rot.tolist(), t.tolist(), list(robot),
            (lowest, *heights), rng, tol, depth)  # fmt: skip


def _both(*args):
    got = _core.underside_runs(*args)
    assert got.dtype == np.float64 and got.ndim == 2 and got.shape[1] == 5
    np.testing.assert_array_equal(got, ref.underside_runs(*args))
    return got


@st.composite
def scenes(draw):
    h, w = draw(st.integers(1, 16)), draw(st.integers(1, 8))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    rig = StereoRig(
        focal_px=draw(st.floats(10, 200)),
        baseline=draw(st.floats(0.03, 0.3)),
        cx=draw(st.floats(-2, w + 2)),
        cy=draw(st.floats(-2, h + 2)),
        width=w,
        height=h,
    )
    ground = ground_from_pose(rig, draw(st.floats(0.05, 1.0)), draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.3, 0.3)))
    # Near surfaces over far ones with holes between: the runs' starts, rows and see-through ends.
    d = rng.choice(np.array([0.5, 2.0, 8.0, 20.0, 40.0]), (h, w)) + rng.normal(0, draw(st.floats(0, 2)), (h, w))
    d = d.astype(np.float32)
    d[rng.random((h, w)) < draw(st.floats(0, 0.7))] = np.nan
    d[rng.random((h, w)) < 0.05] = np.float32(-1.0)
    labels = rng.choice(np.array([0, 1, 2, 2, 3], np.uint8), (h, w))
    return labels, d, ground


@given(
    scenes(),
    st.floats(-math.pi, math.pi),
    st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    st.floats(-0.5, 0.5),
    st.floats(0, 3),
    st.floats(0.1, 10),
    st.floats(0.1, 5),
)
def test_kernel_matches_reference(scene, yaw, robot, above, tol, max_range, max_depth):
    labels, d, ground = scene
    _both(*_args(labels, d, ground, yaw, robot, above, (-1.0, 3.0), max_range, tol, max_depth))


@pytest.mark.parametrize("below", ["unmatched", "smeared", "face"])
def test_kernel_matches_reference_at_full_size(below):
    labels, d, ground = _scene(below)
    got = _both(*_args(labels, d, ground, yaw=0.3, robot=(0.5, -0.2)))
    assert (got.shape[0] > 0) == (below != "face")  # the comparison saw runs where there are some


def test_bad_input_is_a_value_error_naming_it():
    labels, d, ground = _scene("unmatched")
    good = _args(labels, d, ground)
    with pytest.raises(ValueError, match="labels"):
        _core.underside_runs(labels[:-1], *good[1:])
    for i, value, name in [(2, (0.0, 0.1, 1.0, 1.0), "rig"), (5, [math.nan, 0.0], "rig"), (8, -1.0, "tolerance"),
                           (9, 0.0, "max_depth"), (7, math.inf, "max_range")]:  # fmt: skip
        args = list(good)
        args[i] = value
        with pytest.raises(ValueError, match=name):
            _core.underside_runs(*args)
    with pytest.raises(TypeError):
        _core.underside_runs(labels.astype(np.int16), *good[1:])
    assert OBSTACLE == ref.OBSTACLE
