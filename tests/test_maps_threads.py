"""The mapping kernels give the same bytes on 1, 2 and 4 rayon threads, and release the GIL."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

from stereors import _core

_SCRIPT = textwrap.dedent(
    """
    import hashlib, numpy as np
    from stereors import _core
    rng = np.random.default_rng(3)
    d = rng.uniform(0, 40, (240, 320)).astype(np.float32); d[rng.random(d.shape) < 0.3] = np.nan
    g = rng.integers(0, 256, d.shape, dtype=np.uint8)
    pts = np.stack([rng.uniform(0, 320, 5000), rng.uniform(120, 240, 5000), rng.uniform(0, 40, 5000)], 1)
    pts[:3000, 2] = 0.2 * pts[:3000, 1] - 20
    h = hashlib.sha256()
    h.update(_core.wls_filter(d, g, 8000.0, 1.5, 3, 0.25).tobytes())
    n, o, r, m = _core.fit_plane_ransac(pts, 300, 0.5, 11, 0.01)
    h.update(np.array([*n, o, r]).tobytes() + m.tobytes())
    h.update(_core.classify_disparity(d, list(n), o, 1.0, 30.0).tobytes())
    h.update(_core.grid_kth_smallest(d, 5, 5, 7).tobytes())
    print(h.hexdigest())
    """
)


def _digest(threads: int) -> str:
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    return subprocess.run(
        [sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, check=True
    ).stdout.strip()


def test_mapping_kernels_identical_on_1_2_4_threads():
    digests = {n: _digest(n) for n in (1, 2, 4)}
    assert len(set(digests.values())) == 1, digests


def test_wls_releases_the_gil():
    d = np.random.default_rng(0).uniform(0, 40, (480, 640)).astype(np.float32)
    g = np.zeros(d.shape, np.uint8)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.perf_counter()
    for _ in range(5):
        _core.wls_filter(d, g, 8000.0, 1.5, 3, 0.25)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # With the GIL held the counter could not run while the kernel does.
    assert len(during) >= 0.3 * (end - start) / 0.0015, (len(during), end - start)
