"""stereors.StereoBM == cv2.StereoBM (and the numpy reference == cv2) pixel for pixel:
hypothesis-generated pairs and parameters, the real Middlebury / ETH3D / KITTI pairs, and
1, 2 and 4 rayon threads. Outside the domains where cv2 is undefined (docs/dropins.md §2.12 b, e)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import reference_stereobm as ref
import stereors

SETTERS = {
    "numDisparities": "setNumDisparities",
    "blockSize": "setBlockSize",
    "minDisparity": "setMinDisparity",
    "preFilterType": "setPreFilterType",
    "preFilterSize": "setPreFilterSize",
    "preFilterCap": "setPreFilterCap",
    "textureThreshold": "setTextureThreshold",
    "uniquenessRatio": "setUniquenessRatio",
    "speckleWindowSize": "setSpeckleWindowSize",
    "speckleRange": "setSpeckleRange",
    "disp12MaxDiff": "setDisp12MaxDiff",
    "ROI1": "setROI1",
    "ROI2": "setROI2",
}


def configure(bm, p: dict):
    for k, v in p.items():
        getattr(bm, SETTERS[k])(v)
    return bm


def cv2_compute(left, right, p: dict, *, threads: int = 1) -> np.ndarray:
    """cv2's answer; a sentinel-filled output shows where cv2 writes nothing."""
    old = cv2.getNumThreads()
    cv2.setNumThreads(threads)
    try:
        out = np.full(left.shape[:2], 12345, np.int16)
        return configure(cv2.StereoBM_create(), p).compute(left, right, out)
    finally:
        cv2.setNumThreads(old)


