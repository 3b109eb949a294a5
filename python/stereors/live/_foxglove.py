"""The live stream offered to Foxglove through ``foxglove-sdk``'s WebSocket server, with
Foxglove's standard message schemas: the left image (CompressedImage, JPEG), disparity and
depth (RawImage, 32FC1), the coloured point cloud of the frame (PointCloud, camera frame),
the occupancy map (Grid, map frame), the GED grid (RawImage, 32FC1, metres per cell), the
objects as boxes with their distance (SceneUpdate, camera frame); the GED cells, the objects
and the gap also as JSON (no standard schema holds a gap measurement). Bound to 127.0.0.1
unless another host is given.

The SDK serialises and sends in its own (Rust) threads; messages are only built for
channels a client subscribes to (``Channel.has_sinks``), so an idle server costs nothing.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from ..cloud import point_cloud
from ..errors import CannotListenError
from ..rig import StereoRig
from ._measurement_json import gap_json, ged_json, objects_json
from ._result import LiveResult

__all__ = ["FoxgloveBridge"]

TOPICS = {
    "left": "/stereors/left/compressed",
    "disparity": "/stereors/disparity",
    "depth": "/stereors/depth",
    "points": "/stereors/points",
    "map": "/stereors/map",
    "ged": "/stereors/ged/min_depth",
    "ged_json": "/stereors/ged",
    "objects": "/stereors/objects/scene",
    "objects_json": "/stereors/objects",
    "gap_json": "/stereors/gap",
}


def _sdk() -> Any:
    try:
        import foxglove
    except ImportError:
        raise ImportError(
            "the Foxglove stream needs the foxglove-sdk package: pip install 'stereors[foxglove]'"
        ) from None
    return foxglove


class FoxgloveBridge:
    """A Foxglove WebSocket server publishing each :class:`LiveResult` (use as a Pipeline
    subscriber: ``pipeline.subscribe(bridge)``; :meth:`close` stops the server).

    Parameters
    ----------
    rig : StereoRig
        The rectified rig (the point cloud's projection).
    host : str
        Address to listen on; ``127.0.0.1`` (this machine only) unless you mean otherwise.
    port : int
        TCP port (0: any free one; :attr:`port` says which).
    max_depth : float
        Farthest point of the published cloud, metres.
    jpeg_quality : int
        JPEG quality of the left image, 1..100.
    """

    def __init__(
        self,
        rig: StereoRig,
        *,
        host: str = "127.0.0.1",
        port: int = 8765,
        max_depth: float = 5.0,
        jpeg_quality: int = 80,
        camera_frame: str = "camera",
        map_frame: str = "map",
    ) -> None:
        if not isinstance(host, str) or not host:
            raise TypeError(f"host must be a non-empty str, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"port must be an int from 0 to 65535, got {port!r}")
        if isinstance(jpeg_quality, bool) or not isinstance(jpeg_quality, int) or not 1 <= jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be an int from 1 to 100, got {jpeg_quality!r}")
        fg = _sdk()
        from foxglove import channels

        self.rig, self.max_depth, self.quality = rig, float(max_depth), jpeg_quality
        self.camera_frame, self.map_frame = camera_frame, map_frame
        self.context = fg.Context()
        self.channels: dict[str, Any] = {
            "left": channels.CompressedImageChannel(TOPICS["left"], context=self.context),
            "disparity": channels.RawImageChannel(TOPICS["disparity"], context=self.context),
            "depth": channels.RawImageChannel(TOPICS["depth"], context=self.context),
            "points": channels.PointCloudChannel(TOPICS["points"], context=self.context),
            "map": channels.GridChannel(TOPICS["map"], context=self.context),
            "ged": channels.RawImageChannel(TOPICS["ged"], context=self.context),
            "objects": channels.SceneUpdateChannel(TOPICS["objects"], context=self.context),
        }
        for name, title in (("ged_json", "GED cells"), ("objects_json", "objects"), ("gap_json", "gap")):
            schema = {"title": f"stereors {title}", "type": "object"}
            self.channels[name] = fg.Channel(TOPICS[name], schema=schema, context=self.context)
        try:
            self.server = fg.start_server(name="stereors live", host=host, port=port, context=self.context)
        except RuntimeError as exc:
            raise CannotListenError(f"the Foxglove server cannot listen on {host}:{port}: {exc}") from None
        self.messages = 0

    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return int(self.server.port)

    def _log(self, name: str, build: Any, stamp_ns: int) -> None:
        ch = self.channels[name]
        if ch.has_sinks():
            ch.log(build(), log_time=stamp_ns)
            self.messages += 1

    def publish(self, result: LiveResult) -> None:
        """Log ``result`` on every channel a client listens to."""
        from foxglove import messages as m

        ns = result.stamp_ns
        stamp = m.Timestamp(ns // 10**9, ns % 10**9)
        self._log("left", lambda: self._jpeg(m, result.left, stamp), ns)
        self._log("disparity", lambda: self._float_image(m, result.disparity, stamp), ns)
        if result.depth is not None:
            depth = result.depth
            self._log("depth", lambda: self._float_image(m, depth, stamp), ns)
        self._log("points", lambda: self._cloud(m, result, stamp), ns)
        if result.occupancy is not None:
            grid = result.occupancy
            self._log("map", lambda: self._grid(m, grid, stamp), ns)
        if result.ged is not None:
            ged = result.ged
            self._log("ged", lambda: self._float_image(m, np.asarray(ged.min_depth, np.float32), stamp), ns)
            self._log("ged_json", lambda: ged_json(ged), ns)
        if result.objects is not None:
            objects = result.objects
            self._log("objects", lambda: self._boxes(m, objects, stamp), ns)
            self._log("objects_json", lambda: objects_json(objects), ns)
        if result.gap is not None:
            gap = result.gap
            self._log("gap_json", lambda: gap_json(gap), ns)

    __call__ = publish  # a Pipeline subscriber

    def _jpeg(self, m: Any, image: np.ndarray, stamp: Any) -> Any:
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.quality])
        if not ok:
            raise ValueError(f"could not encode an image of shape {image.shape} as JPEG")
        return m.CompressedImage(timestamp=stamp, frame_id=self.camera_frame, data=buf.tobytes(), format="jpeg")

    def _float_image(self, m: Any, a: np.ndarray, stamp: Any) -> Any:
        a = np.ascontiguousarray(a, dtype="<f4")
        h, w = a.shape
        return m.RawImage(
            timestamp=stamp,
            frame_id=self.camera_frame,
            width=w,
            height=h,
            encoding="32FC1",
            step=4 * w,
            data=a.tobytes(),
        )

    def _cloud(self, m: Any, result: LiveResult, stamp: Any) -> Any:
        pts, colors = point_cloud(result.disparity, self.rig, result.left, max_depth=self.max_depth)
        rec = np.empty(len(pts), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "<u4")])
        rec["x"], rec["y"], rec["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
        c = np.asarray(colors, np.uint32).reshape(len(pts), -1)
        if c.shape[1] == 3:
            # Foxglove's packed "rgba" field: red in the lowest byte of the little-endian word.
            rec["rgba"] = c[:, 0] | (c[:, 1] << 8) | (c[:, 2] << 16) | np.uint32(255 << 24)
        else:
            rec["rgba"] = c[:, 0] * np.uint32(0x010101) | np.uint32(255 << 24)
        f32, u32 = m.PackedElementFieldNumericType.Float32, m.PackedElementFieldNumericType.Uint32
        fields = [m.PackedElementField(name=n, offset=4 * k, type=f32) for k, n in enumerate("xyz")]
        fields.append(m.PackedElementField(name="rgba", offset=12, type=u32))
        return m.PointCloud(
            timestamp=stamp, frame_id=self.camera_frame, point_stride=16, fields=fields, data=rec.tobytes()
        )

    def _boxes(self, m: Any, objects: Any, stamp: Any) -> Any:
        """One entity per object: a box of its width and height at its centroid (camera
        optical frame: x right, y down, z forward, metres) and its distance as text."""
        r, entities = self.rig, []
        for k, o in enumerate(objects):
            z = float(o.distance)
            if not math.isfinite(z):
                continue
            u, v = o.centroid_left
            centre = m.Vector3(x=(u - r.cx) * z / r.focal_px, y=(v - r.cy) * z / r.focal_px, z=z)
            pose = m.Pose(position=centre, orientation=m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))
            size = m.Vector3(x=float(o.width), y=float(o.height), z=max(0.02, float(o.width)))
            entities.append(
                m.SceneEntity(
                    timestamp=stamp,
                    frame_id=self.camera_frame,
                    id=f"object{k}",
                    cubes=[m.CubePrimitive(pose=pose, size=size, color=m.Color(r=1.0, g=0.5, b=0.0, a=0.6))],
                    texts=[
                        m.TextPrimitive(
                            pose=pose,
                            billboard=True,
                            font_size=14.0,
                            scale_invariant=True,
                            color=m.Color(r=1.0, g=1.0, b=1.0, a=1.0),
                            text=f"{z:.2f} m",
                        )
                    ],
                )
            )
        # Entities of the previous frame's objects go (their ids are reused for this one's).
        return m.SceneUpdate(deletions=[m.SceneEntityDeletion(timestamp=stamp, type=m.SceneEntityDeletionType.All)],
                             entities=entities)  # fmt: skip

    def _grid(self, m: Any, grid: Any, stamp: Any) -> Any:
        rows, cols = grid.shape
        half = grid.yaw / 2
        pose = m.Pose(
            position=m.Vector3(x=float(grid.origin[0]), y=float(grid.origin[1]), z=0.0),
            orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)),
        )
        field = m.PackedElementField(name="occupancy", offset=0, type=m.PackedElementFieldNumericType.Int8)
        return m.Grid(
            timestamp=stamp,
            frame_id=self.map_frame,
            pose=pose,
            column_count=cols,
            cell_size=m.Vector2(x=grid.resolution, y=grid.resolution),
            row_stride=cols,
            cell_stride=1,
            fields=[field],
            data=np.ascontiguousarray(grid.data, dtype=np.int8).tobytes(),
        )

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()
