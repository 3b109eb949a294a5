"""Stereo pairs from video files through cv2.VideoCapture: two streams (one per camera), or
one stream holding both images side by side (or one above the other), as USB stereo
cameras record."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..errors import StereoError
from ._frame import Frame, StereoSource

__all__ = ["SideBySideSource", "VideoSource", "side_by_side", "split_pair", "video"]

LAYOUTS = ("side-by-side", "top-bottom")


def split_pair(image: np.ndarray, layout: str = "side-by-side") -> tuple[np.ndarray, np.ndarray]:
    """The (left, right) halves of one image holding both views: split at half width (left
    view on the left) or, with ``layout="top-bottom"``, at half height (left view on top).

    Raises ``StereoError`` for an odd width (height) that does not split in two.
    """
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
    if not isinstance(image, np.ndarray):
        raise TypeError(f"image must be a numpy.ndarray, got {type(image).__name__}")
    if image.ndim not in (2, 3):
        raise TypeError(f"image must be (H, W) or (H, W, C), got {image.ndim}-D shape {image.shape}")
    axis = 1 if layout == "side-by-side" else 0
    n = image.shape[axis]
    if n % 2:
        what = "width" if axis else "height"
        raise StereoError(f"a {layout} image must have an even {what} to split in two, got {n} px")
    half = n // 2
    if axis:
        return np.ascontiguousarray(image[:, :half]), np.ascontiguousarray(image[:, half:])
    return np.ascontiguousarray(image[:half]), np.ascontiguousarray(image[half:])


def open_capture(path: Any, what: str) -> cv2.VideoCapture:
    """An opened cv2.VideoCapture of a file, or ``StereoError`` naming it."""
    if isinstance(path, (str, os.PathLike)) and not Path(path).is_file():
        raise StereoError(f"{what} {path} does not exist")
    cap = cv2.VideoCapture(os.fspath(path) if isinstance(path, os.PathLike) else path)
    if not cap.isOpened():
        raise StereoError(f"cannot open {what} {path}: not a video cv2 can read")
    return cap


def frame_count(path: Any) -> int:
    cap = open_capture(path, "video")
    try:
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    finally:
        cap.release()
    return max(n, 0)


def _stamp(cap: cv2.VideoCapture, index: int, fps: float) -> float:
    ms = cap.get(cv2.CAP_PROP_POS_MSEC)
    return ms / 1000.0 if ms > 0 or index == 0 else index / fps


class VideoSource(StereoSource):
    """See :func:`video`."""

    def __init__(self, left_path: str | os.PathLike[str], right_path: str | os.PathLike[str]) -> None:
        super().__init__()
        self.left_path, self.right_path = os.fspath(left_path), os.fspath(right_path)
        counts = [frame_count(p) for p in (self.left_path, self.right_path)]
        if counts[0] != counts[1]:
            self.notes.append(
                f"left video has {counts[0]} frames, right video {counts[1]}: the last "
                f"{abs(counts[0] - counts[1])} of the longer one are not used"
            )
        self._count = min(counts)
        if self._count == 0:
            raise StereoError(f"videos {self.left_path} and {self.right_path}: no frames")

    @property
    def name(self) -> str:
        return Path(self.left_path).stem

    def __len__(self) -> int:
        return self._count

    def describe(self) -> dict[str, Any]:
        return {"kind": "video", "left": self.left_path, "right": self.right_path, "frames": len(self)}

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        caps = [open_capture(self.left_path, "left video"), open_capture(self.right_path, "right video")]
        try:
            fps = caps[0].get(cv2.CAP_PROP_FPS) or 30.0
            end = self._count if stop is None else min(stop, self._count)
            for i in range(end):
                if not all(c.grab() for c in caps):
                    self.notes.append(f"the videos ended after {i} frames")
                    return
                if i < start or (wanted is not None and i not in wanted):
                    yield i, None
                    continue
                ts = _stamp(caps[0], i, fps)
                images = [c.retrieve()[1] for c in caps]
                if any(img is None for img in images):
                    raise StereoError(f"frame {i} of {self.left_path} / {self.right_path} could not be decoded")
                yield i, Frame(i, ts, images[0], images[1])
        finally:
            for c in caps:
                c.release()


class SideBySideSource(StereoSource):
    """See :func:`side_by_side`."""

    def __init__(self, path: str | os.PathLike[str], layout: str = "side-by-side") -> None:
        super().__init__()
        if layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
        self.path, self.layout = os.fspath(path), layout
        self._count = frame_count(self.path)
        if self._count == 0:
            raise StereoError(f"video {self.path}: no frames")

    @property
    def name(self) -> str:
        return Path(self.path).stem

    def __len__(self) -> int:
        return self._count

    def describe(self) -> dict[str, Any]:
        return {"kind": "side_by_side", "path": self.path, "layout": self.layout, "frames": len(self)}

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        cap = open_capture(self.path, "video")
        try:
            fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
            end = self._count if stop is None else min(stop, self._count)
            for i in range(end):
                if not cap.grab():
                    self.notes.append(f"{self.path} ended after {i} frames")
                    return
                if i < start or (wanted is not None and i not in wanted):
                    yield i, None
                    continue
                ts = _stamp(cap, i, fps)
                ok, img = cap.retrieve()
                if not ok or img is None:
                    raise StereoError(f"frame {i} of {self.path} could not be decoded")
                left, right = split_pair(img, self.layout)
                yield i, Frame(i, ts, left, right)
        finally:
            cap.release()


def video(left_path: str | os.PathLike[str], right_path: str | os.PathLike[str]) -> VideoSource:
    """Stereo pairs from two video files, frame i of one with frame i of the other.

    Timestamps are the left stream's positions, seconds. When the streams differ in length
    the extra frames are left out and :attr:`~StereoSource.notes` says so. Raises
    ``StereoError`` naming a file that is missing or not a video cv2 reads.
    """
    return VideoSource(left_path, right_path)


def side_by_side(path: str | os.PathLike[str], *, layout: str = "side-by-side") -> SideBySideSource:
    """Stereo pairs from one video holding both views in each image: split at half width
    (``layout="side-by-side"``, the left view on the left, as USB stereo cameras deliver) or
    at half height (``"top-bottom"``, the left view on top)."""
    return SideBySideSource(path, layout)
