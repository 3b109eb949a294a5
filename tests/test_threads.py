"""Results do not depend on the rayon thread count, and kernels release the GIL."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import stereors

_SCRIPT = textwrap.dedent(
    """
    import hashlib, numpy as np, stereors
    rng = np.random.default_rng(7)
    left = rng.integers(0, 256, (241, 333), dtype=np.uint8)
    right = np.roll(left, -9, axis=1)
    h = hashlib.sha256()
    d = stereors.sad_disparity(left, right, num_disparities=48, block_size=25, subpixel=True)
    z = stereors.disparity_to_depth(d, 428.0, 0.07)
    rig = stereors.StereoRig(428.0, 0.07, 166.0, 120.0, 333, 241)
    pts = stereors.reproject_image_to_3d(d, rig.Q, handle_missing_values=True)
    e = stereors.sobel_edges(left)
    g = stereors.edge_depth(z, e, far=5.0)
    grid = stereors.grid_reduce(g, 5, 5, reduce="mean")
    occ = stereors.fuse_occupancy(rng.integers(-1, 101, (64, 64)).astype(np.int8), rng.integers(-1, 101, (64, 64)).astype(np.int8))
    for a in (d, z, pts, e, g, grid, occ):
        h.update(np.ascontiguousarray(a).tobytes())
    print(h.hexdigest())
    """
)


def _digest(threads: int) -> str:
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_results_identical_with_1_2_and_4_threads():
    digests = {n: _digest(n) for n in (1, 2, 4)}
    assert all(len(d) == 64 for d in digests.values()), digests  # each run printed its digest
    assert len(set(digests.values())) == 1, digests


def test_sad_disparity_releases_the_gil():
    rng = np.random.default_rng(0)
    left = rng.integers(0, 256, (960, 1280), dtype=np.uint8)
    span: dict[str, float] = {}

    def work():
        span["start"] = time.perf_counter()
        stereors.sad_disparity(left, left, num_disparities=128, block_size=15)
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.0005)
    t.join()
    inside = [x for x in ticks if span["start"] < x < span["end"]]
    # With the GIL held for the whole call this thread could not run until it returned.
    assert len(inside) >= 3, (len(inside), span["end"] - span["start"])


def test_concurrent_calls_give_sequential_results():
    rng = np.random.default_rng(3)
    pairs = [
        (rng.integers(0, 256, (60, 90), dtype=np.uint8), rng.integers(0, 256, (60, 90), dtype=np.uint8))
        for _ in range(8)
    ]
    expected = [stereors.sad_disparity(a, b, num_disparities=16, block_size=7) for a, b in pairs]
    results: list = [None] * 8

    def run(i):
        for _ in range(5):
            results[i] = stereors.sad_disparity(*pairs[i], num_disparities=16, block_size=7)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # Distinct inputs give distinct maps, so a call handed another call's buffers would show.
    assert len({hashlib.sha256(e.tobytes()).hexdigest() for e in expected}) == len(expected)
    for got, want in zip(results, expected, strict=False):
        assert np.array_equal(got, want, equal_nan=True)