def textured_pair(seed: int, h: int, w: int, shift: int, noise: float, flat: bool):
    rng = np.random.default_rng(seed)
    base = cv2.GaussianBlur(rng.integers(0, 256, (h, w + 64)).astype(np.float32), (5, 5), 1.0)
    if flat:  # a textureless patch exercises the texture threshold
        base[h // 4 : h // 2, : (w + 64) // 3] = 128
    left = base[:, 32 : 32 + w]
    right = base[:, 32 + shift : 32 + shift + w] + rng.normal(0, noise, (h, w))
    return np.clip(left, 0, 255).astype(np.uint8), np.clip(right, 0, 255).astype(np.uint8)


@st.composite
def bm_case(draw):
    h = draw(st.integers(8, 40))
    w = draw(st.integers(20, 120))
    bs = draw(st.sampled_from([5, 7, 9, 11, 15, 21, 25, 31, 41, 51]))
    assume(bs < min(h, w))
    cap = draw(st.integers(1, 63))
    pft = draw(st.integers(0, 1))
    pfs = draw(st.sampled_from([5, 7, 9, 11, 13, 15, 21, 25, 31, 41, 49, 53, 61, 71]))
    # cv2 reads outside the image when H < preFilterSize/2 (docs/dropins.md §2.5): undefined, not compared.
    if pft == 0:
        assume(h > pfs // 2 + 1)
    p = {
        "numDisparities": draw(st.sampled_from([16, 32, 48, 64, 96, 128])),
        "blockSize": bs,
        "minDisparity": draw(st.integers(-32, 16)),
        "preFilterType": pft,
        "preFilterSize": pfs,
        "preFilterCap": cap,
        "textureThreshold": draw(st.sampled_from([0, 1, 10, 100, 1000])),
        "uniquenessRatio": draw(st.sampled_from([0, 1, 5, 15, 50, 200])),
        "speckleWindowSize": draw(st.sampled_from([0, 0, 1, 10, 50])),
        "speckleRange": draw(st.sampled_from([-1, 0, 1, 16, 64])),
        # The 32-bit kernel's left-right check reads stale memory in cv2 (docs/dropins.md §2.12 b).
        "disp12MaxDiff": draw(st.integers(-1, 3)) if cap <= 31 and bs <= 21 else -1,
        "ROI1": (0, 0, 0, 0),
        "ROI2": (0, 0, 0, 0),
    }
    if draw(st.booleans()) and draw(st.booleans()):
        for key in ("ROI1", "ROI2"):
            if draw(st.booleans()):
                p[key] = (
                    draw(st.integers(-8, 8)),
                    draw(st.integers(-4, 4)),
                    draw(st.integers(0, w + 8)),
                    draw(st.integers(0, h + 4)),
                )
    images = textured_pair(
        draw(st.integers(0, 2**31)),
        h,
        w,
        draw(st.integers(0, 24)),
        draw(st.sampled_from([0.0, 2.0, 20.0])),
        draw(st.booleans()),
    )
    return images, p


def contiguous_row_overflow_is_defined(p: dict, h: int) -> bool:
    """cv2 writes past its buffer when minDisparity > 0 and the valid region ends at the last row."""
    if p["minDisparity"] <= 0:
        return True
    full = (0, 0, 10**6, h)
    r1 = p["ROI1"] if p["ROI1"][2] > 0 and p["ROI1"][3] > 0 else full
    r2 = p["ROI2"] if p["ROI2"][2] > 0 and p["ROI2"][3] > 0 else full
    v = ref.valid_disparity_roi(r1, r2, p["minDisparity"], p["numDisparities"], p["blockSize"])
    return v[3] == 0 or v[1] + v[3] < h


# Each example takes milliseconds: eight times the profile's count.
@settings(max_examples=8 * settings().max_examples)
@given(bm_case())
def test_stereors_equals_cv2_on_generated_pairs(case):
    (left, right), p = case
    assume(contiguous_row_overflow_is_defined(p, left.shape[0]))
    want = cv2_compute(left, right, p)
    sentinel = np.full(left.shape, 12345, np.int16)
    got = configure(stereors.StereoBM_create(), p).compute(left, right, sentinel)
    np.testing.assert_array_equal(got, want)


@given(bm_case())
def test_reference_equals_cv2_on_generated_pairs(case):
    (left, right), p = case
    assume(contiguous_row_overflow_is_defined(p, left.shape[0]))
    assume(p["numDisparities"] * left.size * p["blockSize"] < 3_000_000)  # keep the numpy model quick
    want = cv2_compute(left, right, p)
    got = ref.stereo_bm(left, right, p)
    np.testing.assert_array_equal(np.full(left.shape, 12345, np.int16) if got is None else got, want)


def test_fresh_output_with_an_empty_valid_region_is_all_invalid():
    # W=16, nd=16, bs=9: cv2 leaves its fresh output uninitialised (docs/dropins.md §2.12 c); ours is FILTERED.
    left = np.random.default_rng(0).integers(0, 256, (20, 16), dtype=np.uint8)
    bm = stereors.StereoBM_create(16, 9)
    assert np.all(bm.compute(left, left) == -16)
    out = np.full((20, 16), 7, np.int16)
    assert bm.compute(left, left, out) is out and np.all(out == 7)
    # cv2 writes nothing either.
    np.testing.assert_array_equal(
        cv2_compute(left, left, {"numDisparities": 16, "blockSize": 9}), np.full((20, 16), 12345)
    )


def test_row_overflow_is_invisible_in_a_padded_output():
    left, right = textured_pair(3, 40, 90, 6, 2.0, False)
    p = {"numDisparities": 16, "blockSize": 9, "minDisparity": 4}
    big = np.full((40, 100), 5, np.int16)
    got = configure(stereors.StereoBM_create(), p).compute(left, right, big[:, :90])
    want = cv2_compute(left, right, p)
    # cv2 writes the virtual columns into its own contiguous buffer: row H - 4, columns 0..3.
    assert np.any(want[40 - 4, :4] != 16 * 3)
    np.testing.assert_array_equal(got[: 40 - 4], want[: 40 - 4])
    assert np.all(got[40 - 4, :4] == 16 * 3)
    assert np.all(big[:, 90:] == 5)


# -- real pairs -------------------------------------------------------------------------

REAL_PAIRS = {
    "middlebury_cones": ("middlebury_v2_eval_cones", "imL.png", "imR.png"),
    "middlebury_motorcycle": ("middlebury2014_trainingQ_motorcycle", "im0.png", "im1.png"),
    "eth3d_playground": ("eth3d_twoview_playground", "im0.png", "im1.png"),
    "kitti_000046": ("kitti2015_000046", "image_2_000046_10.png", "image_3_000046_10.png"),
}

REAL_PARAMS = {
    "defaults_nd64_bs21": {"numDisparities": 64, "blockSize": 21},
    "nd128_bs15_lr_speckle": {
        "numDisparities": 128,
        "blockSize": 15,
        "disp12MaxDiff": 1,
        "speckleWindowSize": 100,
        "speckleRange": 32,
        "uniquenessRatio": 10,
    },
    "normalized_md_neg_bs25": {
        "numDisparities": 48,
        "blockSize": 25,
        "minDisparity": -8,
        "preFilterType": 0,
        "preFilterSize": 15,
        "preFilterCap": 50,
        "textureThreshold": 0,
    },
    "md_pos_cap63_bs9": {
        "numDisparities": 32,
        "blockSize": 9,
        "minDisparity": 5,
        "preFilterCap": 63,
        "uniquenessRatio": 0,
    },
}


def load_pair(test_data: Path, name: str):
    folder, lname, rname = REAL_PAIRS[name]
    left = cv2.imread(str(test_data / folder / lname), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(test_data / folder / rname), cv2.IMREAD_GRAYSCALE)
    if left is None or right is None:
        pytest.skip(f"{folder} is missing from the test data")
    return left, right


@pytest.mark.parametrize("pname", sorted(REAL_PARAMS))
@pytest.mark.parametrize("pair", sorted(REAL_PAIRS))
def test_real_pairs_equal_cv2(test_data, pair, pname):
    left, right = load_pair(test_data, pair)
    p = REAL_PARAMS[pname]
    got = configure(stereors.StereoBM_create(), p).compute(left, right)
    # Several cv2 threads unless minDisparity > 0 (cv2's stripe-boundary race, docs/dropins.md §2.12 a).
    want = cv2_compute(left, right, p, threads=1 if p.get("minDisparity", 0) > 0 else 2)
    assert (want >= 0).mean() > 0.2, "a real pair should give many valid disparities"
    np.testing.assert_array_equal(got, want)


_THREAD_SCRIPT = """
import hashlib, json, sys
import cv2
import stereors
left = cv2.imread(sys.argv[1], cv2.IMREAD_GRAYSCALE)
right = cv2.imread(sys.argv[2], cv2.IMREAD_GRAYSCALE)
digests = []
for p in json.loads(sys.argv[3]):
    bm = stereors.StereoBM_create()
    for k, v in p.items():
        getattr(bm, "set" + k[0].upper() + k[1:])(v)
    digests.append(hashlib.sha256(bm.compute(left, right).tobytes()).hexdigest())
    digests.append(hashlib.sha256(bm.compute_float(left, right).tobytes()).hexdigest())
print(json.dumps(digests))
"""


def test_results_do_not_depend_on_the_thread_count(test_data):
    folder, lname, rname = REAL_PAIRS["middlebury_motorcycle"]
    params = [REAL_PARAMS[k] for k in ("defaults_nd64_bs21", "nd128_bs15_lr_speckle", "md_pos_cap63_bs9")]
    runs = {}
    for n in (1, 2, 4):
        env = dict(os.environ, RAYON_NUM_THREADS=str(n))
        out = subprocess.run(
            [
                sys.executable,
                "-c",
                _THREAD_SCRIPT,
                str(test_data / folder / lname),
                str(test_data / folder / rname),
                json.dumps(params),
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        )
        runs[n] = json.loads(out.stdout)
    assert runs[1] == runs[2] == runs[4]
    left, right = load_pair(test_data, "middlebury_motorcycle")
    import hashlib

    want = hashlib.sha256(cv2_compute(left, right, params[0], threads=2).tobytes()).hexdigest()
    assert runs[1][0] == want


@pytest.mark.parametrize("key", ["defaults_nd64_bs21", "md_pos_cap63_bs9"])
def test_identical_with_every_simd_level(test_data, key):
    # STEREORS_SIMD caps StereoBM's row passes too (AVX2 and the portable build): each capped
    # run must give cv2's bytes.
    folder, lname, rname = REAL_PAIRS["middlebury_motorcycle"]
    params = [REAL_PARAMS[key]]
    left, right = load_pair(test_data, "middlebury_motorcycle")
    import hashlib

    # One cv2 thread when minDisparity > 0: cv2's stripe-boundary race (docs/dropins.md §2.12 a).
    want = [
        hashlib.sha256(
            cv2_compute(left, right, p, threads=1 if p.get("minDisparity", 0) > 0 else 2).tobytes()
        ).hexdigest()
        for p in params
    ]
    for level in ("portable", "avx2"):
        env = dict(os.environ, STEREORS_SIMD=level)
        out = subprocess.run(
            [
                sys.executable,
                "-c",
                _THREAD_SCRIPT,
                str(test_data / folder / lname),
                str(test_data / folder / rname),
                json.dumps(params),
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        )
        assert json.loads(out.stdout)[::2] == want, level
