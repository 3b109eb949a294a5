"""Stereo pairs from ROS 1 bags and ROS 2 bags (MCAP or sqlite3) through the pure-Python
``rosbags`` package: two image topics paired by header stamp, and the rectified rig from
their CameraInfo topics when the bag has them."""

from __future__ import annotations

import bisect
import os
import posixpath
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import StereoError
from ..rig import StereoRig
from ._frame import Frame, StereoSource
from ._ros_image import decode_image, rig_from_camera_info

__all__ = ["BagSource", "bag", "pair_stamps"]

_IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
_INFO_TYPE = "sensor_msgs/msg/CameraInfo"
_MAX_LISTED = 5


def pair_stamps(
    left: list[int], right: list[int], tolerance_ns: int
) -> tuple[list[tuple[int, int]], list[int], list[int]]:
    """Pair two increasing lists of stamps (nanoseconds): walk both in order, pair the heads
    when they are within ``tolerance_ns``, otherwise drop the earlier head (it has no partner:
    its partner was dropped, or the streams are offset by more than the tolerance).

    Returns the index pairs and the unmatched indices of each side.

    >>> pair_stamps([0, 100, 200, 300], [2, 203, 301], 5)
    ([(0, 0), (2, 1), (3, 2)], [1], [])
    """
    pairs: list[tuple[int, int]] = []
    lost_l: list[int] = []
    lost_r: list[int] = []
    i = j = 0
    while i < len(left) and j < len(right):
        if abs(left[i] - right[j]) <= tolerance_ns:
            pairs.append((i, j))
            i, j = i + 1, j + 1
        elif left[i] < right[j]:
            lost_l.append(i)
            i += 1
        else:
            lost_r.append(j)
            j += 1
    lost_l += range(i, len(left))
    lost_r += range(j, len(right))
    return pairs, lost_l, lost_r


