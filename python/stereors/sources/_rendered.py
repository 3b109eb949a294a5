"""A recording rendered on the fly: :mod:`stereors.synthetic`'s living room seen from a robot
moving along a path of poses (demos and tests; exact ground truth on every frame)."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from ..errors import StereoError
from ..rig import StereoRig
from ._frame import Frame, StereoSource

__all__ = ["SyntheticSource", "synthetic"]


def _default_path(n: int) -> list[tuple[float, float, float]]:
    # Back and forth over the first 1.2 m of the room's long axis (clear of every obstacle,
    # however long the path), swaying 10 degrees left and right.
    return [(0.6 - 0.6 * math.cos(k / 4.0), 0.0, math.radians(10.0) * math.sin(k / 3.0)) for k in range(n)]


class SyntheticSource(StereoSource):
    """See :func:`synthetic`."""

    def __init__(
        self,
        path: Sequence[Sequence[float]] | int = 8,
        *,
        width: int = 160,
        height: int = 120,
        seed: int = 0,
        fps: float = 10.0,
        supersample: int = 1,
        noise: float = 0.0,
        camera_height: float = 0.3,
        pitch: float = math.radians(3.0),
    ) -> None:
        super().__init__()
        if isinstance(path, bool):
            raise TypeError("path must be a frame count or a sequence of (x, y, yaw) poses")
        if isinstance(path, int):
            if path < 1:
                raise ValueError(f"path must be at least 1 frame, got {path}")
            poses = _default_path(path)
        else:
            arr = np.asarray(path, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[1] != 3 or len(arr) == 0 or not np.all(np.isfinite(arr)):
                raise ValueError(f"path must be a non-empty (N, 3) sequence of finite x, y, yaw, got shape {arr.shape}")
            poses = [(float(x), float(y), float(t)) for x, y, t in arr]
        if not fps > 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.poses, self.width, self.height, self.seed, self.fps = poses, int(width), int(height), int(seed), float(fps)
        self.supersample, self.noise, self.camera_height, self.pitch = (
            int(supersample),
            float(noise),
            camera_height,
            pitch,
        )
        from ..synthetic import seed000_rig

        self._rig = seed000_rig(self.width, self.height)

    @property
    def name(self) -> str:
        return f"synthetic_{len(self.poses)}"

    @property
    def rig(self) -> StereoRig:
        return self._rig

    @property
    def mounting(self) -> tuple[float, float]:
        """(camera height, metres; downward pitch, radians) the frames are rendered with."""
        return (float(self.camera_height), float(self.pitch))

    def __len__(self) -> int:
        return len(self.poses)

    def describe(self) -> dict[str, Any]:
        return {"kind": "synthetic", "poses": self.poses, "size": [self.width, self.height], "seed": self.seed}

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        from ..synthetic import Scene, StereoCamera, render_stereo
        from ..synthetic.ready_made import _room_objects, _Textures

        scene = Scene(tuple(_room_objects(_Textures(self.seed, 0.04))))
        end = len(self.poses) if stop is None else min(stop, len(self.poses))
        for i in range(start, end):
            if wanted is not None and i not in wanted:
                continue
            x, y, yaw = self.poses[i]
            cam = StereoCamera(self._rig, x=x, y=y, camera_height=self.camera_height, pitch=self.pitch, yaw=yaw)
            try:
                r = render_stereo(scene, cam, supersample=self.supersample, noise=self.noise, seed=self.seed + i)
            except ValueError as exc:
                raise StereoError(f"synthetic frame {i} at pose {self.poses[i]}: {exc}") from None
            yield i, Frame(i, i / self.fps, r.left, r.right, (x, y, yaw))


def synthetic(
    path: Sequence[Sequence[float]] | int = 8,
    *,
    width: int = 160,
    height: int = 120,
    seed: int = 0,
    fps: float = 10.0,
    supersample: int = 1,
    noise: float = 0.0,
) -> SyntheticSource:
    """Rendered stereo frames of :func:`stereors.synthetic.room_with_obstacles`' room, seen by
    a robot (camera 30 cm above the floor, tilted down 3 degrees) at each pose of ``path``.

    Parameters
    ----------
    path : int or sequence of (x, y, yaw)
        Robot poses in the room, metres and radians; an int renders that many frames along
        a default path (back and forth over 1.2 m from the origin, swaying gently).
    width, height : int
        Image size, pixels (the rig is :func:`stereors.synthetic.seed000_rig` of that size,
        available as ``.rig``).
    seed, fps, supersample, noise
        Texture / noise seed, frame rate for the timestamps (frames per second), rays per
        pixel side, sensor noise (grey levels).

    Examples
    --------
    >>> src = synthetic(2, width=64, height=48)
    >>> [(f.index, f.left.shape, round(f.pose[0], 3)) for f in src]
    [(0, (48, 64), 0.0), (1, (48, 64), 0.019)]
    """
    return SyntheticSource(path, width=width, height=height, seed=seed, fps=fps, supersample=supersample, noise=noise)
