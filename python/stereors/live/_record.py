"""A live run recorded to MCAP: the rectified input pairs with their CameraInfo (so
:func:`stereors.sources.bag` replays the recording as a source, rig included) and the results
as ``stereors run --mcap`` writes them (:class:`stereors.batch.McapResults`: disparity and
depth images, the map, terrain points), and the measurements: the GED grid as an image of
metres and, like the objects and the gap, as JSON text (std_msgs/String: the ROS 2 profile
has no standard message for them)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..batch import McapResults
from ..rig import StereoRig
from ._measurement_json import gap_json, ged_json, measurement_text, objects_json
from ._result import LiveResult

__all__ = ["LEFT_TOPIC", "RIGHT_TOPIC", "LiveRecording"]

LEFT_TOPIC, RIGHT_TOPIC = "/stereo/left/image_rect", "/stereo/right/image_rect"


class LiveRecording(McapResults):
    """Write :class:`LiveResult` objects to ``path`` (the file appears whole at :meth:`close`).

    Topics: ``/stereo/left/image_rect`` and ``/stereo/right/image_rect`` (sensor_msgs/Image,
    mono8 or bgr8) with ``/stereo/{left,right}/camera_info`` (the rectified rig's P
    matrices); ``/stereors/disparity``, ``/stereors/depth`` (32FC1), ``/stereors/map``
    (nav_msgs/OccupancyGrid) and ``/stereors/points`` (the terrain cloud, map frame);
    ``/stereors/ged/min_depth`` (32FC1, rows x cols, metres) and std_msgs/String JSON
    (:mod:`stereors.live._measurement_json`) on ``/stereors/ged``, ``/stereors/objects`` and
    ``/stereors/gap``.
    """

    def __init__(self, path: str | os.PathLike[str], rig: StereoRig, **options: Any) -> None:
        super().__init__(path, **options)
        self.rig = rig
        self.frames = 0

    def _gray_or_bgr(self, image: np.ndarray, stamp_ns: int) -> Any:
        a = np.ascontiguousarray(image, dtype=np.uint8)
        h, w = a.shape[:2]
        channels = 1 if a.ndim == 2 else a.shape[2]
        return self._ts.types["sensor_msgs/msg/Image"](
            header=self._header(stamp_ns, self.camera_frame),
            height=h,
            width=w,
            encoding="mono8" if channels == 1 else "bgr8",
            is_bigendian=0,
            step=channels * w,
            data=a.reshape(-1),
        )

    def _camera_info(self, stamp_ns: int, right: bool) -> Any:
        t, r = self._ts.types, self.rig
        f = float(r.focal_px)
        k = np.array([f, 0.0, r.cx, 0.0, f, r.cy, 0.0, 0.0, 1.0])
        # The rectified pair's projections; the right one carries -f B (ROS's convention).
        p = np.array([f, 0.0, r.cx, -f * r.baseline if right else 0.0, 0.0, f, r.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
        roi = t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        return t["sensor_msgs/msg/CameraInfo"](
            header=self._header(stamp_ns, self.camera_frame),
            height=r.height,
            width=r.width,
            distortion_model="plumb_bob",
            d=np.zeros(5),
            k=k,
            r=np.eye(3).reshape(-1),
            p=p,
            binning_x=0,
            binning_y=0,
            roi=roi,
        )

    def _text(self, topic: str, text: str, stamp_ns: int) -> None:
        self._write(topic, "std_msgs/msg/String", self._ts.types["std_msgs/msg/String"](data=text), stamp_ns)

    def write_live(self, result: LiveResult) -> None:
        """One result: its input pair, CameraInfo and maps, stamped with the frame's time."""
        ns = result.stamp_ns
        for topic, image, right in ((LEFT_TOPIC, result.left, False), (RIGHT_TOPIC, result.right, True)):
            self._write(topic, "sensor_msgs/msg/Image", self._gray_or_bgr(image, ns), ns)
            info = topic.rsplit("/", 1)[0] + "/camera_info"
            self._write(info, "sensor_msgs/msg/CameraInfo", self._camera_info(ns, right), ns)
        self._write("/stereors/disparity", "sensor_msgs/msg/Image", self._image(result.disparity, ns), ns)
        if result.depth is not None:
            self._write("/stereors/depth", "sensor_msgs/msg/Image", self._image(result.depth, ns), ns)
        if result.occupancy is not None:
            self.write_map(result.occupancy, ns)
        if result.ged is not None:
            cells = np.asarray(result.ged.min_depth, np.float32)
            self._write("/stereors/ged/min_depth", "sensor_msgs/msg/Image", self._image(cells, ns), ns)
            self._text("/stereors/ged", measurement_text(ged_json(result.ged)), ns)
        if result.objects is not None:
            self._text("/stereors/objects", measurement_text(objects_json(result.objects)), ns)
        if result.gap is not None:
            self._text("/stereors/gap", measurement_text(gap_json(result.gap)), ns)
        if result.terrain is not None:
            pts, colors = result.terrain
            self._write(
                "/stereors/points", "sensor_msgs/msg/PointCloud2", self._cloud(pts, colors, ns, self.map_frame), ns
            )
        self.frames += 1

    __call__ = write_live  # a Pipeline subscriber
