"""stereors.DenseStereo (both presets) against cv2.StereoSGBM MODE_SGBM, side by side in one
run, on the real pairs of bench_stereosgbm.py (640x480 nd64, 1280x720 nd128).

A child process runs with RAYON_NUM_THREADS and cv2.setNumThreads set to --threads; in it the
matchers are called interleaved (cv2, quality, fast, cv2, ...) after a warm-up, and each time
is the median of --runs calls. cv2's parameters are the issue's: block 5, P1 8*25, P2 32*25,
uniquenessRatio 10, disp12MaxDiff 1. Ratio = cv2 MODE_SGBM time / ours.

Peak memory: each (matcher, size) call also runs alone in a fresh process that reports its
peak resident memory minus its resident memory just before the call (inputs loaded, first
call: what a program pays to compute one pair), for cv2 MODE_SGBM, cv2 MODE_HH and both presets.

    python bench/bench_dense.py [--runs 7] [--threads 2] [--no-memory]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_stereosgbm import CONFIGS, load

MATCHERS = ("cv2 SGBM", "cv2 HH", "quality", "fast")


def make(name: str, nd: int):
    if name.startswith("cv2"):
        mode = cv2.STEREO_SGBM_MODE_SGBM if name == "cv2 SGBM" else cv2.STEREO_SGBM_MODE_HH
        m = cv2.StereoSGBM.create(minDisparity=0, numDisparities=nd, blockSize=5, P1=8 * 25, P2=32 * 25,
                                  uniquenessRatio=10, disp12MaxDiff=1, mode=mode)  # fmt: skip
        return m.compute
    import stereors  # after RAYON_NUM_THREADS is set

    return stereors.DenseStereo(num_disparities=nd, preset=name).compute


def timing_child(threads: int, runs: int) -> None:
    cv2.setNumThreads(threads)
    rows = []
    for w, h, nd, _bs, pair in CONFIGS:
        left, right = load(pair, (w, h), 1)
        fns = {n: make(n, nd) for n in ("cv2 SGBM", "quality", "fast")}
        times: dict[str, list[float]] = {n: [] for n in fns}
        for fn in fns.values():
            fn(left, right)  # warm-up: buffers, thread pools, code pages
        for _ in range(runs):
            for n, fn in fns.items():
                t0 = time.perf_counter()
                fn(left, right)
                times[n].append(time.perf_counter() - t0)
        rows.append({"size": f"{w}x{h} nd{nd}", "config": CONFIGS.index((w, h, nd, _bs, pair)),
                     **{n: statistics.median(t) for n, t in times.items()}})  # fmt: skip
    print(json.dumps(rows))


def memory_child(name: str, config: int, threads: int) -> None:
    cv2.setNumThreads(threads)
    w, h, nd, _bs, pair = CONFIGS[config]
    left, right = load(pair, (w, h), 1)
    fn = make(name, nd)
    with open("/proc/self/statm") as f:
        before = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    fn(left, right)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(max(peak - before, 0))


def run_child(args: list[str], threads: int) -> str:
    # OPENBLAS_NUM_THREADS: numpy's BLAS threads would otherwise spin beside both libraries.
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    return subprocess.run([sys.executable, __file__, *args], env=env, check=True, capture_output=True, text=True).stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--no-memory", action="store_true")
    ap.add_argument("--timing-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--memory-child", nargs=2, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.timing_child:
        return timing_child(a.threads, a.runs)
    if a.memory_child:
        return memory_child(a.memory_child[0], int(a.memory_child[1]), a.threads)
    rows = json.loads(run_child(["--timing-child", "--runs", str(a.runs), "--threads", str(a.threads)], a.threads))
    print(f"threads {a.threads}, median of {a.runs} interleaved calls; load average {os.getloadavg()[0]:.1f}")
    print(f"{'size':16} {'cv2 SGBM ms':>11} {'quality ms':>10} {'ratio':>6} {'fast ms':>8} {'ratio':>6}   peak MiB:"
          f" {'SGBM':>6} {'HH':>6} {'quality':>7} {'fast':>6}")  # fmt: skip
    for r in rows:
        mem = ["", "", "", ""]
        if not a.no_memory:
            mem = [f"{int(run_child(['--memory-child', n, str(r['config']), '--threads', str(a.threads)], a.threads)) / 2**20:.1f}"
                   for n in MATCHERS]  # fmt: skip
        print(f"{r['size']:16} {r['cv2 SGBM'] * 1e3:11.1f} {r['quality'] * 1e3:10.1f} {r['cv2 SGBM'] / r['quality']:6.2f}"
              f" {r['fast'] * 1e3:8.1f} {r['cv2 SGBM'] / r['fast']:6.2f}   {'':9} {mem[0]:>6} {mem[1]:>6} {mem[2]:>7} {mem[3]:>6}")  # fmt: skip


if __name__ == "__main__":
    main()
