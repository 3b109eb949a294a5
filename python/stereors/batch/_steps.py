"""The per-frame steps of ``stereors run``: each turns one :class:`~stereors.sources.Frame`
into a :class:`FrameResult` (a summary row, encoded files, the arrays behind them) and can
read a finished frame's arrays back from its files (resume).

Steps are built inside the process that runs them from the pipeline's name, its parameters
and the rig, so nothing unpicklable crosses a process or machine boundary.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..cloud import _ply_bytes, load_ply, point_cloud
from ..errors import StereoError
from ..matching.registry import get_matcher, resolve_matcher
from ..rig import StereoRig
from ..sources import Frame
from ._png16 import decode_png16, encode_png16
from ._result import FrameResult

__all__ = ["CloudStep", "DepthStep", "DisparityStep", "Step", "gray", "npy_bytes"]

DISPARITY_KEY, DEPTH_KEY = "stereors:disparity_scale", "stereors:depth_scale"


def gray(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image


def npy_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return buf.getvalue()


class Step:
    """Base of the steps: parameters with defaults, the rig, rectification."""

    name = ""
    needs_rig = True
    accumulates = False
    # Parameter name -> default; ``None`` means "the pipeline's own default".
    PARAMS: dict[str, Any] = {}
    # Keys of ``data`` an accumulating step needs from every frame (kept when data is not).
    CONTRIBUTION: tuple[str, ...] = ()

    def __init__(self, rig: Any, params: dict[str, Any]) -> None:
        unknown = sorted(set(params) - set(self.PARAMS))
        if unknown:
            raise TypeError(
                f"pipeline {self.name!r} takes no parameter {', '.join(unknown)}; "
                f"it takes {', '.join(sorted(self.PARAMS)) or 'none'}"
            )
        self.params = {**self.PARAMS, **{k: v for k, v in params.items() if v is not None}}
        from ..calibration import Rectifier, StereoCalibration

        self._rectifier = None
        if isinstance(rig, StereoCalibration):
            self._rectifier = Rectifier(rig)
            rig = rig.rig
        if rig is None and self.needs_rig:
            raise StereoError(
                f"pipeline {self.name!r} needs the rig: give --rig FILE (the source carries no CameraInfo)"
            )
        if rig is not None and not isinstance(rig, StereoRig):
            raise TypeError(f"rig must be a StereoRig or a StereoCalibration, got {type(rig).__name__}")
        self.rig: StereoRig | None = rig
        m = self.params.get("matcher")
        if isinstance(m, str):
            get_matcher(m)  # an unknown name fails here, naming the registered ones

    def images(self, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
        """The frame's pair, rectified when the rig is a calibration, checked against the rig's size."""
        left, right = frame.left, frame.right
        if self._rectifier is not None:
            left, right = self._rectifier.rectify(left, right)
        if self.rig is not None and left.shape[:2] != (self.rig.height, self.rig.width):
            raise StereoError(
                f"the rig is for {self.rig.width}x{self.rig.height} images but frame {frame.index} is "
                f"{left.shape[1]}x{left.shape[0]}"
            )
        return left, right

    def result(self, frame: Frame, row: dict[str, Any], files: dict[str, bytes], data: dict[str, Any]) -> FrameResult:
        return FrameResult(frame.index, frame.timestamp, frame.nanoseconds, row, data, sorted(files), files=files)

    def process(self, frame: Frame) -> FrameResult:
        raise NotImplementedError

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        """The arrays of a finished frame, read back from its files."""
        return {}

    def accumulator(self) -> Any:
        return None


class DisparityStep(Step):
    """Left-view disparity: 16-bit PNG (value / scale pixels, 0 = invalid; the scale in
    the PNG's ``stereors:disparity_scale`` text entry) or float32 ``.npy`` (NaN invalid)."""

    name = "disparity"
    needs_rig = False
    PARAMS = {"matcher": "sgbm", "num_disparities": 64, "block_size": 5, "format": "png", "pictures": False}

    def __init__(self, rig: Any, params: dict[str, Any]) -> None:
        super().__init__(rig, params)
        p = self.params
        if p["format"] not in ("png", "npy"):
            raise ValueError(f"format must be 'png' or 'npy', got {p['format']!r}")
        self._match = resolve_matcher(p["matcher"], num_disparities=p["num_disparities"], block_size=p["block_size"])
        n = -(-int(p["num_disparities"]) // 16) * 16
        # 1/256 px (KITTI's scale) while the largest disparity fits in 16 bits.
        self.scale = 256.0 if n <= 255 else 65535.0 // n

    def disparity(self, frame: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        left, right = self.images(frame)
        return self._match(gray(left), gray(right)), left, right

    def encode(self, d: np.ndarray) -> tuple[str, bytes]:
        if self.params["format"] == "npy":
            return "npy", npy_bytes(d)
        v = np.where(np.isfinite(d) & (d > 0), np.clip(np.rint(d * self.scale), 1, 65535), 0).astype(np.uint16)
        return "png", encode_png16(v, {DISPARITY_KEY: f"{self.scale:g}", "stereors:unit": "pixel"})

    def stats(self, d: np.ndarray) -> dict[str, Any]:
        ok = np.isfinite(d)
        return {
            "valid": round(float(ok.mean()), 6),
            "median_disparity": round(float(np.median(d[ok])), 4) if ok.any() else "",
        }

    def picture(self, frame: Frame, d: np.ndarray, files: dict[str, bytes]) -> dict[str, bytes]:
        """With ``pictures``: the colour-coded disparity too (near warm, invalid black)."""
        if self.params["pictures"]:
            from ..visualize import colorize_disparity

            ok, buf = cv2.imencode(".png", colorize_disparity(d, max_disparity=float(self.params["num_disparities"])))
            if ok:
                files[f"pictures/{frame.index:06d}.png"] = buf.tobytes()
        return files

    def process(self, frame: Frame) -> FrameResult:
        d, _, _ = self.disparity(frame)
        ext, data = self.encode(d)
        files = self.picture(frame, d, {f"disparity/{frame.index:06d}.{ext}": data})
        return self.result(frame, self.stats(d), files, {"disparity": d})

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        return {"disparity": read_disparity(folder / next(p for p in paths if p.startswith("disparity/")))}


def read_disparity(path: str | Path) -> np.ndarray:
    """A disparity file of ``stereors run`` as float32 pixels, NaN invalid."""
    p = Path(path)
    if p.suffix == ".npy":
        return np.load(p, allow_pickle=False)
    v, scale = decode_png16(p.read_bytes(), DISPARITY_KEY)
    return np.where(v > 0, v.astype(np.float32) / np.float32(scale), np.float32(np.nan)).astype(np.float32)


def read_depth(path: str | Path) -> np.ndarray:
    """A depth file of ``stereors run`` as float32 metres, NaN invalid."""
    p = Path(path)
    if p.suffix == ".npy":
        return np.load(p, allow_pickle=False)
    v, scale = decode_png16(p.read_bytes(), DEPTH_KEY)
    return np.where(v > 0, v.astype(np.float32) / np.float32(scale), np.float32(np.nan)).astype(np.float32)


class DepthStep(DisparityStep):
    """Depth Z = f B / d: 16-bit PNG in millimetres (ROS's 16UC1 convention, 0 = invalid or
    beyond 65.535 m) or float32 metres ``.npy`` (NaN invalid)."""

    name = "depth"
    needs_rig = True

    def process(self, frame: Frame) -> FrameResult:
        d, _, _ = self.disparity(frame)
        assert self.rig is not None
        fb = np.float32(self.rig.focal_px * self.rig.baseline)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(np.isfinite(d) & (d > 0), fb / d, np.float32(np.nan)).astype(np.float32)
        if self.params["format"] == "npy":
            name, data = f"depth/{frame.index:06d}.npy", npy_bytes(z)
        else:
            mm = np.where(np.isfinite(z), np.rint(z * 1000.0), 0)
            mm = np.where(mm > 65535, 0, mm).astype(np.uint16)
            name, data = f"depth/{frame.index:06d}.png", encode_png16(mm, {DEPTH_KEY: "1000", "stereors:unit": "metre"})
        ok = np.isfinite(z)
        row = {
            "valid": round(float(ok.mean()), 6),
            "median_depth": round(float(np.median(z[ok])), 4) if ok.any() else "",
        }
        return self.result(frame, row, self.picture(frame, d, {name: data}), {"depth": z, "disparity": d})

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        return {"depth": read_depth(folder / next(p for p in paths if p.startswith("depth/")))}


class CloudStep(DisparityStep):
    """The frame's coloured point cloud (left camera frame, metres) as binary PLY."""

    name = "cloud"
    needs_rig = True
    PARAMS = {**DisparityStep.PARAMS, "max_depth": 10.0}

    def process(self, frame: Frame) -> FrameResult:
        d, left, _ = self.disparity(frame)
        assert self.rig is not None
        pts, colors = point_cloud(d, self.rig, left, max_depth=float(self.params["max_depth"]))
        data = _ply_bytes(pts, colors, f"stereors frame {frame.index}, left camera frame, metres")
        row = {"points": int(len(pts)), "median_depth": round(float(np.median(pts[:, 2])), 4) if len(pts) else ""}
        return self.result(
            frame, row, {f"cloud/{frame.index:06d}.ply": data}, {"points": pts, "colors": colors, "disparity": d}
        )

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        pts, colors = load_ply(folder / paths[0])
        return {"points": pts, "colors": colors}


def finite_or_blank(v: float, digits: int = 4) -> Any:
    return round(float(v), digits) if math.isfinite(v) else ""