def _bag_path(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    if not p.exists():
        raise StereoError(f"bag {p} does not exist")
    if p.is_file() and p.suffix in (".mcap", ".db3") and (p.parent / "metadata.yaml").is_file():
        return p.parent
    if p.is_dir() and not (p / "metadata.yaml").is_file():
        raise StereoError(f"{p} is a folder without metadata.yaml: not a ROS 2 bag")
    return p


def _open(path: Path) -> Any:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises its own error types for every kind of bad file
        raise StereoError(f"cannot read bag {path}: {exc}") from None
    return reader


def _stamp_ns(msg: Any) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def _topics_listing(reader: Any) -> str:
    return ", ".join(f"{t} ({info.msgtype})" for t, info in sorted(reader.topics.items())) or "none"


class BagSource(StereoSource):
    """See :func:`bag`."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        left_topic: str,
        right_topic: str,
        *,
        tolerance: float = 0.005,
        left_info: str | None = None,
        right_info: str | None = None,
    ) -> None:
        super().__init__()
        if not isinstance(left_topic, str) or not isinstance(right_topic, str):
            raise TypeError("left_topic and right_topic must be str topic names")
        if not (isinstance(tolerance, (int, float)) and 0 <= tolerance < 10):
            raise ValueError(f"tolerance must be seconds in [0, 10), got {tolerance!r}")
        self.path, self.left_topic, self.right_topic = _bag_path(path), left_topic, right_topic
        self.tolerance = float(tolerance)
        reader = _open(self.path)
        try:
            for side, topic in (("left", left_topic), ("right", right_topic)):
                info = reader.topics.get(topic)
                if info is None:
                    raise StereoError(
                        f"bag {self.path} has no {side} topic {topic!r}; its topics: {_topics_listing(reader)}"
                    )
                if info.msgtype not in _IMAGE_TYPES:
                    raise StereoError(
                        f"{side} topic {topic!r} carries {info.msgtype}, not sensor_msgs/Image or CompressedImage"
                    )
            stamps: dict[str, list[int]] = {left_topic: [], right_topic: []}
            logged: dict[str, list[int]] = {left_topic: [], right_topic: []}
            conns = [c for c in reader.connections if c.topic in stamps]
            for conn, t, raw in reader.messages(connections=conns):
                stamps[conn.topic].append(_stamp_ns(reader.deserialize(raw, conn.msgtype)))
                logged[conn.topic].append(t)
            self._rig, why = self._read_rig(reader, left_info, right_info)
        finally:
            reader.close()
        for topic, s in stamps.items():
            if any(b < a for a, b in zip(s, s[1:], strict=False)):
                raise StereoError(f"topic {topic!r}: header stamps go backwards; cannot pair by stamp")
        pairs, lost_l, lost_r = pair_stamps(stamps[left_topic], stamps[right_topic], int(round(self.tolerance * 1e9)))
        self.pairs = pairs
        # Log times of each topic's messages (increasing), so a slice reads only its stretch of the bag.
        self._logged = (logged[left_topic], logged[right_topic])
        self.stamps = [stamps[left_topic][i] for i, _ in pairs]
        for topic, lost in ((left_topic, lost_l), (right_topic, lost_r)):
            if lost:
                shown = ", ".join(f"{stamps[topic][k] / 1e9:.6f}" for k in lost[:_MAX_LISTED])
                more = f" and {len(lost) - _MAX_LISTED} more" if len(lost) > _MAX_LISTED else ""
                self.notes.append(
                    f"{len(lost)} image(s) on {topic} had no partner within {self.tolerance * 1e3:g} ms "
                    f"and were skipped (stamps {shown}{more} s)"
                )
        if why:
            self.notes.append(why)
        if not pairs:
            raise StereoError(
                f"bag {self.path}: no pair of {left_topic} and {right_topic} within {self.tolerance * 1e3:g} ms"
            )

    def _read_rig(self, reader: Any, left_info: str | None, right_info: str | None) -> tuple[StereoRig | None, str]:
        names = [
            left_info or posixpath.join(posixpath.dirname(t), "camera_info")
            for t in (self.left_topic, self.right_topic)
        ]
        names[1] = right_info or names[1]
        if names[0] == names[1] or any(
            reader.topics.get(n) is None or reader.topics[n].msgtype != _INFO_TYPE for n in names
        ):
            if left_info or right_info:
                raise StereoError(
                    f"bag {self.path} has no CameraInfo topics {names}; its topics: {_topics_listing(reader)}"
                )
            return None, ""
        first: dict[str, Any] = {}
        conns = [c for c in reader.connections if c.topic in names]
        for conn, _, raw in reader.messages(connections=conns):
            first.setdefault(conn.topic, reader.deserialize(raw, conn.msgtype))
            if len(first) == 2:
                break
        if len(first) < 2:
            return None, f"CameraInfo topics {names} hold no message: no rig from the bag"
        rig, why = rig_from_camera_info(first[names[0]], first[names[1]])
        return rig, "" if rig is not None else f"no rig from the bag: {why}"

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def rig(self) -> StereoRig | None:
        return self._rig

    def __len__(self) -> int:
        return len(self.pairs)

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "bag",
            "path": str(self.path),
            "left_topic": self.left_topic,
            "right_topic": self.right_topic,
            "tolerance": self.tolerance,
            "frames": len(self),
        }

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        end = len(self.pairs) if stop is None else min(stop, len(self.pairs))
        need = {k for k in range(start, end) if wanted is None or k in wanted}
        if not need:
            return
        by_side = [{p[s]: k for k, p in enumerate(self.pairs) if k in need} for s in (0, 1)]
        side_of = {self.left_topic: 0, self.right_topic: 1}
        first = min(self._logged[s][o] for s in (0, 1) for o in by_side[s])
        last = max(self._logged[s][o] for s in (0, 1) for o in by_side[s])
        # Ordinals count from the bag's start: the messages before ``first`` are not read.
        count = [bisect.bisect_left(self._logged[s], first) for s in (0, 1)]
        pending: dict[int, list[Any]] = {}
        reader = _open(self.path)
        try:
            conns = [c for c in reader.connections if c.topic in side_of]
            for conn, _, raw in reader.messages(connections=conns, start=first, stop=last + 1):
                s = side_of[conn.topic]
                ordinal, count[s] = count[s], count[s] + 1
                k = by_side[s].get(ordinal)
                if k is None:
                    continue
                msg = reader.deserialize(raw, conn.msgtype)
                try:
                    img = decode_image(msg, conn.msgtype)
                except StereoError as exc:
                    raise StereoError(f"bag {self.path}, {conn.topic} message {ordinal}: {exc}") from None
                halves = pending.setdefault(k, [None, None])
                halves[s] = img
                if halves[0] is not None and halves[1] is not None:
                    del pending[k]
                    ns = self.stamps[k]
                    yield k, Frame(k, ns / 1e9, halves[0], halves[1], stamp_ns=ns)
                    need.discard(k)
                    if not need:
                        return
        finally:
            reader.close()


def bag(
    path: str | os.PathLike[str],
    left_topic: str,
    right_topic: str,
    *,
    tolerance: float = 0.005,
    left_info: str | None = None,
    right_info: str | None = None,
) -> BagSource:
    """Stereo pairs from a ROS 1 bag (``.bag``) or a ROS 2 bag (its folder, or the ``.mcap`` /
    ``.db3`` file in it), read with ``rosbags`` (no ROS install needed).

    Parameters
    ----------
    path : str or path
        The bag.
    left_topic, right_topic : str
        ``sensor_msgs/Image`` or ``sensor_msgs/CompressedImage`` topics. Raw images may be
        mono8, bgr8, rgb8, bgra8, rgba8, mono16 or any 8-bit Bayer encoding (demosaiced to BGR).
    tolerance : float
        Largest difference of the two header stamps of a pair, seconds. Images without a
        partner within it (a dropped frame) are skipped, and :attr:`notes` says which.
    left_info, right_info : str, optional
        CameraInfo topics; by default ``camera_info`` beside each image topic. When both
        exist and their P matrices describe a rectified pair, :attr:`rig` is that rig
        (f = P[0, 0], baseline = -P_right[0, 3] / f).

    Raises
    ------
    StereoError
        The bag is missing or unreadable, a topic is not in it (the message lists the
        topics it has) or carries no images, or no pair is found.
    """
    return BagSource(path, left_topic, right_topic, tolerance=tolerance, left_info=left_info, right_info=right_info)
