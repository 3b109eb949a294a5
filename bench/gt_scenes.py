"""The real scenes with ground-truth disparity in the test data folder, loaded one way.

Each scene gives a rectified gray pair, the left-view ground truth in pixels (NaN where
unknown) and the mask of scored pixels: ground truth valid and, where the data set has one,
inside its non-occluded mask. The disparity range comes from the ground truth only: its
maximum rounded up to a multiple of 16.

    from gt_scenes import load_scenes
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data")).resolve()


@dataclass(frozen=True)
class Scene:
    name: str
    left: np.ndarray  # uint8 (H, W)
    right: np.ndarray
    gt: np.ndarray  # float32 (H, W) pixels, NaN unknown
    scored: np.ndarray  # bool (H, W)

    @property
    def num_disparities(self) -> int:
        return int(-(-int(np.ceil(np.nanmax(self.gt[self.scored]) + 1)) // 16) * 16)


def _gray(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FileNotFoundError(path)
    return img


def _pfm(path: Path) -> np.ndarray:
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    if kind != b"Pf":
        raise ValueError(f"{path}: only 1-channel PFM is read here")
    d = data.reshape(h, w)[::-1].astype(np.float32)
    return np.where(np.isfinite(d), d, np.nan).astype(np.float32)


def _scene(name: str, left: np.ndarray, right: np.ndarray, gt: np.ndarray, mask: np.ndarray | None = None) -> Scene:
    scored = np.isfinite(gt) & (gt > 0)
    if mask is not None:
        scored &= mask
    return Scene(name, left, right, np.where(scored | np.isfinite(gt), gt, np.nan).astype(np.float32), scored)


def _middlebury_v2(name: str, scale: float) -> Scene:
    f = DATA / f"middlebury_v2_eval_{name}"
    gt = _gray(f / "groundtruth.png").astype(np.float32) / scale
    gt[gt == 0] = np.nan
    return _scene(name, _gray(f / "imL.png"), _gray(f / "imR.png"), gt, _gray(f / "nonocc.png") > 0)


def _middlebury_2005(name: str) -> Scene:
    f = DATA / f"middlebury_2005_2006_{name}"
    gt = _gray(f / "disp1.png").astype(np.float32) / 2
    gt[gt == 0] = np.nan
    return _scene(name, _gray(f / "view1.png"), _gray(f / "view5.png"), gt)


def _aloe() -> Scene:
    f = DATA / "opencv_aloe"
    gt = _gray(f / "aloeGT.png").astype(np.float32)
    gt[gt == 0] = np.nan
    return _scene("aloe", _gray(f / "aloeL.jpg"), _gray(f / "aloeR.jpg"), gt)


def _motorcycle() -> Scene:
    f = DATA / "middlebury2014_trainingQ_motorcycle"
    mask = _gray(f / "mask0nocc.png") == 255
    return _scene("motorcycle", _gray(f / "im0.png"), _gray(f / "im1.png"), _pfm(f / "disp0GT.pfm"), mask)


def _eth3d(name: str) -> Scene:
    f = DATA / f"eth3d_twoview_{name}"
    return _scene(name, _gray(f / "im0.png"), _gray(f / "im1.png"), _pfm(f / "disp0.pfm"))


def _kitti() -> Scene:
    f = DATA / "kitti2015_000046"
    raw = cv2.imread(str(f / "disp_occ_0_000046_10.png"), cv2.IMREAD_UNCHANGED).astype(np.float32)
    gt = np.where(raw > 0, raw / 256, np.nan).astype(np.float32)
    return _scene("kitti46", _gray(f / "image_2_000046_10.png"), _gray(f / "image_3_000046_10.png"), gt)


LOADERS = {
    "tsukuba": lambda: _middlebury_v2("tsukuba", 16),
    "venus": lambda: _middlebury_v2("venus", 8),
    "teddy": lambda: _middlebury_v2("teddy", 4),
    "cones": lambda: _middlebury_v2("cones", 4),
    "cloth3": lambda: _middlebury_2005("cloth3"),
    "reindeer": lambda: _middlebury_2005("reindeer"),
    "wood2": lambda: _middlebury_2005("wood2"),
    "aloe": _aloe,
    "motorcycle": _motorcycle,
    "terrace": lambda: _eth3d("terrace"),
    "playground": lambda: _eth3d("playground"),
    "kitti46": _kitti,
}


def load_scenes(names: list[str] | None = None) -> list[Scene]:
    """The scenes named (all by default) that are present in the data folder."""
    out = []
    for name in names or list(LOADERS):
        try:
            out.append(LOADERS[name]())
        except FileNotFoundError:
            continue
    return out


def bad_rate(d: np.ndarray, scene: Scene, threshold: float) -> float:
    """Share of scored pixels with |d - gt| > threshold or no value (NaN)."""
    err = np.abs(d[scene.scored] - scene.gt[scene.scored])
    return float(np.mean(~(err <= threshold)))
