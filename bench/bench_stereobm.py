"""cv2.StereoBM vs stereors.StereoBM, side by side in one run, on real image pairs.

For each thread count (default 2, then 1) a child process is started with RAYON_NUM_THREADS
set (rayon's pool is fixed at first use) and cv2.setNumThreads set to the same number. In it,
both libraries run on the same inputs, calls interleaved (cv2, stereors, stereors, cv2, ...)
so that machine load hits both alike; each time is the median of --runs calls after a warm-up. The
outputs are checked identical before timing.

Prints, per configuration and image pair: cv2 ms and stereors ms (medians), the ratio of the
medians, and the median over rounds of each round's ratio cv2/stereors (the two calls of a round
run back to back, under the same load: the steadier figure on a shared machine); then the
1 -> 2 thread scaling of each library (ratio of medians).

    python bench/bench_stereobm.py [--runs 15] [--threads 2 1]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from functools import partial
from pathlib import Path

import cv2
import numpy as np

from _timing import compare

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data")).resolve()

PAIRS = {
    "motorcycle": ("middlebury2014_trainingQ_motorcycle", "im0.png", "im1.png"),
    "playground": ("eth3d_twoview_playground", "im0.png", "im1.png"),
    "kitti46": ("kitti2015_000046", "image_2_000046_10.png", "image_3_000046_10.png"),
}
# (width, height, numDisparities, blockSize): the four acceptance configurations.
CONFIGS = [(640, 480, 64, 21), (640, 480, 128, 15), (1280, 720, 128, 15), (320, 240, 48, 25)]


def load(name: str, size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    folder, lname, rname = PAIRS[name]
    imgs = [cv2.imread(str(DATA / folder / f), cv2.IMREAD_GRAYSCALE) for f in (lname, rname)]
    if any(i is None for i in imgs):
        raise SystemExit(f"missing test data in {DATA / folder}")
    return tuple(cv2.resize(i, size, interpolation=cv2.INTER_AREA) for i in imgs)  # type: ignore[return-value]


def child(threads: int, runs: int) -> None:
    import stereors  # imported here: after RAYON_NUM_THREADS is set by the parent

    cv2.setNumThreads(threads)
    rows = []
    for w, h, nd, bs in CONFIGS:
        for pair in PAIRS:
            left, right = load(pair, (w, h))
            ours, theirs = stereors.StereoBM_create(nd, bs), cv2.StereoBM_create(nd, bs)
            if not np.array_equal(ours.compute(left, right), theirs.compute(left, right)):
                raise SystemExit(f"outputs differ for {pair} {w}x{h} nd{nd} bs{bs}")
            timed = compare(partial(theirs.compute, left, right), partial(ours.compute, left, right), runs)
            rows.append(
                {
                    "config": f"{w}x{h} nd{nd} bs{bs}",
                    "pair": pair,
                    "cv2": timed.peer_s,
                    "rs": timed.ours_s,
                    # Each round's two calls ran back to back under the same machine load.
                    "paired": timed.paired_ratio,
                }
            )
    print(json.dumps(rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=15, help="timed calls per library and case (median)")
    ap.add_argument("--threads", type=int, nargs="+", default=[2, 1])
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.runs)
        return
    print(f"load average before: {os.getloadavg()}  (2 cores shared; numbers are noisy when busy)")
    results = {}
    for n in args.threads:
        # numpy's OpenBLAS threads may spin after start-up and steal the 2 cores from both.
        env = dict(os.environ, RAYON_NUM_THREADS=str(n), OPENBLAS_NUM_THREADS="1")
        out = subprocess.run(
            [sys.executable, __file__, "--child", str(n), "--runs", str(args.runs)],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        results[n] = json.loads(out.stdout)
        print(f"\n== {n} thread(s): median of {args.runs} interleaved calls ==")
        print(
            f"{'config':<24}{'pair':<12}{'cv2 ms':>9}{'stereors ms':>13}{'ratio of medians':>18}{'median paired ratio':>21}"
        )
        by_config: dict[str, list[float]] = {}
        for r in results[n]:
            ratio = r["cv2"] / r["rs"]
            by_config.setdefault(r["config"], []).append(r["paired"])
            print(
                f"{r['config']:<24}{r['pair']:<12}{r['cv2'] * 1e3:>9.2f}{r['rs'] * 1e3:>13.2f}{ratio:>18.2f}{r['paired']:>21.2f}"
            )
        print("cv2/stereors (median paired ratio) per configuration over the three pairs:")
        for config, ratios in by_config.items():
            print(f"  {config:<22} min {min(ratios):.2f}  median {statistics.median(ratios):.2f}")
    if 1 in results and 2 in results:
        print("\n== scaling 1 -> 2 threads (time with 1 / time with 2) ==")
        print(f"{'config':<24}{'pair':<12}{'cv2':>8}{'stereors':>10}")
        for r1, r2 in zip(results[1], results[2], strict=False):
            print(f"{r1['config']:<24}{r1['pair']:<12}{r1['cv2'] / r2['cv2']:>8.2f}{r1['rs'] / r2['rs']:>10.2f}")
    print(f"\nload average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
