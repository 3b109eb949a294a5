"""Frames per second of ``stereors run disparity`` over one recording: serial, a local
process pool of 2 (``--workers 2``) and a 2-worker Dask LocalCluster, side by side in one run
(median of several runs each; the pool's and the cluster's start-up are timed apart).

The recording: rendered frames of the synthetic room along a path, written as a folder of
PNG pairs (read from disk like a real recording).

    .venv/bin/python bench/bench_batch.py [--frames 24] [--size 320x240] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import cv2

import stereors
from stereors import sources


def _recording(root: Path, n: int, w: int, h: int) -> Path:
    for side in ("left", "right"):
        (root / side).mkdir(parents=True)
    for f in sources.synthetic(n, width=w, height=h, supersample=1):
        cv2.imwrite(str(root / "left" / f"{f.index:05d}.png"), f.left)
        cv2.imwrite(str(root / "right" / f"{f.index:05d}.png"), f.right)
    return root


def _timed(tmp: Path, tag: str, src, **kwargs) -> float:
    out = tmp / f"{tag}_{time.perf_counter_ns()}"
    start = time.perf_counter()
    for _ in stereors.run("disparity", src, out, keep_data=False, **kwargs):
        pass
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    from distributed import LocalCluster

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        src = sources.open_source(_recording(tmp / "rec", args.frames, w, h))
        n = len(src)
        t0 = time.perf_counter()
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
        cluster_start = time.perf_counter() - t0
        try:
            # One warm-up each (imports, the cluster workers' first import of stereors).
            _timed(tmp, "warm", src)
            _timed(tmp, "warm", src, dask=cluster.scheduler_address, workers=2)
            serial, pool, dask = [], [], []
            for _ in range(args.repeats):
                serial.append(_timed(tmp, "serial", src))
                pool.append(_timed(tmp, "pool", src, workers=2))
                dask.append(_timed(tmp, "dask", src, dask=cluster.scheduler_address, workers=2))
        finally:
            cluster.close()
    fps = {k: n / statistics.median(v) for k, v in (("serial", serial), ("workers2", pool), ("dask2", dask))}
    print(
        f"recording: {n} frames of {w}x{h} (PNG folder), pipeline disparity (sgbm, 64 disparities), "
        f"median of {args.repeats}"
    )
    print(f"  serial                  {fps['serial']:6.2f} frames/s")
    print(
        f"  --workers 2 (processes) {fps['workers2']:6.2f} frames/s   x{fps['workers2'] / fps['serial']:.2f} vs serial"
        "  (includes the pool's start-up)"
    )
    print(
        f"  Dask LocalCluster(2)    {fps['dask2']:6.2f} frames/s   x{fps['dask2'] / fps['serial']:.2f} vs serial"
        f"  (cluster started once beforehand: {cluster_start:.1f} s)"
    )


if __name__ == "__main__":
    main()
