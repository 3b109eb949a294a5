"""Small recordings made from the real stereo pairs for the source and run tests: image
folders, videos (cv2.VideoWriter) and ROS 1 / ROS 2 bags (``rosbags``' writers), each frame a
different crop of one real pair so that frames differ and stay rectified."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

FRAME_W, FRAME_H = 96, 64
RIG_FIELDS = dict(focal_px=400.0, baseline=0.1, cx=(FRAME_W - 1) / 2, cy=(FRAME_H - 1) / 2)


def real_pairs(
    data: Path,
    n: int,
    *,
    name: str = "middlebury_v2_eval_tsukuba",
    size: tuple[int, int] = (FRAME_W, FRAME_H),
    step: int = 12,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` BGR crops of size (w, h) from one real pair, each ``step`` pixels further along."""
    left = cv2.imread(str(data / name / "imL.png"), cv2.IMREAD_COLOR)
    right = cv2.imread(str(data / name / "imR.png"), cv2.IMREAD_COLOR)
    w, h = size
    out = []
    for k in range(n):
        y, x = 40 + (k * step) % 120, 60 + (k * step) % 200
        out.append(
            (np.ascontiguousarray(left[y : y + h, x : x + w]), np.ascontiguousarray(right[y : y + h, x : x + w]))
        )
    return out


def write_folder(root: Path, pairs: Sequence[tuple[np.ndarray, np.ndarray]], *, start: int = 0) -> Path:
    for side in ("left", "right"):
        (root / side).mkdir(parents=True, exist_ok=True)
    for k, (l, r) in enumerate(pairs):
        cv2.imwrite(str(root / "left" / f"left_{start + k:04d}.png"), l)
        cv2.imwrite(str(root / "right" / f"right_{start + k:04d}.png"), r)
    return root


def write_video(path: Path, images: Sequence[np.ndarray], fps: float = 10.0) -> Path:
    """Losslessly coded (FFV1 in .avi, or MJPG when absent) so a frame read back is comparable."""
    h, w = images[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), fps, (w, h))
    if not writer.isOpened():
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert writer.isOpened(), "cv2 can write neither FFV1 nor MJPG here"
    for img in images:
        writer.write(img if img.ndim == 3 else cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    writer.release()
    return path


def _time(ts: Any, ns: int) -> Any:
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ts: Any, ns: int, frame: str, ros1: bool) -> Any:
    header = ts.types["std_msgs/msg/Header"]
    return header(seq=0, stamp=_time(ts, ns), frame_id=frame) if ros1 else header(stamp=_time(ts, ns), frame_id=frame)


def image_message(ts: Any, img: np.ndarray, ns: int, encoding: str, ros1: bool, frame: str = "cam") -> Any:
    """A sensor_msgs/Image of ``img`` (BGR or gray) in ``encoding``: mono8, bgr8, rgb8 or
    bayer_rggb8 (the mosaic of the BGR image, red at the top-left pixel)."""
    if encoding == "mono8":
        data = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    elif encoding == "bgr8":
        data = img
    elif encoding == "rgb8":
        data = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    elif encoding == "bayer_rggb8":
        data = bayer_rggb(img)
    else:
        raise ValueError(encoding)
    h, w = data.shape[:2]
    ch = 1 if data.ndim == 2 else data.shape[2]
    cls = ts.types["sensor_msgs/msg/Image"]
    return cls(
        header=_header(ts, ns, frame, ros1),
        height=h,
        width=w,
        encoding=encoding,
        is_bigendian=0,
        step=w * ch,
        data=np.ascontiguousarray(data).reshape(-1),
    )


def bayer_rggb(bgr: np.ndarray) -> np.ndarray:
    """The RGGB mosaic of a BGR image: R at (even, even), G at (even, odd) and (odd, even), B at (odd, odd)."""
    m = np.empty(bgr.shape[:2], np.uint8)
    m[0::2, 0::2] = bgr[0::2, 0::2, 2]
    m[0::2, 1::2] = bgr[0::2, 1::2, 1]
    m[1::2, 0::2] = bgr[1::2, 0::2, 1]
    m[1::2, 1::2] = bgr[1::2, 1::2, 0]
    return m


