"""The picture in the README's DenseStereo section: one real scene (Middlebury 2003 Cones),
left image | cv2.StereoSGBM MODE_SGBM | stereors.DenseStereo (quality) | its confidence,
side by side, disparities in one colour scale (black = no output).

    .venv/bin/python examples/dense_picture.py [-o docs/dense_cones.png]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import cv2
import numpy as np

from stereors import DenseStereo

ROOT = Path(__file__).resolve().parents[1]


def colour(d: np.ndarray, top: float) -> np.ndarray:
    v = np.clip(np.nan_to_num(d, nan=0.0) / top * 255, 0, 255).astype(np.uint8)
    img = cv2.applyColorMap(v, cv2.COLORMAP_TURBO)
    img[~np.isfinite(d)] = 0
    return img


def label(img: np.ndarray, text: str) -> np.ndarray:
    out = img.copy()
    cv2.rectangle(out, (0, 0), (out.shape[1], 26), (0, 0, 0), -1)
    cv2.putText(out, text, (5, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 255), 2, cv2.LINE_AA)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "dense_cones.png"))
    a = ap.parse_args()
    data = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data"))
    folder = data / "middlebury_v2_eval_cones"
    left, right = (cv2.imread(str(folder / f), cv2.IMREAD_GRAYSCALE) for f in ("imL.png", "imR.png"))
    nd = 64
    sgbm = cv2.StereoSGBM.create(minDisparity=0, numDisparities=nd, blockSize=5, P1=200, P2=800,
                                 uniquenessRatio=10, disp12MaxDiff=1, mode=cv2.STEREO_SGBM_MODE_SGBM)  # fmt: skip
    raw = sgbm.compute(left, right)
    theirs = np.where(raw >= 0, raw / 16.0, np.nan)
    r = DenseStereo(num_disparities=nd, preset="quality").compute(left, right)
    top = float(np.nanmax(r.disparity))
    conf = cv2.applyColorMap((np.clip(r.confidence, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    panels = [
        label(cv2.cvtColor(left, cv2.COLOR_GRAY2BGR), "left image"),
        label(colour(theirs, top), "cv2 StereoSGBM"),
        label(colour(r.disparity, top), "DenseStereo quality"),
        label(conf, "confidence"),
    ]
    pic = cv2.hconcat(panels)
    pic = cv2.resize(pic, (pic.shape[1] // 2, pic.shape[0] // 2), interpolation=cv2.INTER_AREA)
    tmp = Path(a.output).with_suffix(".tmp.png")
    cv2.imwrite(str(tmp), pic, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    os.replace(tmp, a.output)
    print(f"wrote {a.output} ({pic.shape[1]}x{pic.shape[0]})")


if __name__ == "__main__":
    main()
