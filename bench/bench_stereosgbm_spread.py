"""cv2.StereoSGBM vs stereors.StereoSGBM in many fresh processes: the spread between processes.

A time that depends on where the allocator placed the buffers, or on how two threads happened
to fall into step, differs from one process to the next while each process is steady; the
median of one process hides it. This runs one setting (one of bench_stereosgbm.py's two
acceptance sizes, one mode) in --processes fresh processes, each with RAYON_NUM_THREADS and
cv2.setNumThreads at --threads, times cv2 and stereors interleaved (median of --runs calls
after a warm-up, outputs checked identical), and prints each process's medians and ratio,
then the median and spread of the ratios. --env NAME=VALUE sets a variable in the children
(e.g. MALLOC_ARENA_MAX=1 to compare allocator settings).

    python bench/bench_stereosgbm_spread.py [--mode SGBM] [--size 1280] [--processes 8] [--runs 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from functools import partial

import cv2
import numpy as np

from _timing import compare
from bench_stereosgbm import CONFIGS, MODES, load, params


def child(size: int, mode: str, threads: int, runs: int) -> None:
    import stereors  # after RAYON_NUM_THREADS is set

    cv2.setNumThreads(threads)
    w, h, nd, bs, pair = next(c for c in CONFIGS if c[0] == size)
    left, right = load(pair, (w, h), 1)
    p = params(nd, bs, 1, MODES[mode])
    theirs, ours = cv2.StereoSGBM.create(**p), stereors.StereoSGBM.create(**p)
    if not np.array_equal(theirs.compute(left, right), ours.compute(left, right)):
        raise SystemExit(f"outputs differ: {mode} {size}")
    timed = compare(partial(theirs.compute, left, right), partial(ours.compute, left, right), runs)
    print(json.dumps([timed.peer_s, timed.ours_s]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mode", choices=sorted(MODES), default="SGBM")
    ap.add_argument("--size", type=int, choices=[c[0] for c in CONFIGS], default=1280)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--processes", type=int, default=8)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--env", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        return child(a.size, a.mode, a.threads, a.runs)
    env = dict(os.environ, RAYON_NUM_THREADS=str(a.threads), OPENBLAS_NUM_THREADS="1")
    env.update(kv.split("=", 1) for kv in a.env)
    args = ["--child", "--mode", a.mode, "--size", str(a.size), "--threads", str(a.threads), "--runs", str(a.runs)]
    load_avg = os.getloadavg()
    print(f"{a.mode} {a.size} threads {a.threads} {' '.join(a.env)}; median of {a.runs} interleaved calls per process;"
          f" load average at start {load_avg[0]:.2f} {load_avg[1]:.2f} {load_avg[2]:.2f}")  # fmt: skip
    print(f"{'process':>7} {'cv2 ms':>8} {'ours ms':>8} {'ratio':>6}")
    ratios = []
    for i in range(a.processes):
        out = subprocess.run([sys.executable, __file__, *args], env=env, check=True, capture_output=True, text=True)
        peer, ours = json.loads(out.stdout)
        ratios.append(peer / ours)
        print(f"{i:7d} {peer * 1e3:8.1f} {ours * 1e3:8.1f} {peer / ours:6.2f}")
    print(f"ratio median {statistics.median(ratios):.2f}, min {min(ratios):.2f}, max {max(ratios):.2f}")


if __name__ == "__main__":
    main()
