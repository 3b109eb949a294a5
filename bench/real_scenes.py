"""The real stereo pairs with ground truth in the shared data folder, loaded one way.

Each :class:`RealScene` holds the rectified pair (uint8 BGR as cv2 reads it), the left-view
ground-truth disparity (float32 pixels, NaN where the data set has none or where its mask
marks the pixel occluded), the rig and the search range.

Ground-truth formats (each folder's PROVENANCE.txt):

* PFM (Middlebury 2014, ETH3D): float32, rows stored bottom to top, +inf = no truth;
* KITTI 2015 ``disp_occ_0``: 16-bit PNG, disparity = value / 256, 0 = no truth;
* Middlebury 2001-2006 PNGs: 8-bit (some palette images, read as gray), disparity = value /
  scale (16 Tsukuba, 8 Venus, 4 Teddy and Cones, 2 for the half-size 2005/2006 sets, 1 for
  the full-size Aloe), 0 = no truth;
* masks: Middlebury v2 ``nonocc.png`` (255 scored), MiddEval3 ``mask0nocc.png`` (255
  non-occluded); the others have none (their truth already leaves out occluded pixels, except
  KITTI's ``disp_occ`` which includes them).

Rigs come from the data set's own calibration file (Middlebury 2014 and ETH3D ``calib.txt``,
KITTI ``calib_cam_to_cam``, via :func:`stereors.read_dataset_calibration`). The Middlebury
2001-2006 sets ship none: they get a nominal rig (f = 1000 px, B = 0.1 m, doffs = 0), so
their depths are in an arbitrary unit, but every relative error is exact for doffs = 0, the
depth step of one disparity pixel relative to depth is 1 / d whatever f B, and with a true
doffs > 0 the relative errors would only be smaller.

The search range of every scene is one rule: the largest true disparity plus 2 px, rounded up
to a multiple of 16 (what a user sets from the nearest range the rig must see).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from stereors import StereoRig, read_dataset_calibration

__all__ = ["RealScene", "load_real_scenes", "read_pfm", "data_root", "SCENE_NAMES"]

NOMINAL_FOCAL_PX = 1000.0
NOMINAL_BASELINE_M = 0.1


def data_root() -> Path:
    """STEREORS_TEST_DATA, or ../shared/data beside the repository (as tests/conftest.py)."""
    repo = Path(__file__).resolve().parents[1]
    return Path(os.environ.get("STEREORS_TEST_DATA", repo.parent / "shared" / "data")).resolve()


@dataclass(frozen=True, eq=False)
class RealScene:
    """One real rectified pair and its left-view truth."""

    name: str
    left: np.ndarray
    right: np.ndarray
    truth: np.ndarray  # float32 px, NaN = not scored
    rig: StereoRig
    calibrated: bool  # the rig comes from the data set's file (else nominal f B)
    num_disparities: int

    @property
    def truth_depth(self) -> np.ndarray:
        """float64 true depth in the rig's unit, NaN where not scored."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.rig.focal_px * self.rig.baseline / (self.truth.astype(np.float64) + self.rig.doffs)


def read_pfm(path: str | os.PathLike[str]) -> np.ndarray:
    """A one-channel PFM image as float32 (H, W), top row first."""
    with open(path, "rb") as fh:
        kind = fh.readline().strip()
        if kind != b"Pf":
            raise ValueError(f"{path}: only one-channel PFM ('Pf') is read, got {kind!r}")
        dims = fh.readline().split()
        while len(dims) < 2:  # width and height may sit on separate lines
            dims += fh.readline().split()
        w, h = int(dims[0]), int(dims[1])
        scale = float(fh.readline().strip())
        data = np.frombuffer(fh.read(4 * w * h), dtype="<f4" if scale < 0 else ">f4")
    if data.size != w * h:
        raise ValueError(f"{path}: {data.size} values for a {w}x{h} PFM")
    return np.ascontiguousarray(data.reshape(h, w)[::-1]).astype(np.float32)


def _png_gray(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)  # palette PNGs come out as their gray values
    if img is None:
        raise FileNotFoundError(path)
    return img


