"""stereors.DenseStereo and its Rust kernels (rust/src/dense/): each kernel against its numpy
reference (tests/reference_dense.py), properties of the whole matcher, bad input, and two
real-scene checks (beats cv2.StereoSGBM on one scene; confidence ranks errors)."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import reference_dense as ref
import stereors
from stereors import DenseResult, DenseStereo, StereoRig, _core
from stereors.matching import MATCHERS, resolve_matcher

small_images = st.tuples(st.integers(1, 7), st.integers(1, 12)).flatmap(
    lambda s: arrays(np.uint8, s, elements=st.integers(0, 255))
)


@st.composite
def pairs(draw, max_h=6, max_w=12):
    h, w = draw(st.integers(1, max_h)), draw(st.integers(1, max_w))
    # Few grey levels: ties and equal census bits are common, as in flat image areas.
    levels = draw(st.sampled_from([3, 256]))
    img = arrays(np.uint8, (h, w), elements=st.integers(0, levels - 1))
    return draw(img), draw(img)


@given(small_images)
def test_census_equals_reference(img):
    assert np.array_equal(_core.dense_census(img), ref.census(img))


@given(pairs(), st.integers(1, 9), st.integers(-3, 3))
def test_costs_equal_reference(pair, nd, dmin):
    left, right = pair
    assert np.array_equal(_core.dense_costs(left, right, nd, dmin), ref.costs(left, right, nd, dmin))


@given(
    st.tuples(st.integers(1, 5), st.integers(1, 7), st.integers(1, 6)).flatmap(
        lambda s: st.tuples(arrays(np.uint8, s, elements=st.integers(0, 64)), arrays(np.uint8, s[:2]))
    ),
    st.sampled_from([4, 8]),
    st.integers(1, 20),
    st.integers(0, 200),
    st.sampled_from([0.0, 4.0, 16.0]),
)
def test_aggregation_equals_reference(cost_guide, paths, p1, extra, edge_scale):
    costs, guide = cost_guide
    p2 = p1 + extra
    got = _core.dense_aggregate(costs, guide, paths, p1, p2, edge_scale)
    assert np.array_equal(got, ref.aggregate(costs, guide, paths, p1, p2, edge_scale))


@given(
    st.tuples(st.integers(1, 4), st.integers(1, 9), st.integers(1, 7)).flatmap(
        lambda s: arrays(np.uint16, s, elements=st.integers(0, 40))
    ),
    st.integers(-3, 3),
)
def test_winners_equal_reference(s, dmin):
    got = _core.dense_winners(s, dmin)
    want = ref.winners(s, dmin)
    for g, w in zip(got, want, strict=False):
        assert np.array_equal(g, w, equal_nan=True)


@given(
    st.tuples(st.integers(1, 4), st.integers(1, 10)).flatmap(
        lambda s: st.tuples(
            arrays(np.int16, s, elements=st.integers(-1, 6)), arrays(np.int16, s, elements=st.integers(-1, 6))
        )
    ),
    st.integers(-2, 2),
    st.integers(0, 2),
)
def test_lr_states_equal_reference(best_right, dmin, tol):
    best, right = best_right
    nd = 7
    assert np.array_equal(_core.dense_lr_states(best, right, nd, dmin, tol), ref.lr_states(best, right, nd, dmin, tol))


@given(
    st.tuples(st.integers(1, 6), st.integers(1, 12)).flatmap(
        lambda s: st.tuples(
            arrays(np.float32, s, elements=st.floats(0, 20, width=32)), arrays(np.uint8, s, elements=st.integers(0, 3))
        )
    ),
    st.integers(-2, 2),
)
def test_fill_equals_reference(disp_state, dmin):
    d, state = disp_state
    got_d, got_f = _core.dense_fill(d, state, dmin)
    want_d, want_f = ref.fill(d, state, dmin)
    assert np.array_equal(got_d, want_d, equal_nan=True)
    assert np.array_equal(got_f, want_f)


@given(small_images)
def test_halving_equals_reference(img):
    assert np.array_equal(_core.dense_halve(img), ref.halve(img))


@st.composite
def half_maps(draw):
    h, w = draw(st.integers(1, 7)), draw(st.integers(1, 9))
    hh, wh = (h + 1) // 2, (w + 1) // 2
    guide = draw(arrays(np.uint8, (h, w), elements=st.integers(0, 255)))
    # Halved guide drawn freely: the kernel takes any, and equal weights (ties) are common.
    half_guide = draw(arrays(np.uint8, (hh, wh), elements=st.sampled_from([0, 20, 255])))
    d = draw(arrays(np.float32, (hh, wh), elements=st.one_of(st.just(np.nan), st.floats(-3, 6, width=32))))
    conf = draw(arrays(np.float32, (hh, wh), elements=st.floats(0, 1, width=32)))
    filled = draw(arrays(np.bool_, (hh, wh)))
    return d, conf, filled, half_guide, guide


@given(half_maps(), st.integers(1, 12), st.integers(-4, 2))
def test_upsampling_equals_reference(maps, nd, dmin):
    got = _core.dense_upsample(*maps, nd, dmin)
    want = ref.upsample(*maps, nd, dmin)
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g, w, equal_nan=True)


def test_half_resolution_matcher_is_its_stages_chained():
    right = _textured(40, 90)
    left = np.roll(right, 7, axis=1)
    nd = 20
    d, c, f = _core.dense_disparity(left, right, nd, 0, 4, 10, 120, 16.0, 1, True, 0.0, None, half_resolution=True)
    lh, rh = _core.dense_halve(left), _core.dense_halve(right)
    low = _core.dense_disparity(lh, rh, 11, 0, 4, 10, 120, 16.0, 1, True, 0.0, None)
    want = _core.dense_upsample(*low, lh, left, nd, 0)
    for g, w in zip((d, c, f), want, strict=True):
        assert np.array_equal(g, w, equal_nan=True)
    # An odd shift is 3.5 half-resolution pixels: nearly all found within a pixel.
    err = np.abs(d[5:-5, 20:-5] - 7)
    assert np.median(err) < 0.5 and np.mean(err < 1.0) > 0.97 and np.all(err < 2.0)


def _textured(h: int, w: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w), dtype=np.uint8), (3, 3), 0)


@pytest.mark.parametrize("preset", ["quality", "fast"])
@pytest.mark.parametrize("shift", [0, 5, 13])
def test_a_shifted_image_gives_its_shift(preset, shift):
    right = _textured(40, 90)
    left = np.roll(right, shift, axis=1)
    r = DenseStereo(num_disparities=16, preset=preset).compute(left, right)
    inner = r.disparity[:, 20:]
    err = np.abs(inner - shift)
    if preset == "quality":
        assert np.all(err < 0.5)
    else:
        # "fast" matches the halved pair, where an odd shift is a half-pixel one; on fine
        # noise texture (the hardest case for halving) nearly all within a pixel.
        assert np.median(err) < 0.5 and np.mean(err < 1.0) > 0.97 and np.all(err < 2.0)
    assert r.disparity.dtype == np.float32 and r.confidence.dtype == np.float32 and r.filled.dtype == bool
    assert np.all((r.confidence >= 0) & (r.confidence <= 1))


def test_min_disparity_shifts_the_range():
    right = _textured(40, 100)
    left = np.roll(right, 30, axis=1)
    r = DenseStereo(num_disparities=16, min_disparity=24).compute(left, right)
    assert np.mean(np.abs(r.disparity[:, 50:] - 30) < 0.5) > 0.97
    # Left of column min_disparity no disparity of the range reaches the right image.
    assert np.isnan(r.disparity[:, :24]).all() and np.isfinite(r.disparity[:, 24:]).all()


def test_occlusion_is_filled_from_the_background_with_low_confidence():
    rng = np.random.default_rng(7)
    h, w = 48, 120
    back = cv2.GaussianBlur(rng.integers(0, 256, (h, w + 40), dtype=np.uint8), (3, 3), 0)
    front = cv2.GaussianBlur(rng.integers(0, 256, (h, 30), dtype=np.uint8), (3, 3), 0)
    # Background at disparity 4, a box at disparity 14 over columns 60..89 of the left image.
    left = back[:, 20 - 4 : 20 - 4 + w].copy()
    right = back[:, 20 : 20 + w].copy()
    left[:, 60:90] = front
    right[:, 60 - 14 : 90 - 14] = front
    r = DenseStereo(num_disparities=24).compute(left, right)
    # Left of the box, 10 background columns are hidden in the right view.
    occl = r.disparity[5:-5, 51:59]
    assert np.mean(np.abs(occl - 4) < np.abs(occl - 14)) > 0.7
    assert r.filled[5:-5, 51:59].mean() > 0.5
    assert r.confidence[r.filled].max() <= 0.1
    assert np.all(np.abs(r.disparity[5:-5, 66:84] - 14) < 0.5)


def test_results_do_not_depend_on_threads_or_simd_level(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(
        "import sys, numpy as np, stereors\n"
        "rng = np.random.default_rng(5)\n"
        "r = rng.integers(0, 256, (150, 200), dtype=np.uint8)\n"
        "l = np.roll(r, 9, axis=1)\n"
        "for p in ('quality', 'fast'):\n"
        "    out = stereors.DenseStereo(num_disparities=32, preset=p).compute(l, r)\n"
        "    sys.stdout.buffer.write(out.disparity.tobytes() + out.confidence.tobytes() + out.filled.tobytes())\n"
    )
    outs = []
    for extra in ({"RAYON_NUM_THREADS": "1"}, {"RAYON_NUM_THREADS": "3"}, {"STEREORS_SIMD": "portable"}):
        env = dict(os.environ, **extra)
        outs.append(subprocess.run([sys.executable, str(script)], env=env, check=True, capture_output=True).stdout)
    assert outs[0] == outs[1] == outs[2]


def test_bgr_input_equals_its_gray():
    right = cv2.cvtColor(_textured(30, 60), cv2.COLOR_GRAY2BGR)
    right[..., 0] //= 2
    left = np.roll(right, 4, axis=1)
    m = DenseStereo(num_disparities=16)
    a = m.compute(left, right)
    gl, gr = (cv2.cvtColor(i, cv2.COLOR_BGR2GRAY) for i in (left, right))
    b = m.compute(gl, gr)
    assert np.array_equal(a.disparity, b.disparity, equal_nan=True)


def test_depth_and_its_uncertainty():
    d = np.array([[10.0, np.nan, 20.0]], dtype=np.float32)
    r = DenseResult(disparity=d, confidence=np.zeros_like(d), filled=np.zeros(d.shape, bool))
    rig = StereoRig(focal_px=500.0, baseline=0.1, cx=1.0, cy=0.0, width=3, height=1)
    z = r.depth(rig)
    assert np.allclose(z[0, [0, 2]], [5.0, 2.5]) and np.isnan(z[0, 1])
    sigma = r.depth_sigma(rig, disparity_sigma=0.5)
    # sigma_Z = Z^2 / (f B) * sigma_d
    assert np.allclose(sigma[0, [0, 2]], [25 / 50 * 0.5, 6.25 / 50 * 0.5])
    with pytest.raises(ValueError, match="disparity_sigma"):
        r.depth_sigma(rig, disparity_sigma=np.ones((2, 2)))


def test_registered_matchers_return_float_pixels():
    right = _textured(40, 80)
    left = np.roll(right, 6, axis=1)
    assert {"dense", "dense_fast"} <= set(MATCHERS)
    for name in ("dense", "dense_fast"):
        d = resolve_matcher(name, num_disparities=16)(left, right)
        assert d.dtype == np.float32 and abs(float(np.nanmedian(d[:, 20:])) - 6) < 0.5


def test_pickles_and_reuses_buffers():
    m = DenseStereo(num_disparities=16, preset="fast")
    m2 = pickle.loads(pickle.dumps(m))
    right = _textured(30, 50)
    left = np.roll(right, 3, axis=1)
    a, b = m.compute(left, right), m2.compute(left, right)
    c = m.compute(left[:20, :40].copy(), right[:20, :40].copy())  # other size, same buffers
    assert np.array_equal(a.disparity, b.disparity, equal_nan=True) and c.disparity.shape == (20, 40)
    assert "fast" in repr(m)


@pytest.mark.parametrize(
    ("kwargs", "exc", "word"),
    [
        (dict(num_disparities=0), ValueError, "num_disparities"),
        (dict(num_disparities=2000), ValueError, "num_disparities"),
        (dict(num_disparities=16.5), TypeError, "num_disparities"),
        (dict(min_disparity="1"), TypeError, "min_disparity"),
        (dict(preset="best"), ValueError, "preset"),
        (dict(preset=1), TypeError, "preset"),
        (dict(fill=1), TypeError, "fill"),
        (dict(lr_tolerance=-1), ValueError, "lr_tolerance"),
    ],
)
def test_bad_parameters_are_named(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        DenseStereo(**kwargs)


def test_bad_images_are_named():
    m = DenseStereo(num_disparities=16)
    img = np.zeros((10, 20), np.uint8)
    with pytest.raises(TypeError, match="left"):
        m.compute(img.astype(np.float32), img)
    with pytest.raises(TypeError, match="right"):
        m.compute(img, [[0]])
    with pytest.raises(ValueError, match="same shape"):
        m.compute(img, img[:, :10])
    with pytest.raises(TypeError, match="left"):
        m.compute(np.zeros((4, 4, 2), np.uint8), np.zeros((4, 4, 2), np.uint8))


def test_a_call_too_large_is_refused_with_its_size():
    # 64 x 2^20 pixels x 1024 disparities: about 2e11 bytes of cost volumes.
    img = np.zeros((64, 1 << 20), np.uint8)
    with pytest.raises(stereors.StereoError, match="bytes"):
        DenseStereo(num_disparities=1024).compute(img, img)


def _cones(test_data: Path):
    folder = test_data / "middlebury_v2_eval_cones"
    left, right, gt, nonocc = (cv2.imread(str(folder / f), cv2.IMREAD_GRAYSCALE)
                               for f in ("imL.png", "imR.png", "groundtruth.png", "nonocc.png"))  # fmt: skip
    return left, right, gt.astype(np.float32) / 4, (nonocc > 0) & (gt > 0)


def test_cones_beats_cv2_sgbm_and_confidence_ranks_errors(test_data):
    left, right, gt, scored = _cones(test_data)
    sgbm = cv2.StereoSGBM.create(minDisparity=0, numDisparities=64, blockSize=5, P1=200, P2=800,
                                 uniquenessRatio=10, disp12MaxDiff=1, mode=cv2.STEREO_SGBM_MODE_SGBM)  # fmt: skip
    raw = sgbm.compute(left, right)
    theirs = np.where(raw >= 0, raw / 16.0, np.nan)
    r = DenseStereo(num_disparities=64).compute(left, right)

    def bad(d):
        return ~(np.abs(d[scored] - gt[scored]) <= 2.0)

    assert bad(r.disparity).mean() < 0.75 * bad(theirs).mean()
    conf = r.confidence[scored]
    top = np.argsort(-conf, kind="stable")[: conf.size // 2]
    assert bad(r.disparity)[top].mean() <= 0.5 * bad(r.disparity).mean()


def test_kernel_bindings_refuse_bad_arrays():
    with pytest.raises(stereors.StereoError, match="aggregated"):
        _core.dense_winners(np.zeros((1, 2, 2000), np.uint16), 0)
    with pytest.raises(stereors.StereoError, match="state"):
        _core.dense_fill(np.zeros((2, 2), np.float32), np.full((2, 2), 7, np.uint8), 0)
    with pytest.raises(stereors.StereoError, match="paths"):
        _core.dense_aggregate(np.zeros((2, 2, 3), np.uint8), np.zeros((2, 2), np.uint8), 5, 1, 2, 0.0)
    with pytest.raises(stereors.StereoError, match="same shape"):
        _core.dense_costs(np.zeros((2, 2), np.uint8), np.zeros((2, 3), np.uint8), 4, 0)
