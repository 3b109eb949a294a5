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


def test_names_are_case_insensitive_everywhere():
    from stereors import GEDMapper, StereoOccupancyMapper
    from stereors.matching import MATCHERS, get_matcher, register_matcher, unregister_matcher
    from user_matchers import ConstantMatcher

    register_matcher("Census", ConstantMatcher)
    try:
        _check_case_insensitive(ConstantMatcher, get_matcher)
    finally:
        unregister_matcher("CENSUS")
    assert "census" not in MATCHERS
    for name in ("SGBM", "Sad", "stereors_BM"):
        GEDMapper(F.rig, matcher=name)
        StereoOccupancyMapper(F.rig, matcher=name)
        resolve_matcher(name)
    with pytest.raises(ValueError, match="matcher"):
        GEDMapper(F.rig, matcher="no-such-matcher")


def _check_case_insensitive(ConstantMatcher, get_matcher):
    for name in ("Census", "census", "CENSUS"):
        assert get_matcher(name) is ConstantMatcher
        np.testing.assert_array_equal(resolve_matcher(name, num_disparities=32)(F.left, F.right), 8.0)


def test_a_matcher_named_by_path_resolves_in_a_fresh_process(tmp_path):
    """What a Dask worker or a spawned pool process sees: a new interpreter in which the
    user's registration never ran. A matcher resolved by importable path, or pickled after
    resolving a registered name, must still run there and give the same disparity."""
    import pickle
    import subprocess
    import sys
    from pathlib import Path

    from stereors.matching import register_matcher, unregister_matcher

    register_matcher("users_own", "user_matchers:ConstantMatcher")
    try:
        by_name = resolve_matcher("users_own", num_disparities=48)
    finally:
        unregister_matcher("users_own")
    blob = tmp_path / "matcher.pkl"
    blob.write_bytes(pickle.dumps(by_name))
    script = (
        "import pickle, sys, numpy as np\n"
        "from stereors.matching import resolve_matcher, MATCHERS\n"
        "assert 'users_own' not in MATCHERS\n"
        "img = np.zeros((20, 30), np.uint8)\n"
        f"m = pickle.loads(open({str(blob)!r}, 'rb').read())\n"
        "a = m(img, img)\n"
        "b = resolve_matcher('user_matchers:ConstantMatcher', num_disparities=48)(img, img)\n"
        "print(float(a[0, 0]), float(b[0, 0]), a.shape)\n"
    )
    tests_dir = str(Path(__file__).resolve().parent)
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": tests_dir, "PATH": ""},
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["12.0", "12.0", "(20,", "30)"]
    with pytest.raises(ValueError, match="cannot be imported"):
        resolve_matcher("user_matchers:NoSuchThing")


class _Fixed:
    # A matcher that returns one given disparity map, whatever the pair.
    def __init__(self, d):
        self.d = d

    def __call__(self, left, right):
        return self.d.copy()


def test_filled_matcher_fills_holes_with_the_background_and_keeps_valid_pixels():
    from stereors.matching.registry import Filled

    d = np.full((6, 40), 20.0, np.float32)
    d[:, 25:] = 8.0  # a near surface (20 px) left of a far one (8 px)
    d[:, 23:27] = np.nan  # the hole at the depth edge: the occluded background
    d[2, 5] = np.nan  # a hole inside the near surface
    out = Filled(_Fixed(d), speckle_size=0)(np.zeros((6, 40), np.uint8), np.zeros((6, 40), np.uint8))
    assert out.dtype == np.float32 and not np.isnan(out).any()
    np.testing.assert_array_equal(out[np.isfinite(d)], d[np.isfinite(d)])
    assert (out[:, 23:27] == 8.0).all()  # the smaller (farther) neighbour
    assert out[2, 5] == 20.0


def test_filled_matcher_drops_speckles_before_filling():
    from stereors.matching.registry import Filled

    d = np.full((20, 20), 5.0, np.float32)
    d[8:10, 8:10] = 30.0  # a 4 px island of a wrong disparity
    z = np.zeros((20, 20), np.uint8)
    assert (Filled(_Fixed(d), speckle_size=10)(z, z) == 5.0).all()
    assert (Filled(_Fixed(d), speckle_size=0)(z, z)[8:10, 8:10] == 30.0).all()


def test_stereors_sgbm_filled_is_registered_and_has_no_holes():
    import pickle

    from stereors.matching import get_matcher

    rng = np.random.default_rng(3)
    right = rng.integers(0, 256, (40, 96), dtype=np.uint8)
    left = np.roll(right, 5, axis=1)
    m = get_matcher("stereors_sgbm_filled")(16, 5)
    d = m(left, right)
    assert not np.isnan(d).any()
    assert np.median(d[:, 30:]) == 5.0
    assert pickle.loads(pickle.dumps(m)) == m
