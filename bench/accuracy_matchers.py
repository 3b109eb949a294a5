"""Accuracy of the dense matcher against cv2 on every real scene with ground truth.

One table over the scenes of the test data folder (bench/gt_scenes.py): scene, size,
disparities, then per matcher bad-1.0 and bad-2.0 (share of scored pixels off by more than
1 / 2 px, pixels without output counted bad), the invalid share and the time, with the means.
The same parameters on every scene; only the disparity range comes from the scene (its
ground-truth maximum, rounded up to 16). Matchers: cv2.StereoBM (block 11), cv2.StereoSGBM
MODE_SGBM (block 5, P1 8*25, P2 32*25, uniqueness 10, disp12MaxDiff 1), the same with a plain
fill of each hole from the farther of its left/right valid neighbours, and
stereors.DenseStereo in both presets. Also, per scene, the bad-2.0 rate of the 50 % most
confident pixels of each preset next to its overall rate.

    python bench/accuracy_matchers.py [--scenes tsukuba,venus,...] [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from gt_scenes import LOADERS, Scene, bad_rate, load_scenes


def cv2_bm(s: Scene, nd: int) -> np.ndarray:
    raw = cv2.StereoBM.create(numDisparities=nd, blockSize=11).compute(s.left, s.right)
    return np.where(raw >= 0, raw / 16.0, np.nan).astype(np.float32)


def cv2_sgbm(s: Scene, nd: int) -> np.ndarray:
    m = cv2.StereoSGBM.create(minDisparity=0, numDisparities=nd, blockSize=5, P1=8 * 25, P2=32 * 25,
                              uniquenessRatio=10, disp12MaxDiff=1, mode=cv2.STEREO_SGBM_MODE_SGBM)  # fmt: skip
    raw = m.compute(s.left, s.right)
    return np.where(raw >= 0, raw / 16.0, np.nan).astype(np.float32)


def plain_fill(d: np.ndarray) -> np.ndarray:
    """Each NaN from the farther (smaller disparity) of its nearest valid left/right neighbours."""
    h, w = d.shape
    idx = np.where(np.isfinite(d), np.arange(w)[None, :], -1)
    left_i = np.maximum.accumulate(idx, axis=1)
    idx_r = np.where(np.isfinite(d), np.arange(w)[None, :], w)
    right_i = np.minimum.accumulate(idx_r[:, ::-1], axis=1)[:, ::-1]
    rows = np.arange(h)[:, None]
    lv = np.where(left_i >= 0, d[rows, np.clip(left_i, 0, w - 1)], np.nan)
    rv = np.where(right_i < w, d[rows, np.clip(right_i, 0, w - 1)], np.nan)
    return np.where(np.isfinite(d), d, np.fmin(lv, rv)).astype(np.float32)


def dense(preset: str):
    from stereors import DenseStereo

    return lambda s, nd: DenseStereo(num_disparities=nd, preset=preset).compute(s.left, s.right)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", default=",".join(LOADERS))
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    os.environ.setdefault("RAYON_NUM_THREADS", str(a.threads))
    cv2.setNumThreads(a.threads)
    matchers = {
        "cv2 BM": cv2_bm,
        "cv2 SGBM": cv2_sgbm,
        "SGBM+fill": lambda s, nd: plain_fill(cv2_sgbm(s, nd)),
        "quality": dense("quality"),
        "fast": dense("fast"),
    }
    scenes = load_scenes(a.scenes.split(","))
    print(f"{len(scenes)} scenes; threads {a.threads}; load {os.getloadavg()[0]:.1f}")
    head = f"{'scene':11} {'size':>9} {'nd':>4}"
    for name in matchers:
        head += f" | {name:>9}: {'bad1':>5} {'bad2':>5} {'inv':>5} {'ms':>6}"
    print(head)
    acc: dict[str, list[tuple[float, float, float, float]]] = {n: [] for n in matchers}
    conf_rows = []
    for s in scenes:
        nd = s.num_disparities
        line = f"{s.name:11} {s.left.shape[1]:4}x{s.left.shape[0]:<4} {nd:4}"
        for name, fn in matchers.items():
            t0 = time.perf_counter()
            out = fn(s, nd)
            ms = (time.perf_counter() - t0) * 1e3
            d = out if isinstance(out, np.ndarray) else out.disparity
            inv = float(np.isnan(d[s.scored]).mean())
            r = (bad_rate(d, s, 1.0), bad_rate(d, s, 2.0), inv, ms)
            acc[name].append(r)
            line += f" | {'':>9}  {100 * r[0]:5.1f} {100 * r[1]:5.1f} {100 * r[2]:5.1f} {r[3]:6.0f}"
            if not isinstance(out, np.ndarray):
                c = out.confidence[s.scored]
                bad = ~(np.abs(d[s.scored] - s.gt[s.scored]) <= 2.0)
                top = np.argsort(-c, kind="stable")[: len(c) // 2]
                conf_rows.append((s.name, name, float(bad.mean()), float(bad[top].mean())))
        print(line, flush=True)
    # The 11-scene mean leaves out the full-size Aloe: the set on which cv2 SGBM's 13.7 %
    # bad-2.0 and 10.2 % invalid (the numbers quoted for it) reproduce.
    names = [s.name for s in scenes]
    for label, keep in (("mean", names), ("mean w/o aloe", [n for n in names if n != "aloe"])):
        idx = [i for i, n in enumerate(names) if n in keep]
        line = f"{label:14} {len(idx):2} scenes  "
        for name in matchers:
            m = np.mean([acc[name][i] for i in idx], axis=0)
            line += f" | {'':>9}  {100 * m[0]:5.1f} {100 * m[1]:5.1f} {100 * m[2]:5.1f} {m[3]:6.0f}"
        print(line)
    print("\nconfidence: bad-2.0 over all scored pixels vs over the 50 % most confident")
    for scene, name, all_, top in conf_rows:
        print(
            f"{scene:11} {name:8} all {100 * all_:5.1f} %  top half {100 * top:5.1f} %  ratio {top / max(all_, 1e-12):.2f}"
        )


if __name__ == "__main__":
    main()
