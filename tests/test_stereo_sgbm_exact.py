"""stereors.StereoSGBM == cv2.StereoSGBM (and the numpy reference == the kernel) pixel for
pixel: hypothesis-generated pairs and parameters in all four modes, the real Middlebury
pairs with typical parameters, and 1, 2 and 4 rayon threads."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_sgbm as ref
import stereors

KEYS = ("minDisparity", "numDisparities", "blockSize", "P1", "P2", "disp12MaxDiff", "preFilterCap",
        "uniquenessRatio", "speckleWindowSize", "speckleRange", "mode")  # fmt: skip


def textured_pair(seed: int, h: int, w: int, cn: int, shift: int, noise: int) -> tuple[np.ndarray, np.ndarray]:
    """A smoothed random texture seen with a horizontal shift, plus noise (cn channels)."""
    rng = np.random.default_rng(seed)
    base = cv2.GaussianBlur(rng.integers(0, 256, (h, w + shift, cn)).astype(np.float32), (3, 3), 0)
    base = base.reshape(h, w + shift, cn)
    left, right = base[:, shift : shift + w], base[:, :w]
    out = [np.clip(a + rng.normal(0, noise + 1e-9, a.shape), 0, 255).astype(np.uint8) for a in (left, right)]
    return (out[0], out[1]) if cn == 3 else (out[0][:, :, 0], out[1][:, :, 0])


@st.composite
def configs(draw, max_nd: int = 128, max_h: int = 40):
    cn = draw(st.sampled_from([1, 3]))
    bs = draw(st.integers(1, 11))
    nd = 8 * draw(st.integers(1, max_nd // 8))
    md = draw(st.integers(-16, 8))
    mode = draw(st.sampled_from([0, 1, 2, 3]))
    p = {
        "minDisparity": md,
        "numDisparities": nd,
        "blockSize": bs,
        # up to 3x the typical penalties: deep in the saturating int16 regime
        "P1": draw(st.integers(0, 24 * cn * bs * bs)),
        "P2": draw(st.integers(0, 96 * cn * bs * bs)),
        "disp12MaxDiff": draw(st.integers(-1, 3)),
        "preFilterCap": draw(st.integers(0, 63)),
        "uniquenessRatio": draw(st.sampled_from([0, 0, 5, 10, 15, 30, -1])),
        "speckleWindowSize": draw(st.sampled_from([0, 0, 10, 50])),
        "speckleRange": draw(st.sampled_from([1, 2, 4, -1])),
        "mode": mode,
    }
    h = draw(st.integers(4, max_h))
    w = max(md + nd, 0) + bs // 2 + draw(st.integers(1, 60))
    pair = textured_pair(draw(st.integers(0, 2**31)), h, w, cn, draw(st.integers(0, nd)), draw(st.integers(0, 12)))
    return p, pair


def cv2_or_error(p: dict, left: np.ndarray, right: np.ndarray):
    try:
        return cv2.StereoSGBM.create(**p).compute(left, right)
    except cv2.error as e:
        return e


def undefined_in_cv2(p: dict, width: int) -> bool:
    """cv2 reads past its cost row (blockSize/2 >= the computed columns) or, in 3WAY, crashes on
    an empty column range; stereors raises StereoError there (documented)."""
    md, nd, bs, mode = p["minDisparity"], p["numDisparities"], p["blockSize"], p["mode"]
    width1 = width + min(md, 0) - max(md + nd, 0)
    sw2 = (bs // 2 if bs > 0 else 1) if mode == 2 else (bs if bs > 0 else 5) // 2
    return (mode == 2 and width1 <= 0) or (mode != 3 and 0 < width1 <= sw2)


@settings(max_examples=4 * settings().max_examples)  # the main property; each draw is cheap
@given(configs())
def test_identical_to_cv2(case):
    p, (left, right) = case
    if undefined_in_cv2(p, left.shape[1]):
        with pytest.raises(stereors.StereoError):
            stereors.StereoSGBM.create(**p).compute(left, right)
        return
    expected = cv2_or_error(p, left, right)
    if isinstance(expected, cv2.error):
        # cv2 refuses (5.1.0's small-image check, count > 0): so do we, with its code.
        with pytest.raises(stereors.StereoError) as err:
            stereors.StereoSGBM.create(**p).compute(left, right)
        assert err.value.code == expected.code  # type: ignore[attr-defined]
        return
    got = stereors.StereoSGBM.create(**p).compute(left, right)
    assert got.dtype == np.int16
    np.testing.assert_array_equal(got, expected)


@given(configs(max_nd=16, max_h=10))
def test_kernel_matches_the_numpy_reference(case):
    p, (left, right) = case
    if p["mode"] in (0, 1, 7) and left.shape[1] - (p["minDisparity"] + p["numDisparities"]) <= p["blockSize"] // 2:
        return  # refused by 5.1.0's check (tested above)
    l3 = left if left.ndim == 3 else left[:, :, None]
    r3 = right if right.ndim == 3 else right[:, :, None]
    if undefined_in_cv2(p, left.shape[1]):
        # the only refusals these draws can meet (the cv2 check above returned already)
        with pytest.raises(stereors.StereoError):
            stereors.StereoSGBM.create(**p).compute(left, right)
        return
    got = stereors.StereoSGBM.create(**p).compute(left, right)
    np.testing.assert_array_equal(got, ref.stereo_sgbm(l3, r3, *(p[k] for k in KEYS)))


def test_the_reference_is_cv2():
    """The reference itself, against cv2, on saturating and non-saturating draws."""
    rng = np.random.default_rng(11)
    for t in range(16):
        cn, bs, mode = int(rng.choice([1, 3])), int(rng.integers(1, 8)), t % 4
        args = (int(rng.integers(-8, 5)), 16, bs, int(rng.integers(0, 24 * cn * bs * bs + 1)),
                int(rng.integers(0, 96 * cn * bs * bs + 1)), 1, 31, 10, 10, 2, mode)  # fmt: skip
        left, right = textured_pair(t, 9, 40, cn, int(rng.integers(0, 16)), 4)
        expected = cv2.StereoSGBM.create(*args).compute(left, right)
        l3, r3 = (left, right) if cn == 3 else (left[:, :, None], right[:, :, None])
        np.testing.assert_array_equal(ref.stereo_sgbm(l3, r3, *args), expected)


def _real_pairs(test_data):
    for name in ("middlebury_v2_eval_teddy", "middlebury_v2_eval_cones"):
        folder = test_data / name
        yield name, cv2.imread(str(folder / "imL.png")), cv2.imread(str(folder / "imR.png"))


@pytest.mark.parametrize("mode", [0, 1, 2, 3])
@pytest.mark.parametrize("channels", [1, 3])
@pytest.mark.parametrize("nd", [64, 128])  # 128: winners at the last disparities too
def test_real_pairs_identical_with_typical_parameters(test_data, mode, channels, nd):
    for name, left, right in _real_pairs(test_data):
        if channels == 1:
            left, right = cv2.cvtColor(left, cv2.COLOR_BGR2GRAY), cv2.cvtColor(right, cv2.COLOR_BGR2GRAY)
        bs = 5
        p = dict(minDisparity=0, numDisparities=nd, blockSize=bs, P1=8 * channels * bs * bs, P2=32 * channels * bs * bs,
                 disp12MaxDiff=1, uniquenessRatio=10, speckleWindowSize=100, speckleRange=2, mode=mode)  # fmt: skip
        expected = cv2.StereoSGBM.create(**p).compute(left, right)
        np.testing.assert_array_equal(stereors.StereoSGBM.create(**p).compute(left, right), expected, err_msg=name)


_THREADS_SCRIPT = textwrap.dedent(
    """
    import hashlib, numpy as np, cv2, stereors
    rng = np.random.default_rng(3)
    base = cv2.GaussianBlur(rng.integers(0, 256, (180, 330)).astype(np.float32), (5, 5), 0).astype(np.uint8)
    left, right = base[:, 10:], base[:, :-10]
    h = hashlib.sha256()
    for mode in range(4):
        for P1, P2 in ((200, 800), (9000, 40000)):  # typical, and saturating
            m = stereors.StereoSGBM.create(-3, 48, 5, P1, P2, 1, 31, 5, 50, 2, mode)
            h.update(m.compute(left, right).tobytes())
    print(h.hexdigest())
    """
)


def test_identical_for_1_2_and_4_threads():
    def digest(n: int) -> str:
        env = dict(os.environ, RAYON_NUM_THREADS=str(n))
        return subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, capture_output=True, text=True,
                              check=True).stdout.strip()  # fmt: skip

    digests = {n: digest(n) for n in (1, 2, 4)}
    assert len(set(digests.values())) == 1, digests


def test_identical_with_avx512_avx2_and_portable_kernels():
    # STEREORS_SIMD caps the instruction set the kernels are dispatched to; the portable
    # build must give the same bytes as the vector builds (on a CPU without AVX-512 the
    # capped runs coincide, and the test still compares what the CPU has).
    def digest(level: str | None) -> str:
        env = {k: v for k, v in os.environ.items() if k != "STEREORS_SIMD"}
        if level:
            env["STEREORS_SIMD"] = level
        return subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, capture_output=True, text=True,
                              check=True).stdout.strip()  # fmt: skip

    digests = {level: digest(level) for level in (None, "avx2", "portable")}
    assert len(set(digests.values())) == 1, digests


def test_a_matcher_reused_across_sizes_and_modes_matches_cv2():
    # the matcher keeps its large buffers between calls; their old contents must never leak
    ours = stereors.StereoSGBM.create(0, 32, 5, 200, 800, 1, 31, 10, 50, 2)
    theirs = cv2.StereoSGBM.create(0, 32, 5, 200, 800, 1, 31, 10, 50, 2)
    for i, (h, w, mode, nd) in enumerate([(90, 200, 1, 32), (60, 150, 3, 16), (120, 260, 1, 48), (90, 200, 0, 32),
                                          (40, 120, 3, 32), (120, 260, 3, 48), (60, 150, 1, 16)]):  # fmt: skip
        left, right = textured_pair(40 + i, h, w, 1 + 2 * (i % 2), 5, 3)
        for m in (ours, theirs):
            m.setMode(mode)
            m.setNumDisparities(nd)
        np.testing.assert_array_equal(ours.compute(left, right), theirs.compute(left, right), err_msg=str(i))


def test_one_matcher_shared_by_python_threads_gives_the_sequential_results():
    matcher = stereors.StereoSGBM.create(0, 32, 5, 200, 800, 1, 31, 10, 50, 2, stereors.StereoSGBM.MODE_HH)
    pairs = [textured_pair(s, 60, 140, 1 + 2 * (s % 2), 3 + s, 3) for s in range(6)]
    sequential = [matcher.compute(*pr) for pr in pairs]
    results: dict[int, np.ndarray] = {}
    barrier = threading.Barrier(len(pairs))

    def work(i: int) -> None:
        barrier.wait()  # start together so the calls overlap
        results[i] = matcher.compute(*pairs[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(pairs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i, expected in enumerate(sequential):
        np.testing.assert_array_equal(results[i], expected)


def test_compute_releases_the_gil():
    left, right = textured_pair(5, 480, 640, 1, 8, 2)
    matcher = stereors.StereoSGBM.create(0, 128, 5, 200, 800, mode=stereors.StereoSGBM.MODE_HH)
    ticks = []
    done = threading.Event()

    def count() -> None:
        while not done.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    try:
        before = len(ticks)
        matcher.compute(left, right)
        during = len(ticks) - before
    finally:
        done.set()
        t.join()
    assert during > 1000  # the counting thread ran while the kernel worked
