"""The WLS post-filter on cv2.StereoBM output against Middlebury ground truth.

For the four Middlebury 2001/2003 evaluation pairs in the test data, the bad-pixel rate
(non-occluded pixels with ground truth whose disparity is off by more than 1 px or missing)
of cv2.StereoBM (block 15) before and after ``stereors.wls_filter`` with cv2's defaults
(lambda 8000, sigma_color 1.5), and the filter's time.

    .venv/bin/python examples/wls_middlebury.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import cv2
import numpy as np

from stereors import wls_filter
from stereors.matching import from_cv2_disparity

PAIRS = [("tsukuba", 16, 32), ("venus", 8, 32), ("teddy", 4, 64), ("cones", 4, 64)]


def main() -> None:
    data = Path(os.environ.get("STEREORS_TEST_DATA", Path(__file__).resolve().parents[1].parent / "shared" / "data"))
    print(f"{'pair':<10}{'StereoBM bad %':>16}{'+ WLS bad %':>13}{'WLS ms':>9}")
    before, after = [], []
    for name, scale, nd in PAIRS:
        folder = data / f"middlebury_v2_eval_{name}"
        left, right = (cv2.imread(str(folder / f), cv2.IMREAD_GRAYSCALE) for f in ("imL.png", "imR.png"))
        gt = cv2.imread(str(folder / "groundtruth.png"), cv2.IMREAD_UNCHANGED)
        gt = (gt[..., 0] if gt.ndim == 3 else gt).astype(np.float32) / scale
        mask = (cv2.imread(str(folder / "nonocc.png"), cv2.IMREAD_GRAYSCALE) > 0) & (gt > 0)
        d = from_cv2_disparity(cv2.StereoBM.create(numDisparities=nd, blockSize=15).compute(left, right))
        t0 = time.perf_counter()
        f = wls_filter(d, left)
        ms = (time.perf_counter() - t0) * 1e3
        bad = [float((np.abs(np.nan_to_num(x, nan=1e9) - gt)[mask] > 1).mean()) for x in (d, f)]
        before.append(bad[0])
        after.append(bad[1])
        print(f"{name:<10}{100 * bad[0]:>16.1f}{100 * bad[1]:>13.1f}{ms:>9.1f}")
    print(f"{'mean':<10}{100 * np.mean(before):>16.1f}{100 * np.mean(after):>13.1f}")


if __name__ == "__main__":
    main()
