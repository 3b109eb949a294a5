"""16-bit PNG images that carry their scale: a ``tEXt`` chunk (the PNG standard's key/value
text) inserted after the header, so a reader knows that value v is v / scale pixels
(disparity, as KITTI stores it) or v / scale metres (depth)."""

from __future__ import annotations

import struct
import zlib

import cv2
import numpy as np

from ..errors import StereoError

__all__ = ["encode_png16", "decode_png16", "png_text"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def encode_png16(values: np.ndarray, text: dict[str, str]) -> bytes:
    """PNG bytes of a uint16 (H, W) image with ``text`` as tEXt chunks (Latin-1 keys of 1-79
    characters, as the PNG standard requires)."""
    if values.dtype != np.uint16 or values.ndim != 2:
        raise TypeError(f"values must be uint16 (H, W), got {values.dtype} {values.shape}")
    ok, buf = cv2.imencode(".png", values)
    if not ok:
        raise StereoError(f"could not encode a {values.shape} 16-bit PNG")
    data = buf.tobytes()
    # The IHDR chunk is first and fixed in size: signature (8) + length, type, 13 bytes, CRC.
    end = 8 + 4 + 4 + 13 + 4
    extra = b"".join(_chunk(b"tEXt", k.encode("latin-1") + b"\0" + v.encode("latin-1")) for k, v in text.items())
    return data[:end] + extra + data[end:]


def png_text(data: bytes) -> dict[str, str]:
    """The tEXt key/value pairs of PNG bytes."""
    if not data.startswith(_SIGNATURE):
        raise StereoError("not a PNG file")
    out: dict[str, str] = {}
    pos = 8
    while pos + 8 <= len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        if kind == b"tEXt":
            key, _, value = data[pos + 8 : pos + 8 + n].partition(b"\0")
            out[key.decode("latin-1")] = value.decode("latin-1")
        if kind == b"IEND":
            break
        pos += 12 + n
    return out


def decode_png16(data: bytes, key: str) -> tuple[np.ndarray, float]:
    """The uint16 image of PNG bytes and the float scale stored under ``key``."""
    text = png_text(data)
    if key not in text:
        raise StereoError(f"the PNG has no {key!r} text entry: not written by stereors run")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16:
        raise StereoError("the PNG is not a 16-bit gray image")
    return img, float(text[key])
