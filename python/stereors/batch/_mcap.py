"""A run's results as an MCAP recording with standard ROS 2 messages (``ros2msg`` schemas,
CDR-encoded, the ``ros2`` profile), which Foxglove opens and ``ros2 bag play`` plays:

* ``/stereors/disparity`` and ``/stereors/depth``: sensor_msgs/Image, 32FC1 (pixels; metres,
  NaN invalid), stamped with the input frame's timestamp;
* ``/stereors/points``: sensor_msgs/PointCloud2 with float32 x y z and the packed ``rgb``
  float of PCL's convention;
* ``/stereors/grid``: nav_msgs/OccupancyGrid of each frame, and ``/stereors/map`` the
  accumulated map at the last frame's time.

Message schemas and serialisation come from ``rosbags``' ROS 2 type store, the container
from the ``mcap`` package; the file is written beside its target and renamed at the end.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..maps.occupancy import OccupancyGrid
from ._result import FrameResult

__all__ = ["McapResults"]


class McapResults:
    """Write :class:`FrameResult` objects (in frame order) to ``path``; use as a context
    manager, or call :meth:`close` (the file appears only then, whole)."""

    def __init__(self, path: str | os.PathLike[str], *, camera_frame: str = "camera", map_frame: str = "map") -> None:
        from mcap.writer import Writer
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, self._tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        self._fh = os.fdopen(fd, "wb")
        self._writer = Writer(self._fh)
        self._writer.start(profile="ros2", library="stereors")
        self._ts = get_typestore(Stores.ROS2_HUMBLE)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._seq: dict[str, int] = {}
        self.camera_frame, self.map_frame = camera_frame, map_frame
        self.messages = 0

    def _channel(self, topic: str, msgtype: str) -> int:
        if topic not in self._channels:
            if msgtype not in self._schemas:
                msgdef, _ = self._ts.generate_msgdef(msgtype, ros_version=2)
                self._schemas[msgtype] = self._writer.register_schema(
                    name=msgtype, encoding="ros2msg", data=msgdef.encode()
                )
            cid = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=self._schemas[msgtype])
            self._channels[topic] = (cid, msgtype)
        return self._channels[topic][0]

    def _write(self, topic: str, msgtype: str, msg: Any, stamp_ns: int) -> None:
        cid = self._channel(topic, msgtype)
        seq = self._seq.get(topic, 0)
        self._seq[topic] = seq + 1
        data = bytes(self._ts.serialize_cdr(msg, msgtype))
        self._writer.add_message(channel_id=cid, log_time=stamp_ns, publish_time=stamp_ns, data=data, sequence=seq)
        self.messages += 1

    def _header(self, stamp_ns: int, frame: str) -> Any:
        t = self._ts.types
        return t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame
        )

    def _image(self, array: np.ndarray, stamp_ns: int) -> Any:
        a = np.ascontiguousarray(array, dtype=np.float32)
        h, w = a.shape
        return self._ts.types["sensor_msgs/msg/Image"](
            header=self._header(stamp_ns, self.camera_frame),
            height=h,
            width=w,
            encoding="32FC1",
            is_bigendian=0,
            step=4 * w,
            data=a.view(np.uint8).reshape(-1),
        )

    def _cloud(self, points: np.ndarray, colors: np.ndarray | None, stamp_ns: int, frame: str) -> Any:
        t = self._ts.types
        field = t["sensor_msgs/msg/PointField"]
        f32 = 7  # sensor_msgs/PointField FLOAT32
        fields = [field(name=n, offset=4 * k, datatype=f32, count=1) for k, n in enumerate("xyz")]
        n = len(points)
        if colors is not None:
            fields.append(field(name="rgb", offset=12, datatype=f32, count=1))
            rec = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
            c = colors.astype(np.uint32)
            rec["rgb"] = (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]
        else:
            rec = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")])
        for k, name in enumerate("xyz"):
            rec[name] = points[:, k]
        step = rec.dtype.itemsize
        return t["sensor_msgs/msg/PointCloud2"](
            header=self._header(stamp_ns, frame),
            height=1,
            width=n,
            fields=fields,
            is_bigendian=False,
            point_step=step,
            row_step=step * n,
            data=rec.view(np.uint8).reshape(-1),
            is_dense=True,
        )

    def _grid(self, grid: OccupancyGrid, stamp_ns: int) -> Any:
        t = self._ts.types
        stamp = t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        half = grid.yaw / 2
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=grid.origin[0], y=grid.origin[1], z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)),
        )
        rows, cols = grid.shape
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=stamp, resolution=grid.resolution, width=cols, height=rows, origin=pose
        )
        return t["nav_msgs/msg/OccupancyGrid"](
            header=self._header(stamp_ns, self.map_frame), info=info, data=np.ascontiguousarray(grid.data).reshape(-1)
        )

    def write(self, result: FrameResult, *, points_frame: str | None = None) -> None:
        """The arrays of one frame's result, stamped with the frame's timestamp."""
        d, ns = result.data, result.stamp_ns
        if "disparity" in d:
            self._write("/stereors/disparity", "sensor_msgs/msg/Image", self._image(d["disparity"], ns), ns)
        if "depth" in d:
            self._write("/stereors/depth", "sensor_msgs/msg/Image", self._image(d["depth"], ns), ns)
        if "points" in d:
            frame = points_frame or self.camera_frame
            self._write(
                "/stereors/points",
                "sensor_msgs/msg/PointCloud2",
                self._cloud(d["points"], d.get("colors"), ns, frame),
                ns,
            )
        if "grid" in d:
            self._write("/stereors/grid", "nav_msgs/msg/OccupancyGrid", self._grid(d["grid"], ns), ns)

    def write_map(self, grid: OccupancyGrid, stamp_ns: int) -> None:
        """The accumulated map (``/stereors/map``)."""
        self._write("/stereors/map", "nav_msgs/msg/OccupancyGrid", self._grid(grid, stamp_ns), stamp_ns)

    def close(self) -> Path:
        """Finish the file and move it into place."""
        if self._fh.closed:
            return self.path
        self._writer.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the unfinished file."""
        if not self._fh.closed:
            self._fh.close()
        Path(self._tmp).unlink(missing_ok=True)

    def __enter__(self) -> McapResults:
        return self

    def __exit__(self, kind: Any, *_: Any) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()
