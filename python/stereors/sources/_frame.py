"""The one shape of stereo input: a :class:`Frame`, and :class:`StereoSource`, the iterable
every source kind implements.

A source is a small picklable description (paths, topics, options) that opens its files only
when iterated, so a process pool or a Dask worker can be handed the source itself and read
its own slice of frames (:meth:`StereoSource.frames` with ``start`` / ``stop``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import StereoError

__all__ = ["Frame", "StereoSource"]


@dataclass(frozen=True, eq=False)
class Frame:
    """One stereo pair of a recording.

    Attributes
    ----------
    index : int
        Position in the source, from 0 (frames a source skips keep no index).
    timestamp : float
        Seconds: the left image's header stamp for a bag, the stream position for a video,
        ``index / fps`` for a folder.
    left, right : numpy.ndarray
        uint8 images as stored: gray (H, W) or BGR (H, W, 3), both of one size.
    pose : tuple of float, optional
        (x, y, yaw) of the robot in a fixed map frame, metres and radians, when the source
        knows it (synthetic paths, pose files).
    stamp_ns : int, optional
        The exact timestamp in nanoseconds when the source has one (bags, cameras);
        :attr:`nanoseconds` falls back to the rounded ``timestamp``.
    """

    index: int
    timestamp: float
    left: np.ndarray
    right: np.ndarray
    pose: tuple[float, float, float] | None = None
    stamp_ns: int | None = None

    @property
    def nanoseconds(self) -> int:
        """The timestamp in integer nanoseconds."""
        return self.stamp_ns if self.stamp_ns is not None else int(round(self.timestamp * 1e9))

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return (int(self.left.shape[1]), int(self.left.shape[0]))


class StereoSource:
    """Base of every source kind: iterate it for :class:`Frame` objects in order.

    Subclasses implement :meth:`_read` (yield ``(index, frame_or_None)`` in order, ``None``
    for a frame not wanted, which they may skip decoding) and may set :attr:`rig` (the
    rectified rig the recording carries, e.g. from ``CameraInfo``) and :meth:`__len__`.
    :attr:`notes` collects what the source skipped or guessed (a dropped bag message, a
    video whose streams differ in length); :func:`stereors.run` prints them.
    """

    def __init__(self) -> None:
        self.notes: list[str] = []

    @property
    def name(self) -> str:
        """A short name for the recording (output subfolders, summaries)."""
        return type(self).__name__

    @property
    def rig(self) -> Any:
        """The :class:`stereors.StereoRig` the recording carries, or None."""
        return None

    @property
    def mounting(self) -> tuple[float, float] | None:
        """How the camera is mounted, when the source knows it: (height of the left optical
        centre above the floor, metres; downward pitch, radians), or None."""
        return None

    def __len__(self) -> int:
        raise TypeError(f"{self.name} has no known length (a live camera)")

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """What identifies the source in a run's ``run.json`` (kind and arguments)."""
        return {"kind": type(self).__name__}

    def frames(self, start: int = 0, stop: int | None = None, wanted: Any = None) -> Iterator[Frame]:
        """The frames with ``start <= index < stop`` (and in ``wanted``, a container of
        indices, when given), checked: left and right of one size, every frame of the first
        frame's size, uint8.

        Raises ``StereoError`` naming the frame for a pair of unequal sizes or a size that
        changes within the source.
        """
        if isinstance(start, bool) or not isinstance(start, int) or start < 0:
            raise ValueError(f"start must be an int >= 0, got {start!r}")
        if stop is not None and (isinstance(stop, bool) or not isinstance(stop, int) or stop < start):
            raise ValueError(f"stop must be None or an int >= start = {start}, got {stop!r}")
        first: tuple[int, ...] | None = None
        for index, frame in self._read(start, stop, wanted):
            if stop is not None and index >= stop:
                return
            if frame is None or index < start or (wanted is not None and index not in wanted):
                continue
            _check(frame, self.name)
            if first is None:
                first = frame.left.shape[:2]
            elif frame.left.shape[:2] != first:
                raise StereoError(
                    f"{self.name}: frame {frame.index} is {frame.size[0]}x{frame.size[1]} but the source's first frame "
                    f"was {first[1]}x{first[0]}: every frame of a source must have one size"
                )
            yield frame

    def __iter__(self) -> Iterator[Frame]:
        return self.frames()


def _check(frame: Frame, name: str) -> None:
    for side in ("left", "right"):
        img = getattr(frame, side)
        if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim not in (2, 3):
            raise StereoError(f"{name}: frame {frame.index} {side} image must be uint8 (H, W) or (H, W, 3)")
    if frame.left.shape[:2] != frame.right.shape[:2]:
        lh, lw = frame.left.shape[:2]
        rh, rw = frame.right.shape[:2]
        raise StereoError(
            f"{name}: frame {frame.index} left is {lw}x{lh} but right is {rw}x{rh}: a pair must have one size"
        )
    if not math.isfinite(frame.timestamp):
        raise StereoError(f"{name}: frame {frame.index} has a non-finite timestamp {frame.timestamp}")