def _image(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(path)
    return img


def _from_png(path: Path, scale: float) -> np.ndarray:
    raw = _png_gray(path).astype(np.float32)
    return np.where(raw > 0, raw / scale, np.nan).astype(np.float32)


def _search_range(truth: np.ndarray) -> int:
    return int(math.ceil((np.nanmax(truth) + 2.0) / 16.0) * 16)


def _nominal(shape: tuple[int, ...]) -> StereoRig:
    h, w = shape[:2]
    return StereoRig(NOMINAL_FOCAL_PX, NOMINAL_BASELINE_M, (w - 1) / 2.0, (h - 1) / 2.0, w, h)


def _middlebury_v2(folder: Path, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, StereoRig, bool]:
    left, right = _image(folder / "imL.png"), _image(folder / "imR.png")
    truth = _from_png(folder / "groundtruth.png", scale)
    truth[_png_gray(folder / "nonocc.png") != 255] = np.nan
    return left, right, truth, _nominal(left.shape), False


def _middlebury_0506(folder: Path, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, StereoRig, bool]:
    left = _image(folder / ("view1.png" if (folder / "view1.png").exists() else "aloeL.jpg"))
    right = _image(folder / ("view5.png" if (folder / "view5.png").exists() else "aloeR.jpg"))
    gt = folder / ("disp1.png" if (folder / "disp1.png").exists() else "aloeGT.png")
    return left, right, _from_png(gt, scale), _nominal(left.shape), False


def _pfm_scene(folder: Path, disp: str, mask: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, StereoRig, bool]:
    left, right = _image(folder / "im0.png"), _image(folder / "im1.png")
    truth = read_pfm(folder / disp)
    truth[~np.isfinite(truth)] = np.nan
    if mask is not None:
        truth[_png_gray(folder / mask) != 255] = np.nan
    return left, right, truth, read_dataset_calibration(folder / "calib.txt"), True


def _kitti(folder: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, StereoRig, bool]:
    left, right = _image(folder / "image_2_000046_10.png"), _image(folder / "image_3_000046_10.png")
    raw = cv2.imread(str(folder / "disp_occ_0_000046_10.png"), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.dtype != np.uint16:
        raise ValueError(f"{folder}: KITTI ground truth must be a 16-bit PNG")
    truth = np.where(raw > 0, raw.astype(np.float32) / 256.0, np.nan).astype(np.float32)
    return left, right, truth, read_dataset_calibration(folder / "calib_cam_to_cam_2011_09_26.txt"), True


# name -> (folder, loader). The scikit-image copy of Motorcycle is left out: the same scene
# as MiddEval3's, with its calibration only in a docstring.
_SCENES = {
    "tsukuba": ("middlebury_v2_eval_tsukuba", lambda p: _middlebury_v2(p, 16.0)),
    "venus": ("middlebury_v2_eval_venus", lambda p: _middlebury_v2(p, 8.0)),
    "teddy": ("middlebury_v2_eval_teddy", lambda p: _middlebury_v2(p, 4.0)),
    "cones": ("middlebury_v2_eval_cones", lambda p: _middlebury_v2(p, 4.0)),
    "cloth3": ("middlebury_2005_2006_cloth3", lambda p: _middlebury_0506(p, 2.0)),
    "reindeer": ("middlebury_2005_2006_reindeer", lambda p: _middlebury_0506(p, 2.0)),
    "wood2": ("middlebury_2005_2006_wood2", lambda p: _middlebury_0506(p, 2.0)),
    "aloe": ("opencv_aloe", lambda p: _middlebury_0506(p, 1.0)),
    "motorcycle": ("middlebury2014_trainingQ_motorcycle", lambda p: _pfm_scene(p, "disp0GT.pfm", "mask0nocc.png")),
    "terrace": ("eth3d_twoview_terrace", lambda p: _pfm_scene(p, "disp0.pfm", None)),
    "playground": ("eth3d_twoview_playground", lambda p: _pfm_scene(p, "disp0.pfm", None)),
    "kitti_000046": ("kitti2015_000046", _kitti),
}
SCENE_NAMES = tuple(_SCENES)


def load_real_scenes(
    root: str | os.PathLike[str] | None = None, names: tuple[str, ...] | None = None
) -> list[RealScene]:
    """The real scenes found under ``root`` (default :func:`data_root`), in a fixed order;
    folders that are absent are left out."""
    base = data_root() if root is None else Path(root)
    scenes = []
    for name in names or SCENE_NAMES:
        folder_name, loader = _SCENES[name]
        folder = base / folder_name
        if not folder.is_dir():
            continue
        left, right, truth, rig, calibrated = loader(folder)
        if truth.shape != left.shape[:2] or right.shape != left.shape:
            raise ValueError(f"{folder}: images {left.shape}/{right.shape} and truth {truth.shape} differ in size")
        if (rig.width, rig.height) != (left.shape[1], left.shape[0]):
            raise ValueError(f"{folder}: calibration size {rig.size} is not the images' {left.shape[1::-1]}")
        scenes.append(RealScene(name, left, right, truth, rig, calibrated, _search_range(truth)))
    return scenes
