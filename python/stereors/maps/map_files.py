"""ROS map_server files: a YAML description naming an image (8-bit PGM or PNG).

Reading follows nav2_map_server's ``map_io`` (ROS 2), whose YAML fields are all required but
``mode``: ``image`` (relative to the YAML's folder), ``resolution`` (metres per cell),
``origin`` ([x, y, yaw] of the lower-left cell's corner), ``negate`` (0/1 or a bool),
``occupied_thresh`` and ``free_thresh`` (probabilities) and ``mode`` (``trinary`` by default,
``scale``, ``raw``). Scalars are read as yaml-cpp reads them (``5e-2`` is a number). A pixel's
shade s in [0, 1] is the mean of its colour channels (in trinary mode the opacity too), and
p = 1 - s (p = s with negate):

* trinary: 100 when p > occupied_thresh, 0 when p < free_thresh, else -1 (pixel 205 is -1);
* scale: -1 for a pixel that is not opaque, 100 / 0 beyond the thresholds, else
  rint(100 (p - free) / (occupied - free)) - so an opaque 205 is free (0), as map_server reads it;
* raw: the pixel value v itself when v <= 100 (negate ignored), else -1.

Writing (unknown stays unknown in every mode): trinary writes a PGM of 0 (occupied), 254
(free) and 205 (unknown) under the thresholds written beside it; scale a PNG with grey
(100 - v) / 100, unknown transparent, and thresholds 0 and 1, so every value reads back as
itself; raw a PGM of the values, unknown 255.

The pair is replaced together: the image is written first under a fresh name carrying its
content's hash (``map.3fa9c2d41b07.pgm``), then the YAML naming it is renamed into place,
then the images of earlier saves of the same map are removed. A kill at any moment leaves
the old map or the new one. The YAML also records the image's SHA-256
(``stereors_image_sha256``, a key map_server ignores); a load checks it, so a YAML beside an
image it was not written with is refused. Two processes saving the same map at the same
moment are not supported.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml  # type: ignore[import-untyped]

from .._io import read_regular, read_text, regular_file, remove_stale_temps, resolve_target, write_bytes_atomic
from ..errors import StereoError

__all__ = ["MapFile", "read_map", "write_map", "read_pgm", "encode_pgm", "MAX_MAP_PIXELS"]

MODES = ("trinary", "scale", "raw")
_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
HASH_KEY = "stereors_image_sha256"
MAX_MAP_PIXELS = 1 << 28  # 16384 x 16384 cells: a 0.05 m map 800 m on a side
_YAML_LIMIT = 1 << 20
_PGM_HEAD_LIMIT = 1 << 16


@dataclass(frozen=True)
class MapFile:
    """What a map YAML + image pair holds, decoded to ROS int8 cells (row 0 = lowest y)."""

    data: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str
    fields: dict[str, Any]


_HEADER = re.compile(rb"\A(P[25])(?:\s|#[^\n]*\n)+(\d+)(?:\s|#[^\n]*\n)+(\d+)(?:\s|#[^\n]*\n)+(\d+)\s")


def _pgm_head(head: bytes, where: str) -> tuple[bytes, int, int, int]:
    m = _HEADER.match(head)
    if not m:
        raise StereoError(f"map image {where} is not an 8-bit PGM (P5 or P2 header expected)")
    kind, w, h, maxval = m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4))
    if not 0 < maxval < 256:
        raise StereoError(f"map image {where} has maxval {maxval}; only 8-bit PGMs (maxval <= 255) are maps")
    if w == 0 or h == 0:
        raise StereoError(f"map image {where} is empty ({w} x {h})")
    if w * h > MAX_MAP_PIXELS:
        raise StereoError(f"map image {where} says {w} x {h} pixels; at most {MAX_MAP_PIXELS} are read")
    return kind, w, h, m.end()


def read_pgm(path: Path) -> np.ndarray:
    """An 8-bit PGM (binary P5 or ASCII P2) as uint8 (H, W), first row = top of the picture.
    The file is read no further than its header says (a longer or shorter one is refused)."""
    where = repr(str(path))
    head = read_regular(path, "map image", limit=_PGM_HEAD_LIMIT, head=True)
    kind, w, h, start = _pgm_head(head, where)
    if kind == b"P5":
        raw = read_regular(path, "map image", limit=start + w * h + 1, head=True)
        body = raw[start:]
        if len(body) != w * h:
            raise StereoError(f"map image {where} says {w} x {h} = {w * h} pixels but holds {len(body)} bytes")
        return np.frombuffer(body, np.uint8).reshape(h, w).copy()
    # ASCII: at most 4 bytes a value ("255 ") plus the header; comments after it are not allowed
    raw = read_regular(path, "map image", limit=start + 4 * w * h + 64)
    values = raw[start:].split()
    if len(values) != w * h or not all(v.isdigit() and len(v) <= 3 for v in values):
        raise StereoError(f"map image {where} says {w} x {h} = {w * h} pixels but holds {len(values)} values")
    arr = np.array([int(v) for v in values], dtype=np.int64)
    if arr.max() > 255:
        raise StereoError(f"map image {where} holds a value above 255")
    return arr.astype(np.uint8).reshape(h, w)


def _read_png(path: Path) -> np.ndarray:
    where = repr(str(path))
    head = read_regular(path, "map image", limit=33, head=True)
    if len(head) < 33 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise StereoError(f"map image {where} is not a PNG")
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    if w == 0 or h == 0 or w * h > MAX_MAP_PIXELS:
        raise StereoError(f"map image {where} says {w} x {h} pixels; 1 to {MAX_MAP_PIXELS} are read")
    data = read_regular(path, "map image", limit=16 * w * h + (1 << 20))
    try:
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    except cv2.error as exc:
        raise StereoError(f"map image {where} could not be decoded: {exc.err}") from None
    if img is None or img.dtype != np.uint8:
        raise StereoError(f"map image {where} is not an 8-bit PNG")
    return img


def read_image(path: Path) -> np.ndarray:
    """uint8 (H, W) grey or (H, W, 3|4) BGR(A) pixels of a PGM or PNG map image."""
    head = read_regular(path, "map image", limit=8, head=True)
    return _read_png(path) if head.startswith(b"\x89PNG") else read_pgm(path)


def encode_pgm(image: np.ndarray, comment: str = "") -> bytes:
    h, w = image.shape
    head = b"P5\n" + (f"# {comment}\n".encode() if comment else b"") + f"{w} {h}\n255\n".encode()
    return head + np.ascontiguousarray(image, dtype=np.uint8).tobytes()


# yaml-cpp's conversions of a plain scalar (std::stringstream); map_server reads every field so.
_DOUBLE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_INT = re.compile(r"[-+]?(?:0[xX][0-9a-fA-F]+|0[0-7]*|[1-9]\d*)")


def _double(value: Any, key: str, where: str) -> float:
    if not isinstance(value, str) or not _DOUBLE.fullmatch(value):
        raise StereoError(f"map file {where}: {key} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise StereoError(f"map file {where}: {key} must be a finite number, got {value!r}")
    return v


def _negate(value: Any, where: str) -> bool:
    if isinstance(value, str) and _INT.fullmatch(value):
        digits = value.lstrip("+-")
        base = 16 if digits[:2].lower() == "0x" else 8 if len(digits) > 1 and digits[0] == "0" else 10
        return int(value, base) != 0
    if isinstance(value, str) and value in ("true", "True", "TRUE", "false", "False", "FALSE"):
        return value.lower() == "true"  # yaml-cpp's bool spellings that map_server falls back to
    raise StereoError(f"map file {where}: negate must be an integer or a bool, got {value!r}")


def _inside(image: Path, folder: Path) -> bool:
    real, base = os.path.realpath(image), os.path.realpath(folder)
    return os.path.commonpath([real, base]) == base


def read_map(path: str | os.PathLike[str], *, allow_outside: bool = False) -> MapFile:
    """Read a map YAML and its image. The image must lie in the YAML's folder (or below it,
    symbolic links resolved) unless ``allow_outside``; only regular files are read. A YAML
    that is a symbolic link is read where it points, its image named relative to the real
    file (map_server takes the link's folder: keep a link beside its target for it)."""
    p = regular_file(path, "map file")
    if p.is_symlink():
        p = Path(os.path.realpath(p))
    where = repr(str(p))
    text = read_text(p, "map file", limit=_YAML_LIMIT)
    try:
        fields = yaml.load(text, Loader=yaml.BaseLoader)  # every scalar a str, as yaml-cpp sees it
    except yaml.YAMLError as exc:
        raise StereoError(f"map file {where} is not valid YAML: {exc}") from None
    if not isinstance(fields, dict):
        raise StereoError(f"map file {where} must be a YAML mapping with {', '.join(_REQUIRED)}")
    missing = [k for k in _REQUIRED if k not in fields]
    if missing:
        raise StereoError(f"map file {where} lacks {', '.join(missing)} (map_server requires them)")
    resolution = _double(fields["resolution"], "resolution", where)
    if resolution <= 0:
        raise StereoError(f"map file {where}: resolution must be > 0 metres per cell, got {resolution}")
    origin = fields["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise StereoError(f"map file {where}: origin must be [x, y, yaw], got {origin!r}")
    o = [_double(v, "origin", where) for v in origin]
    negate = _negate(fields["negate"], where)
    occ = _double(fields["occupied_thresh"], "occupied_thresh", where)
    free = _double(fields["free_thresh"], "free_thresh", where)
    if not 0 <= free <= occ <= 1:
        raise StereoError(f"map file {where}: need 0 <= free_thresh <= occupied_thresh <= 1, got {free} and {occ}")
    mode = fields.get("mode", "trinary")
    if mode not in MODES:
        raise StereoError(f"map file {where}: mode must be one of {MODES}, got {mode!r}")
    if mode == "scale" and free == occ:
        raise StereoError(f"map file {where}: scale mode needs free_thresh < occupied_thresh, both are {free}")
    image = fields["image"]
    if not isinstance(image, str) or not image or "\x00" in image:
        raise StereoError(f"map file {where}: image must be a file name, got {image!r}")
    image_path = Path(image) if os.path.isabs(image) else p.parent / image
    if not allow_outside and not _inside(image_path, p.parent):
        raise StereoError(
            f"map file {where}: image {image!r} lies outside the YAML's folder; "
            "pass allow_outside=True to read it anyway"
        )
    expected = fields.get(HASH_KEY)
    if expected is not None:
        raw = read_regular(image_path, "map image", limit=64 * MAX_MAP_PIXELS)
        if hashlib.sha256(raw).hexdigest() != expected:
            raise StereoError(
                f"map file {where}: image {image!r} is not the image this YAML was saved with "
                f"(its SHA-256 differs from {HASH_KEY}); a mixed-up pair? Remove the key to load it anyway"
            )
    pixels = read_image(image_path)
    data = decode(pixels, negate=negate, occupied_thresh=occ, free_thresh=free, mode=mode)
    return MapFile(np.flipud(data).copy(), resolution, (o[0], o[1], o[2]), negate, occ, free, mode, fields)


def _shade(pixels: np.ndarray, with_alpha: bool) -> np.ndarray:
    """Mean of the colour channels (and the opacity when ``with_alpha``), 0..255."""
    if pixels.ndim == 2:
        return pixels.astype(np.float64)
    channels = pixels.shape[2]
    colour = pixels[..., :3] if channels >= 3 else pixels[..., :1]
    parts = [colour.astype(np.float64)]
    if with_alpha and channels in (2, 4):
        parts.append(pixels[..., -1:].astype(np.float64))
    stacked = np.concatenate(parts, axis=2)
    return stacked.sum(axis=2) / stacked.shape[2]


def decode(pixels: np.ndarray, *, negate: bool, occupied_thresh: float, free_thresh: float, mode: str) -> np.ndarray:
    """Map image pixels to ROS int8 cells exactly as nav2_map_server's loader does."""
    has_alpha = pixels.ndim == 3 and pixels.shape[2] in (2, 4)
    shade = _shade(pixels, with_alpha=mode == "trinary") / 255.0
    if mode == "raw":
        v = np.round(shade * 255.0)
        return np.where(v <= 100, v, -1).astype(np.int8)
    occ = shade if negate else 1.0 - shade
    out = np.full(pixels.shape[:2], -1, np.int8)
    if mode == "scale":
        span = occupied_thresh - free_thresh
        out = np.rint((occ - free_thresh) / span * 100.0).astype(np.int8)
    out[occ > occupied_thresh] = 100
    out[occ < free_thresh] = 0
    if mode == "trinary":
        out[(occ <= occupied_thresh) & (occ >= free_thresh)] = -1
    elif has_alpha:
        out[pixels[..., -1] != 255] = -1
    return out


def encode(data: np.ndarray, *, occupied_thresh: float, free_thresh: float, mode: str) -> np.ndarray:
    """ROS int8 cells (row 0 = lowest y) to image pixels (first row = top), negate = 0: grey
    for trinary and raw, BGRA for scale (unknown transparent)."""
    unknown = (data < 0) | (data > 100)
    if mode == "raw":
        pix = np.where(unknown, 255, data).astype(np.uint8)
    elif mode == "scale":
        grey = np.rint((100.0 - np.clip(data, 0, 100)) / 100.0 * 255.0).astype(np.uint8)
        grey[unknown] = 128
        alpha = np.where(unknown, 0, 255).astype(np.uint8)
        pix = np.dstack([grey, grey, grey, alpha])
    else:
        p = data.astype(np.float64) / 100.0
        pix = np.full(data.shape, 205, np.uint8)
        pix[~unknown & (p > occupied_thresh)] = 0
        pix[~unknown & (p < free_thresh)] = 254
    return np.flipud(pix)


def _image_bytes(pixels: np.ndarray, mode: str, resolution: float) -> tuple[bytes, str]:
    if mode != "scale":
        return encode_pgm(pixels, f"stereors map {resolution:.6f} m/pix"), ".pgm"
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(pixels))
    if not ok:  # pragma: no cover - cv2 encodes any uint8 BGRA image
        raise StereoError("could not encode the map as PNG")
    return buf.tobytes(), ".png"


def _old_images(folder: Path, stem: str, keep: str) -> list[Path]:
    pattern = re.compile(re.escape(stem) + r"\.[0-9a-f]{12}\.(?:pgm|png)")
    try:
        names = os.listdir(folder)
    except OSError:
        return []
    return [folder / n for n in names if n != keep and pattern.fullmatch(n)]


def write_map(
    path: str | os.PathLike[str],
    data: np.ndarray,
    *,
    resolution: float,
    origin: tuple[float, float, float],
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    mode: str = "trinary",
) -> tuple[Path, Path]:
    """Write the image under a fresh name, then the YAML (``.yaml`` added when missing)
    naming it, then remove the images of earlier saves; returns (YAML path, image path).
    A YAML path that is a symbolic link is written through (the link stays)."""
    yaml_path = Path(os.fspath(path))
    if yaml_path.suffix not in (".yaml", ".yml"):
        yaml_path = yaml_path.with_name(yaml_path.name + ".yaml")
    yaml_path = resolve_target(yaml_path, "map path")
    if mode == "scale":
        occupied_thresh, free_thresh = 1.0, 0.0  # grey = probability: every value reads back as itself
    pixels = encode(data, occupied_thresh=occupied_thresh, free_thresh=free_thresh, mode=mode)
    blob, ext = _image_bytes(pixels, mode, resolution)
    digest = hashlib.sha256(blob).hexdigest()
    image_path = yaml_path.with_name(f"{yaml_path.stem}.{digest[:12]}{ext}")
    write_bytes_atomic(image_path, blob)
    text = (
        f"image: {json.dumps(image_path.name)}\n"
        f"mode: {mode}\n"
        f"resolution: {resolution!r}\n"
        f"origin: [{float(origin[0])!r}, {float(origin[1])!r}, {float(origin[2])!r}]\n"
        f"negate: 0\n"
        f"occupied_thresh: {float(occupied_thresh)!r}\n"
        f"free_thresh: {float(free_thresh)!r}\n"
        f"{HASH_KEY}: {digest}\n"
    )
    write_bytes_atomic(yaml_path, text.encode())
    for old in _old_images(yaml_path.parent, yaml_path.stem, image_path.name):
        old.unlink(missing_ok=True)
    remove_stale_temps(yaml_path.parent, yaml_path.stem, fresh=True)  # of images killed mid-write
    return yaml_path, image_path
