"""Live stereo from USB cameras: two devices, or one that delivers both views side by side."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import cv2

from ..errors import StereoError
from ._frame import Frame, StereoSource
from ._video import LAYOUTS, split_pair

__all__ = ["CameraSource", "camera"]


class CameraSource(StereoSource):
    """See :func:`camera`."""

    def __init__(
        self,
        left: Any,
        right: Any = None,
        *,
        side_by_side: bool = False,
        layout: str = "side-by-side",
        max_frames: int | None = None,
    ) -> None:
        super().__init__()
        if side_by_side == (right is not None):
            raise ValueError("give camera(left_index, right_index), or camera(index, side_by_side=True)")
        if layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
        if max_frames is not None and (
            isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 1
        ):
            raise ValueError(f"max_frames must be None or an int >= 1, got {max_frames!r}")
        self.devices = [left] if right is None else [left, right]
        self.layout, self.max_frames = layout, max_frames

    @property
    def name(self) -> str:
        return "camera_" + "_".join(str(d) for d in self.devices)

    def __len__(self) -> int:
        if self.max_frames is None:
            raise TypeError("a live camera without max_frames has no length")
        return self.max_frames

    def describe(self) -> dict[str, Any]:
        return {"kind": "camera", "devices": [str(d) for d in self.devices], "layout": self.layout}

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        caps = []
        try:
            for d in self.devices:
                cap = cv2.VideoCapture(d)
                caps.append(cap)
                if not cap.isOpened():
                    raise StereoError(f"cannot open camera {d!r}: no such device, or it is busy")
            i = 0
            while self.max_frames is None or i < self.max_frames:
                # Grab from every device first, decode afterwards: the grabs are what the
                # driver timestamps, so the two exposures are as close as it allows.
                grabbed = [c.grab() for c in caps]
                stamp = time.time_ns()
                if not all(grabbed):
                    self.notes.append(f"camera {self.devices} stopped delivering frames after {i}")
                    return
                images = [c.retrieve()[1] for c in caps]
                if any(img is None for img in images):
                    raise StereoError(f"camera {self.devices}: frame {i} could not be decoded")
                left, right = images if len(images) == 2 else split_pair(images[0], self.layout)
                yield i, Frame(i, stamp / 1e9, left, right, stamp_ns=stamp)
                i += 1
        finally:
            for c in caps:
                c.release()


def camera(
    left_index: Any,
    right_index: Any = None,
    *,
    side_by_side: bool = False,
    layout: str = "side-by-side",
    max_frames: int | None = None,
) -> CameraSource:
    """Live stereo pairs: ``camera(0, 1)`` for two USB cameras, ``camera(0, side_by_side=True)``
    for one that delivers both views in one image (split as :func:`side_by_side` does).

    Both devices grab before either frame is decoded, so the two images are as close in time
    as the driver allows; each frame's timestamp is the wall clock just after the grabs
    (nanoseconds in ``stamp_ns``). ``max_frames`` stops after that many pairs (default: until
    the camera stops). A device that cannot be opened raises ``StereoError`` when iterated.
    """
    return CameraSource(left_index, right_index, side_by_side=side_by_side, layout=layout, max_frames=max_frames)
