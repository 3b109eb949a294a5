"""stereors.kernels.subpixel.refine_disparity: kernel == plain-loop reference, it removes the pull
towards whole pixels on a rendered plane, and bad input is rejected."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import reference_subpixel as ref
from stereors import synthetic
from stereors.kernels.subpixel import refine_disparity
from stereors.matching import resolve_matcher


@st.composite
def cases(draw):
    h = draw(st.integers(1, 7))
    w = draw(st.integers(1, 12))
    left = draw(hnp.arrays(np.uint8, (h, w)))
    right = draw(hnp.arrays(np.uint8, (h, w)))
    start = draw(
        hnp.arrays(np.float32, (h, w), elements=st.one_of(st.floats(-3, 14, width=32), st.just(np.float32(np.nan))))
    )
    rx, ry = draw(st.integers(0, 3)), draw(st.integers(0, 2))
    it = draw(st.integers(0, 4))
    step = draw(st.sampled_from([0.25, 0.5, 2.0]))
    shift = draw(st.sampled_from([0.5, 1.0, 10.0]))
    return left, right, start, rx, ry, it, step, shift


@given(cases())
def test_kernel_equals_reference(case):
    left, right, start, rx, ry, it, step, shift = case
    got = refine_disparity(
        left, right, start, window=(2 * rx + 1, 2 * ry + 1), iterations=it, max_step=step, max_shift=shift
    )
    want = ref.refine_disparity(left, right, start, rx, ry, it, step, shift)
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-5, equal_nan=True)


def test_zero_iterations_is_the_identity():
    f = synthetic.plane_at(1.5)
    d = np.full(f.left.shape, 20.0, np.float32)
    np.testing.assert_array_equal(refine_disparity(f.left, f.right, d, iterations=0), d)


@pytest.mark.parametrize("distance", [0.9, 1.37, 2.2])
def test_removes_the_whole_pixel_bias_on_a_plane(distance):
    f = synthetic.plane_at(distance, seed=3)
    sgbm = resolve_matcher("sgbm", num_disparities=48)(f.left, f.right)
    refined = refine_disparity(f.left, f.right, sgbm)
    inner = (slice(20, -20), slice(70, -20))
    truth = f.truth["disparity"]
    before = abs(float(np.nanmedian(sgbm[inner])) - truth)
    after = abs(float(np.nanmedian(refined[inner])) - truth)
    assert after < 0.05
    assert after <= before + 0.01


L = np.zeros((6, 8), np.uint8)
D = np.zeros((6, 8), np.float32)


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "needle"),
    [
        ((L, L, D.astype(np.float64)), {}, TypeError, "disparity"),
        ((L, L, D[:, :3]), {}, ValueError, "same shape"),
        ((L, L[:, :3], D), {}, ValueError, "same shape"),
        ((L.astype(np.int16), L, D), {}, TypeError, "left"),
        ((L, L, D), {"window": (4, 3)}, ValueError, "window"),
        ((L, L, D), {"window": 5}, TypeError, "window"),
        ((L, L, D), {"iterations": -1}, ValueError, "iterations"),
        ((L, L, D), {"iterations": 2.0}, TypeError, "iterations"),
        ((L, L, D), {"max_step": 0}, ValueError, "max_step"),
        ((L, L, D), {"max_shift": float("inf")}, ValueError, "max_shift"),
    ],
)
def test_bad_input(args, kwargs, exc, needle):
    with pytest.raises(exc, match=needle):
        refine_disparity(*args, **kwargs)


def test_result_does_not_depend_on_thread_count():
    import subprocess
    import sys

    code = (
        "import numpy as np; from stereors import synthetic; from stereors.kernels.subpixel import refine_disparity;"
        "f = synthetic.plane_at(1.2); d = np.full(f.left.shape, 25.0, np.float32);"
        "print(refine_disparity(f.left, f.right, d).tobytes().hex()[:4000], np.nansum(refine_disparity(f.left, f.right, d)))"
    )
    outs = []
    for n in ("1", "2"):
        env = {**__import__("os").environ, "RAYON_NUM_THREADS": n}
        outs.append(
            subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
        )
    assert outs[0] == outs[1]
