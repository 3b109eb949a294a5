"""sensor_msgs/Image and sensor_msgs/CompressedImage messages to uint8 gray / BGR arrays, and
CameraInfo's projection matrices to the rectified rig (no ROS install: the messages come
from the ``rosbags`` package)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from ..errors import StereoError, boundary
from ..rig import StereoRig

__all__ = ["ENCODINGS", "decode_image", "rig_from_camera_info"]

# cv2's Bayer codes name the pattern by its second row and column, so ROS's
# ``bayer_rggb8`` (red at the top-left pixel) is cv2's BayerBG (as cv_bridge maps them).
_BAYER = {
    "bayer_rggb8": cv2.COLOR_BayerBG2BGR,
    "bayer_bggr8": cv2.COLOR_BayerRG2BGR,
    "bayer_gbrg8": cv2.COLOR_BayerGR2BGR,
    "bayer_grbg8": cv2.COLOR_BayerGB2BGR,
}
_CHANNELS = {"mono8": 1, "8uc1": 1, "bgr8": 3, "rgb8": 3, "8uc3": 3, "bgra8": 4, "rgba8": 4, "mono16": 1, "16uc1": 1}
ENCODINGS = tuple(sorted(set(_CHANNELS) | set(_BAYER)))


@boundary("decode_image(msg)")
def decode_image(msg: Any, msgtype: str) -> np.ndarray:
    """The uint8 image of a ROS image message: gray (H, W) for mono and 16-bit encodings (the
    high byte), BGR (H, W, 3) for colour and Bayer ones; CompressedImage via cv2.imdecode.

    Raises ``StereoError`` for an encoding not in :data:`ENCODINGS` or data shorter than the
    header says.
    """
    if not isinstance(msgtype, str):
        raise TypeError(f"msgtype must be a str (the ROS message type), got {type(msgtype).__name__}")
    if msgtype.endswith("CompressedImage"):
        buf = np.asarray(msg.data, dtype=np.uint8)
        img = cv2.imdecode(buf, cv2.IMREAD_ANYCOLOR)
        if img is None:
            raise StereoError(f"a CompressedImage ({msg.format!r}) could not be decoded")
        return img
    enc = str(msg.encoding).lower()
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if enc in _BAYER:
        ch, depth = 1, 1
    elif enc in _CHANNELS:
        ch, depth = _CHANNELS[enc], 2 if "16" in enc else 1
    else:
        raise StereoError(f"image encoding {msg.encoding!r} is not supported; supported: {', '.join(ENCODINGS)}")
    row = w * ch * depth
    if h == 0 or w == 0 or step < row or data.size < step * (h - 1) + row:
        raise StereoError(f"image message of {w}x{h} {msg.encoding} has {data.size} bytes with step {step}: too few")
    rows = np.lib.stride_tricks.as_strided(data, shape=(h, row), strides=(step, 1))
    if depth == 2:
        order = ">u2" if msg.is_bigendian else "<u2"
        return np.ascontiguousarray((np.ascontiguousarray(rows).view(order).reshape(h, w) >> 8).astype(np.uint8))
    img = np.ascontiguousarray(rows).reshape(h, w, ch) if ch > 1 else np.ascontiguousarray(rows)
    if enc in _BAYER:
        return cv2.cvtColor(img, _BAYER[enc])
    if enc == "rgb8":
        return cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    if enc == "rgba8":
        return cv2.cvtColor(img, cv2.COLOR_RGBA2BGR)
    if enc == "bgra8":
        return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    return img


@boundary("rig_from_camera_info")
def rig_from_camera_info(left: Any, right: Any) -> tuple[StereoRig | None, str]:
    """The rectified rig of a left and right CameraInfo, from their P matrices
    (P_right[0, 3] = -f B), with a reason when they do not describe one."""
    pl, pr = (np.asarray(m.p if hasattr(m, "p") else m.P, dtype=np.float64).reshape(3, 4) for m in (left, right))
    f = pl[0, 0]
    if not (f > 0 and np.all(np.isfinite(pl)) and np.all(np.isfinite(pr))):
        return None, "the CameraInfo P matrices are unset (the images are not rectified)"
    same = np.allclose(
        [pl[0, 0], pl[1, 1], pl[0, 2], pl[1, 2]], [pr[0, 0], pr[1, 1], pr[0, 2], pr[1, 2]], rtol=1e-6, atol=1e-6
    )
    if not same or not np.isclose(pl[0, 0], pl[1, 1], rtol=1e-6):
        return None, "the CameraInfo P matrices differ in focal length or principal point (not one rectified rig)"
    baseline = -pr[0, 3] / pr[0, 0]
    if not baseline > 0:
        return None, f"the right CameraInfo's P[0, 3] = {pr[0, 3]} gives no positive baseline (is it the right camera?)"
    if int(left.width) != int(right.width) or int(left.height) != int(right.height) or int(left.width) <= 0:
        return None, "the two CameraInfo messages give different image sizes"
    rig = StereoRig(
        focal_px=float(f),
        baseline=float(baseline),
        cx=float(pl[0, 2]),
        cy=float(pl[1, 2]),
        width=int(left.width),
        height=int(left.height),
    )
    return rig, "from CameraInfo"
