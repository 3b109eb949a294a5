"""Benchmark of the synthetic renderer: median wall time of a 640 x 480 stereo pair of
the living room of "Grid-Edge-Depth Map Building" (well under a second is the aim), beside cv2.StereoSGBM on the same
pair for scale, and the Rust kernel against the numpy reference (tests/reference_synthetic.py)
on the same small view, side by side in one run.

Run: .venv/bin/python bench/bench_synthetic.py [--repeats N]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import reference_synthetic as ref
from _timing import compare, median_s
from stereors import _core
from stereors import synthetic as syn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    print("640 x 480 pair of room_with_obstacles() (render_stereo: both views, truth, noise)")
    print(f"{'supersample':>12} {'rays/pixel':>11} {'median s':>10}")
    for s in (1, 2, 3):
        t = median_s(lambda s=s: syn.room_with_obstacles(width=640, height=480, supersample=s), args.repeats)
        rays = s * s + (s + 1) % 2  # an odd factor's middle ray is the pixel-centre ray
        print(f"{s:>12} {rays:>11} {t:>10.3f}")

    frame = syn.room_with_obstacles(width=640, height=480)
    sgbm = cv2.StereoSGBM.create(0, 96, 5, P1=200, P2=800, mode=cv2.STEREO_SGBM_MODE_SGBM)
    timed = compare(lambda: sgbm.compute(frame.left, frame.right), lambda: syn.room_with_obstacles(width=640, height=480),
                    args.repeats)  # fmt: skip
    t_render, t_sgbm = timed.ours_s, timed.peer_s
    print(
        f"\ndefault render (supersample {syn.render.DEFAULT_SUPERSAMPLE}) {t_render:.3f} s"
        f" vs cv2.StereoSGBM (96 disparities, block 5) on it {t_sgbm:.3f} s: ratio {t_render / t_sgbm:.2f}"
    )

    small = syn.room_with_obstacles(width=64, height=48)
    rows, _ = small.scene.packed()
    cam, r = small.camera, small.rig
    view = (
        cam.rotation.tolist(),
        cam.left_origin.tolist(),
        r.focal_px,
        r.focal_px,
        r.cx,
        r.cy,
        r.width,
        r.height,
        2,
        list(small.scene.light),
        small.scene.ambient,
        small.scene.background,
    )
    # The numpy reference is slow: half the rounds.
    timed = compare(lambda: ref.render_view(rows, *view), lambda: _core.render_view(rows, *view),
                    max(1, args.repeats // 2))  # fmt: skip
    t_kernel, t_ref = timed.ours_s, timed.peer_s
    print(
        f"one 64 x 48 view, supersample 2: Rust kernel {t_kernel * 1e3:.2f} ms,"
        f" numpy reference {t_ref * 1e3:.1f} ms: speed-up {t_ref / t_kernel:.0f}x"
    )


if __name__ == "__main__":
    main()
