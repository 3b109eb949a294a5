"""Foundation kernels against their numpy references, and sad_disparity against cv2.StereoBM.

Prints, per kernel, the median time of the Rust kernel and of its numpy reference (from
tests/reference.py) measured side by side in this run, and their ratio; for sad_disparity
also cv2.StereoBM at the same size, disparity count and block, same thread count.

    .venv/bin/python bench/bench_kernels.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import reference as ref  # noqa: E402  (tests/ is put on the path just above)
import stereors  # noqa: E402  (after the tests folder is on the path)
from _timing import Comparison, compare, print_ratio, ratio_header  # noqa: E402


def real_pair(size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, str]:
    data = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data"))
    folder = data / "middlebury_v2_eval_cones"
    if (folder / "imL.png").exists():
        left = cv2.imread(str(folder / "imL.png"), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(str(folder / "imR.png"), cv2.IMREAD_GRAYSCALE)
        return (
            cv2.resize(left, size, interpolation=cv2.INTER_AREA),
            cv2.resize(right, size, interpolation=cv2.INTER_AREA),
            "Middlebury cones",
        )
    rng = np.random.default_rng(0)
    left = rng.integers(0, 256, (size[1], size[0]), dtype=np.uint8)
    return left, np.roll(left, -8, axis=1), "random texture"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=9, help="timed runs per measurement (median)")
    args = parser.parse_args()
    threads = int(os.environ.get("RAYON_NUM_THREADS", os.cpu_count() or 1))
    cv2.setNumThreads(threads)
    print(f"threads: stereors (rayon) {threads}, cv2 {cv2.getNumThreads()}; median of {args.repeats} runs\n")

    rows: list[tuple[str, Comparison, str]] = []
    print(ratio_header())
    for w, h, nd, bs in [(320, 240, 48, 25), (640, 480, 128, 15)]:
        left, right, source = real_pair((w, h))
        ours = partial(stereors.sad_disparity, left, right, num_disparities=nd, block_size=bs)
        bm = cv2.StereoBM_create(numDisparities=nd, blockSize=bs)
        label = f"sad_disparity {w}x{h} nd{nd} b{bs}"
        rows.append((label, compare(partial(bm.compute, left, right), ours, args.repeats), f"cv2.StereoBM ({source})"))
        # The numpy reference is slow: fewer rounds.
        reps = max(1, min(3, args.repeats))
        rows.append((label, compare(partial(ref.sad_disparity, left, right, nd, bs), ours, reps), "numpy reference"))

    left, right, _ = real_pair((640, 480))
    disp = stereors.sad_disparity(left, right, num_disparities=64, block_size=15, subpixel=True)
    rig = stereors.StereoRig(428.0 * 2, 0.07, 319.5, 239.5, 640, 480)
    depth = stereors.disparity_to_depth(disp, rig)
    edges = stereors.sobel_edges(left)
    ged = stereors.edge_depth(depth, edges, far=5.0)
    rng = np.random.default_rng(1)
    lidar = rng.integers(-1, 101, (1000, 1000)).astype(np.int8)
    camera = rng.integers(-1, 101, (1000, 1000)).astype(np.int8)
    fb = rig.focal_px * rig.baseline
    cases = [
        (
            "disparity_to_depth 640x480",
            lambda: stereors.disparity_to_depth(disp, rig),
            lambda: ref.disparity_to_depth(disp, rig.focal_px, rig.baseline),
        ),
        (
            "reproject_image_to_3d 640x480 (vs cv2)",
            lambda: stereors.reproject_image_to_3d(disp, rig.Q),
            lambda: cv2.reprojectImageTo3D(disp, rig.Q),
        ),
        (
            "reproject_image_to_3d 640x480",
            lambda: stereors.reproject_image_to_3d(disp, rig.Q),
            lambda: ref.reproject_direct(disp, rig.Q),
        ),
        ("sobel_edges 640x480", lambda: stereors.sobel_edges(left), lambda: ref.sobel_edges(left)),
        (
            "edge_depth 640x480",
            lambda: stereors.edge_depth(depth, edges, far=5.0),
            lambda: ref.edge_depth(depth, edges, 5.0),
        ),
        (
            "grid_reduce 640x480 5x5 min",
            lambda: stereors.grid_reduce(ged, 5, 5),
            lambda: ref.grid_reduce(ged, 5, 5, "min"),
        ),
        (
            "fuse_occupancy 1000x1000",
            lambda: stereors.fuse_occupancy(lidar, camera),
            lambda: ref.fuse_occupancy(lidar, camera),
        ),
    ]
    del fb
    for name, ours_fn, peer_fn in cases:
        peer_name = "cv2.reprojectImageTo3D" if "vs cv2" in name else "numpy reference"
        rows.append((name, compare(peer_fn, ours_fn, args.repeats), peer_name))

    for name, result, peer_name in rows:
        print_ratio(name, result, peer_name)


if __name__ == "__main__":
    main()
