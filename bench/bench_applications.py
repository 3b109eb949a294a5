"""Benchmark of the measurement applications: median wall time per frame of measure_gap,
measure_objects and TerrainMapper.add on 320 x 240 synthetic pairs, side by side in one run
with the cv2.StereoSGBM call each of them makes (same parameters, same pair), so the ratio
shows what the application adds on top of the matcher. Arunakumari et al. reports 15 frames/s.

Run: .venv/bin/python bench/bench_applications.py [--repeats N]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from stereors import synthetic
from stereors.kernels.subpixel import refine_disparity
from stereors.matching import resolve_matcher
from stereors.measure.gap import measure_gap
from stereors.measure.objects import measure_objects
from stereors.measure.terrain import TerrainMapper

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_subpixel
from _timing import compare


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    r = args.repeats

    g = synthetic.gap(0.33, 0.38)
    num_g, _ = g.rig.disparity_range(0.25)
    b = synthetic.blobs()
    num_b, _ = b.rig.disparity_range(0.2)
    t = synthetic.turret_sweep([0.0])[0]
    num_t, _ = t.rig.disparity_range(0.5)

    def terrain_add() -> None:
        TerrainMapper(t.rig, turret_offset=(0.0, 0.0, 0.3), pitch=math.radians(3), min_range=0.5).add(
            t.left, t.right, 0.0
        )

    rows = [
        ("measure_gap (1 frame)", lambda: measure_gap(g.left, g.right, g.rig), num_g, g),
        ("measure_objects", lambda: measure_objects(b.left, b.right, b.rig), num_b, b),
        ("TerrainMapper.add", terrain_add, num_t, t),
    ]
    print("320 x 240 synthetic pairs; median of", r, "runs")
    print(f"{'application':<24}{'ms/frame':>10}{'frames/s':>10}{'SGBM ms':>10}{'app/SGBM':>10}")
    for name, fn, num, frame in rows:
        sgbm = resolve_matcher("sgbm", num_disparities=num, block_size=5)
        timed = compare(lambda s=sgbm, f=frame: s(f.left, f.right), fn, r)
        t_app, t_sgbm = timed.ours_s, timed.peer_s
        print(f"{name:<24}{t_app * 1e3:>10.1f}{1 / t_app:>10.1f}{t_sgbm * 1e3:>10.1f}{t_app / t_sgbm:>10.2f}")

    # The one Rust kernel of the applications against its plain-loop reference, on a crop
    # small enough for the reference.
    crop = (slice(100, 130), slice(120, 160))
    left, right = g.left[crop].copy(), g.right[crop].copy()
    start = np.full(left.shape, 12.0, np.float32)
    # The plain-loop reference is slow: three rounds.
    timed = compare(lambda: reference_subpixel.refine_disparity(left, right, start, 3, 2, 5, 0.5, 1.0),
                    lambda: refine_disparity(left, right, start), min(r, 3))  # fmt: skip
    t_kernel, t_ref = timed.ours_s, timed.peer_s
    print(
        f"\nrefine_disparity 40 x 30, window 7 x 5: kernel {t_kernel * 1e3:.3f} ms, "
        f"numpy reference {t_ref * 1e3:.1f} ms, ratio {t_ref / t_kernel:.0f}x"
    )


if __name__ == "__main__":
    main()
