"""StereoRig: its Q is cv2.stereoRectify's, from_Q inverts it, the range helpers cover depths."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from stereors import StereoRig

rigs = st.builds(
    StereoRig,
    focal_px=st.floats(50, 3000),
    baseline=st.floats(0.01, 1.0),
    cx=st.floats(100, 500),
    cy=st.floats(80, 400),
    width=st.integers(320, 1280),
    height=st.integers(240, 960),
)


@given(rigs)
def test_q_is_what_cv2_stereo_rectify_returns(rig):
    K = np.array([[rig.focal_px, 0, rig.cx], [0, rig.focal_px, rig.cy], [0, 0, 1.0]])
    T = np.array([[-rig.baseline], [0.0], [0.0]])  # the right camera sits at +B along x
    *_, Q, _, _ = cv2.stereoRectify(K, None, K, None, rig.size, np.eye(3), T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=-1)
    # cv2 rectifies through float32 corner points: agreement to its own round-off.
    np.testing.assert_allclose(rig.Q, Q, rtol=1e-6, atol=1e-6)


@given(rigs)
def test_from_q_round_trips(rig):
    back = StereoRig.from_Q(rig.Q, rig.size)
    for name in ("focal_px", "baseline", "cx", "cy"):
        assert getattr(back, name) == pytest.approx(getattr(rig, name), rel=1e-12)
    assert (back.width, back.height) == (rig.width, rig.height)


@given(rigs, st.floats(0.1, 5.0), st.floats(1.01, 20.0))
def test_disparity_range_covers_the_depths(rig, z_min, factor):
    z_max = z_min * factor
    num, low = rig.disparity_range(z_min, z_max)
    assert num % 16 == 0 and num > 0
    assert low <= rig.disparity(z_max)
    assert rig.disparity(z_min) <= low + num - 1


@given(rigs, st.floats(0.1, 50.0))
def test_depth_resolution_is_the_step_of_one_disparity_pixel(rig, z):
    d = rig.disparity(z)
    step = rig.depth(d - 0.5) - rig.depth(d + 0.5) if d > 0.5 else math.inf
    if math.isfinite(step):
        assert rig.depth_resolution(z) == pytest.approx(step, rel=0.05 + 1.0 / d**2)


@pytest.mark.parametrize(
    ("kwargs", "exc", "name"),
    [
        ({"focal_px": 0.0}, ValueError, "focal_px"),
        ({"focal_px": float("nan")}, ValueError, "focal_px"),
        ({"baseline": -0.1}, ValueError, "baseline"),
        ({"baseline": float("inf")}, ValueError, "baseline"),
        ({"baseline": "0.1"}, TypeError, "baseline"),
        ({"cx": float("nan")}, ValueError, "cx"),
        ({"width": 0}, ValueError, "width"),
        ({"height": 2.5}, TypeError, "height"),
        ({"width": True}, TypeError, "width"),
    ],
)
def test_bad_rig_arguments(kwargs, exc, name):
    args = {"focal_px": 428.0, "baseline": 0.07, "cx": 160.0, "cy": 120.0, "width": 320, "height": 240}
    args.update(kwargs)
    with pytest.raises(exc, match=name):
        StereoRig(**args)


def test_bad_q_and_range_arguments():
    rig = StereoRig(428.0, 0.07, 160.0, 120.0, 320, 240)
    with pytest.raises(ValueError, match="4x4"):
        StereoRig.from_Q(np.eye(3), rig.size)
    with pytest.raises(TypeError, match="Q"):
        StereoRig.from_Q("Q", rig.size)
    with pytest.raises(ValueError, match="doffs"):
        StereoRig(428.0, 0.07, 160.0, 120.0, 320, 240, doffs=float("nan"))
    q = rig.Q.copy()
    q[3, 2] = -q[3, 2]
    with pytest.raises(ValueError, match="swapped"):
        StereoRig.from_Q(q, rig.size)
    with pytest.raises(ValueError, match="z_max"):
        rig.disparity_range(2.0, 1.0)
    with pytest.raises(ValueError, match="z_min"):
        rig.disparity_range(0.0)
    with pytest.raises(ValueError, match="z"):
        rig.depth_resolution(-1.0)


@given(rigs, st.floats(-50.0, 50.0))
@example(StereoRig(78.0, 0.25, 101.0, 80.0, 321, 240), 0.045531863054172915)  # cv2's float32 rounding
def test_q_with_doffs_is_what_cv2_stereo_rectify_returns(rig, doffs):
    # Without CALIB_ZERO_DISPARITY cv2 keeps each camera's principal point: cx' = cx + doffs.
    rig = StereoRig(rig.focal_px, rig.baseline, rig.cx, rig.cy, rig.width, rig.height, doffs=doffs)
    K1 = np.array([[rig.focal_px, 0, rig.cx], [0, rig.focal_px, rig.cy], [0, 0, 1.0]])
    K2 = K1.copy()
    K2[0, 2] += doffs
    T = np.array([[-rig.baseline], [0.0], [0.0]])
    *_, P1, P2, Q, _, _ = cv2.stereoRectify(K1, None, K2, None, rig.size, np.eye(3), T, flags=0, alpha=-1)
    if abs((P2[0, 2] - P1[0, 2]) - doffs) > 1e-6:
        return  # cv2 moved the principal points (it does when they are far apart); not our case
    # cv2 keeps the shifted principal point in float32 (its 4th row then carries that rounding
    # over the baseline); every other entry matches to float64 precision.
    rounding = float(np.spacing(np.float32(abs(rig.cx) + abs(doffs)))) / rig.baseline
    np.testing.assert_allclose(rig.Q[:3], Q[:3], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rig.Q[3], Q[3], rtol=1e-6, atol=max(1e-6, rounding))
    back = StereoRig.from_Q(Q, rig.size)
    assert back.doffs == pytest.approx(doffs, abs=1e-6)


def test_depth_and_disparity_with_doffs_invert():
    rig = StereoRig(999.421, 0.193001, 294.182, 252.932, 741, 497, doffs=32.778)
    z = rig.depth(40.0)
    assert z == pytest.approx(999.421 * 0.193001 / 72.778)
    assert rig.disparity(z) == pytest.approx(40.0)
    assert rig.depth(0.0) == math.inf
    # One disparity pixel's depth step is z^2 / (f B) whatever doffs.
    assert rig.depth(39.5) - rig.depth(40.5) == pytest.approx(rig.depth_resolution(z), rel=1e-3)
    num, low = rig.disparity_range(2.0, 5.0)
    assert low <= rig.disparity(5.0) and rig.disparity(2.0) <= low + num - 1
    # Q reprojects with doffs: W = (d + doffs) / B.
    x, y, zq, w = rig.Q @ np.array([300.0, 200.0, 40.0, 1.0])
    assert zq / w == pytest.approx(z)
