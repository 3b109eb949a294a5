"""The depth-tail kernel (Rust) against its numpy reference, and its bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference_maps as ref
from stereors import StereoRig, synthetic
from stereors.maps.depth_tails import depth_tail_pixels
from stereors.maps.ground import OBSTACLE, ground_from_pose


def _reference(labels, d, ground, bin_size=0.05, disparity_error=0.5, spread=2.0, ratio=0.15, max_reach=20.0):
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    return ref.depth_tail_pixels(
        labels, d, rig.focal_px, rig.baseline, rig.cx, rig.cy, rot[:2].tolist(), t[:2].tolist(),
        bin_size, disparity_error, spread, ratio, max_reach,
    )  # fmt: skip


@st.composite
def scenes(draw):
    h, w = draw(st.integers(1, 14)), draw(st.integers(1, 9))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    rig = StereoRig(
        focal_px=draw(st.floats(20, 300)),
        baseline=draw(st.floats(0.03, 0.3)),
        cx=draw(st.floats(-2, w + 2)),
        cy=draw(st.floats(-2, h + 2)),
        width=w,
        height=h,
    )
    ground = ground_from_pose(rig, draw(st.floats(0.05, 1.5)), draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.3, 0.3)))
    # A few surfaces per image (dense concentrations along the columns) plus noise and holes.
    levels = rng.uniform(0.2, 30.0, draw(st.integers(1, 4)))
    d = levels[rng.integers(0, levels.size, (h, w))] + rng.normal(0, draw(st.floats(0, 1.5)), (h, w))
    d = d.astype(np.float32)
    d[rng.random((h, w)) < draw(st.floats(0, 0.4))] = np.nan
    d[rng.random((h, w)) < 0.05] = np.float32(1e-4)  # kilometres away
    labels = rng.choice(np.array([0, 1, 2, 2, 2, 3], np.uint8), (h, w))
    return labels, d, ground


@given(
    scenes(),
    st.floats(0.01, 0.5),
    st.floats(0, 3),
    st.floats(0, 5),
    st.floats(0, 1.2),
    st.floats(0.2, 30),
)
def test_kernel_matches_reference(scene, bin_size, disparity_error, spread, ratio, max_reach):
    labels, d, ground = scene
    kw = dict(bin_size=bin_size, disparity_error=disparity_error, spread=spread, ratio=ratio, max_reach=max_reach)
    got = depth_tail_pixels(labels, d, ground, **kw)
    assert got.dtype == np.bool_ and got.shape == labels.shape
    np.testing.assert_array_equal(got, _reference(labels, d, ground, **kw))


def test_kernel_matches_reference_on_a_rendered_room():
    # The occupancy chain's input at full size: a room's noisy disparity, every valid pixel an obstacle.
    scene = synthetic.random_room(3)
    rig = scene.rig
    noise = np.random.default_rng(3).normal(0.0, 0.4, scene.disparity.shape)
    d = (scene.disparity + noise).astype(np.float32)
    ground = ground_from_pose(rig, 0.3, math.radians(3.0))
    labels = np.where(np.isfinite(d), np.uint8(OBSTACLE), np.uint8(0))
    got = depth_tail_pixels(labels, d, ground, max_reach=6.0)
    np.testing.assert_array_equal(got, _reference(labels, d, ground, max_reach=6.0))
    assert got.any()  # the comparison saw tails


def _args():
    rig = synthetic.seed000_rig(32, 24)
    d = np.full((24, 32), 5.0, np.float32)
    return np.full((24, 32), OBSTACLE, np.uint8), d, ground_from_pose(rig, 0.3, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "err", "name"),
    [
        ({"bin_size": 0.0}, ValueError, "bin_size"),
        ({"bin_size": math.nan}, ValueError, "bin_size"),
        ({"bin_size": "5 cm"}, TypeError, "bin_size"),
        ({"disparity_error": -0.5}, ValueError, "disparity_error"),
        ({"disparity_error": math.inf}, ValueError, "disparity_error"),
        ({"spread": math.nan}, ValueError, "spread"),
        ({"spread": None}, TypeError, "spread"),
        ({"ratio": -0.1}, ValueError, "ratio"),
        ({"max_reach": 0.0}, ValueError, "max_reach"),
        ({"max_reach": math.inf}, ValueError, "max_reach"),
        ({"max_reach": 1e6, "bin_size": 1e-3}, ValueError, "max_reach"),
    ],
)
def test_bad_keywords_name_the_argument(kwargs, err, name):
    labels, d, ground = _args()
    with pytest.raises(err, match=name):
        depth_tail_pixels(labels, d, ground, **kwargs)


def test_bad_arrays_and_ground_name_the_argument():
    labels, d, ground = _args()
    with pytest.raises(TypeError, match="labels"):
        depth_tail_pixels(labels.astype(np.int32), d, ground)
    with pytest.raises(TypeError, match="disparity"):
        depth_tail_pixels(labels, d.astype(np.float64), ground)
    with pytest.raises(ValueError, match="labels"):
        depth_tail_pixels(labels[:, :-1], d, ground)
    with pytest.raises(TypeError, match="ground"):
        depth_tail_pixels(labels, d, ground.rig)
    # Non-contiguous views are read as they are.
    got = depth_tail_pixels(labels[:, ::2], d[:, ::2], ground)
    np.testing.assert_array_equal(got, _reference(labels[:, ::2], d[:, ::2], ground))