def compressed_message(ts: Any, img: np.ndarray, ns: int, ros1: bool, fmt: str = "png") -> Any:
    ok, buf = cv2.imencode("." + fmt, img)
    assert ok
    cls = ts.types["sensor_msgs/msg/CompressedImage"]
    return cls(header=_header(ts, ns, "cam", ros1), format=fmt, data=buf.reshape(-1))


def camera_info(ts: Any, ns: int, ros1: bool, *, tx: float, w: int = FRAME_W, h: int = FRAME_H) -> Any:
    f, cx, cy = RIG_FIELDS["focal_px"], RIG_FIELDS["cx"], RIG_FIELDS["cy"]
    k = np.array([f, 0, cx, 0, f, cy, 0, 0, 1], np.float64)
    p = np.array([f, 0, cx, tx, 0, f, cy, 0, 0, 0, 1, 0], np.float64)
    roi = ts.types["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    cls = ts.types["sensor_msgs/msg/CameraInfo"]
    fields = dict(
        header=_header(ts, ns, "cam", ros1),
        height=h,
        width=w,
        distortion_model="plumb_bob",
        binning_x=0,
        binning_y=0,
        roi=roi,
    )
    if ros1:
        fields.update(D=np.zeros(5), K=k, R=np.eye(3).reshape(-1), P=p)
    else:
        fields.update(d=np.zeros(5), k=k, r=np.eye(3).reshape(-1), p=p)
    return cls(**fields)


def write_bag(
    path: Path,
    pairs: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    kind: str = "mcap",
    encoding: str = "bgr8",
    compressed: bool = False,
    right_offset_ns: int = 0,
    drop_right: Sequence[int] = (),
    with_info: bool = True,
    period_ns: int = 100_000_000,
    t0_ns: int = 1_700_000_000_123_456_789,
) -> Path:
    """A bag of ``pairs`` on /stereo/left/image_raw and /stereo/right/image_raw (``.../compressed``
    with ``compressed``), kind "ros1", "mcap" or "sqlite3"; right stamps shifted by
    ``right_offset_ns``, right images ``drop_right`` left out; CameraInfo beside each topic."""
    from rosbags.typesys import Stores, get_typestore

    ros1 = kind == "ros1"
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    img_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    suffix = "image_raw/compressed" if compressed else "image_raw"
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        writer: Any = Writer1(path)
        serialize = ts.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin
        from rosbags.rosbag2 import Writer as Writer2

        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
        serialize = ts.serialize_cdr
    with writer:
        topics = {s: f"/stereo/{s}/{suffix}" for s in ("left", "right")}
        conns = {s: writer.add_connection(t, img_type, typestore=ts) for s, t in topics.items()}
        infos = (
            {
                s: writer.add_connection(f"/stereo/{s}/camera_info", "sensor_msgs/msg/CameraInfo", typestore=ts)
                for s in ("left", "right")
            }
            if with_info
            else {}
        )
        for k, (l, r) in enumerate(pairs):
            t = t0_ns + k * period_ns
            for side, img, stamp in (("left", l, t), ("right", r, t + right_offset_ns)):
                if side == "right" and k in drop_right:
                    continue
                if compressed:
                    msg = compressed_message(ts, img, stamp, ros1)
                else:
                    msg = image_message(ts, img, stamp, encoding, ros1)
                writer.write(conns[side], stamp, serialize(msg, img_type))
                if side in infos:
                    tx = 0.0 if side == "left" else -RIG_FIELDS["focal_px"] * RIG_FIELDS["baseline"]
                    writer.write(
                        infos[side], stamp, serialize(camera_info(ts, stamp, ros1, tx=tx), "sensor_msgs/msg/CameraInfo")
                    )
    return path


LEFT_TOPIC, RIGHT_TOPIC = "/stereo/left/image_raw", "/stereo/right/image_raw"
