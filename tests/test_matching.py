"""stereors.matching: every way of naming a matcher gives disparity in pixels with NaN for
invalid, and a wrong matcher is rejected."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from stereors import synthetic
from stereors.matching import compute_disparity, resolve_matcher

F = synthetic.plane_at(1.5)
TRUTH = F.truth["disparity"]  # 19.97 px
INNER = (slice(20, -20), slice(80, -20))


@pytest.mark.parametrize("matcher", [None, "sgbm", "SGBM", "bm", "sad"])
def test_named_matchers_find_the_plane(matcher):
    d = compute_disparity(F.left, F.right, matcher, num_disparities=32, block_size=9)
    assert d.dtype == np.float32 and d.shape == F.left.shape
    assert abs(float(np.nanmedian(d[INNER])) - TRUTH) < 0.5
    assert np.isnan(d[:, :20]).all()  # no match left of the search range: NaN, never 0 or -1


def test_cv2_style_object_and_callable():
    bm = cv2.StereoBM.create(numDisparities=32, blockSize=9)
    a = compute_disparity(F.left, F.right, bm)
    b = compute_disparity(F.left, F.right, lambda l, r: bm.compute(l, r).astype(np.float32) / 16)
    np.testing.assert_array_equal(a, b)


def test_refine_moves_towards_the_truth():
    plain = compute_disparity(F.left, F.right, "sgbm", num_disparities=32)
    refined = compute_disparity(F.left, F.right, "sgbm", num_disparities=32, refine=True)
    assert abs(float(np.nanmedian(refined[INNER])) - TRUTH) <= abs(float(np.nanmedian(plain[INNER])) - TRUTH) + 0.01


@pytest.mark.parametrize(
    ("matcher", "kwargs", "exc", "needle"),
    [
        ("census", {}, ValueError, "matcher"),
        (42, {}, TypeError, "matcher"),
        (None, {"num_disparities": 0}, ValueError, "num_disparities"),
        (None, {"block_size": 4}, ValueError, "block_size"),
        (None, {"refine": "yes"}, TypeError, "refine"),
    ],
)
def test_bad_matcher(matcher, kwargs, exc, needle):
    with pytest.raises(exc, match=needle):
        resolve_matcher(matcher, **kwargs)


def test_bad_images():
    with pytest.raises(TypeError, match="left"):
        compute_disparity(F.left.astype(np.float32), F.right)
    with pytest.raises(ValueError, match="same shape"):
        compute_disparity(F.left, F.right[:, :100])
    with pytest.raises(ValueError, match="shape"):
        compute_disparity(F.left, F.right, lambda l, r: np.zeros((2, 2)))


def test_the_stereors_stereobm_drop_in_plugs_in():
    import stereors

    ours = stereors.StereoBM.create(numDisparities=32, blockSize=9)
    peer = cv2.StereoBM.create(numDisparities=32, blockSize=9)
    np.testing.assert_array_equal(compute_disparity(F.left, F.right, ours), compute_disparity(F.left, F.right, peer))
    g = synthetic.gap(0.33, 0.38)
    m = stereors.measure_gap(g.left, g.right, g.rig, matcher=stereors.StereoBM.create(numDisparities=48, blockSize=9))
    assert m.found and m.width_class == pytest.approx(0.33)
