"""ROS map_server files: an 8-bit PGM image plus a YAML description.

YAML fields (map_server's): ``image`` (path, relative to the YAML file), ``resolution``
(metres per cell), ``origin`` ([x, y, yaw] of the lower-left cell's corner, metres and
radians), ``negate`` (0/1), ``occupied_thresh``, ``free_thresh`` (probabilities) and ``mode``
(``trinary`` by default, ``scale``, ``raw``). The PGM's first row is the map's top (highest y).

Reading follows map_server: p = (255 - v) / 255 (v / 255 with negate), then in trinary mode
occupied (100) when p > occupied_thresh, free (0) when p < free_thresh, else unknown (-1);
scale mode gives 99 * (p - free) / (occ - free) between the thresholds; raw mode takes v as
the value (v > 100 unknown). Writing follows map_saver: occupied 0, free 254, unknown 205.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml  # type: ignore[import-untyped]

from .._io import write_bytes_atomic

__all__ = ["MapFile", "read_map", "write_map", "read_pgm", "encode_pgm"]

MODES = ("trinary", "scale", "raw")
_REQUIRED = ("image", "resolution", "origin")


@dataclass(frozen=True)
class MapFile:
    """What a map YAML + PGM pair holds, decoded to ROS int8 cells (row 0 = lowest y)."""

    data: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str
    fields: dict[str, Any]


_HEADER = re.compile(rb"\A(P[25])(?:\s|#[^\n]*\n)+(\d+)(?:\s|#[^\n]*\n)+(\d+)(?:\s|#[^\n]*\n)+(\d+)\s")


def read_pgm(path: Path) -> np.ndarray:
    """An 8-bit PGM (binary P5 or ASCII P2) as uint8 (H, W), first row = top of the picture."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(f"map image {path} does not exist") from None
    m = _HEADER.match(raw)
    if not m:
        raise ValueError(f"map image {path} is not an 8-bit PGM (P5 or P2 header expected)")
    kind, w, h, maxval = m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4))
    if not 0 < maxval < 256:
        raise ValueError(f"map image {path} has maxval {maxval}; only 8-bit PGMs (maxval <= 255) are maps")
    if w == 0 or h == 0:
        raise ValueError(f"map image {path} is empty ({w} x {h})")
    body = raw[m.end() :]
    if kind == b"P5":
        if len(body) != w * h:
            raise ValueError(f"map image {path} says {w} x {h} = {w * h} pixels but holds {len(body)} bytes")
        return np.frombuffer(body, np.uint8).reshape(h, w).copy()
    values = body.split()
    if len(values) != w * h:
        raise ValueError(f"map image {path} says {w} x {h} = {w * h} pixels but holds {len(values)} values")
    return np.array([int(v) for v in values], dtype=np.uint8).reshape(h, w)


def encode_pgm(image: np.ndarray, comment: str = "") -> bytes:
    h, w = image.shape
    head = b"P5\n" + (f"# {comment}\n".encode() if comment else b"") + f"{w} {h}\n255\n".encode()
    return head + np.ascontiguousarray(image, dtype=np.uint8).tobytes()


def _number(fields: dict[str, Any], key: str, path: Path, default: float | None = None) -> float:
    v = fields.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"map file {path}: {key} must be a finite number, got {v!r}")
    return float(v)


def read_map(path: str | os.PathLike[str]) -> MapFile:
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"map file {p} does not exist") from None
    try:
        fields = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"map file {p} is not valid YAML: {exc}") from None
    if not isinstance(fields, dict):
        raise ValueError(f"map file {p} must be a YAML mapping with {', '.join(_REQUIRED)}")
    missing = [k for k in _REQUIRED if k not in fields]
    if missing:
        raise ValueError(f"map file {p} lacks {', '.join(missing)}")
    resolution = _number(fields, "resolution", p)
    if resolution <= 0:
        raise ValueError(f"map file {p}: resolution must be > 0 metres per cell, got {resolution}")
    origin = fields["origin"]
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise ValueError(f"map file {p}: origin must be [x, y, yaw], got {origin!r}")
    o = [_number({"origin": v}, "origin", p) for v in origin] + ([0.0] if len(origin) == 2 else [])
    negate = fields.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise ValueError(f"map file {p}: negate must be 0 or 1, got {negate!r}")
    occ = _number(fields, "occupied_thresh", p, 0.65)
    free = _number(fields, "free_thresh", p, 0.196)
    if not 0 <= free <= occ <= 1:
        raise ValueError(f"map file {p}: need 0 <= free_thresh <= occupied_thresh <= 1, got {free} and {occ}")
    mode = fields.get("mode", "trinary")
    if mode not in MODES:
        raise ValueError(f"map file {p}: mode must be one of {MODES}, got {mode!r}")
    image = fields["image"]
    if not isinstance(image, str) or not image:
        raise ValueError(f"map file {p}: image must be a file name, got {image!r}")
    pixels = read_pgm((p.parent / image) if not Path(image).is_absolute() else Path(image))
    data = decode(pixels, negate=bool(negate), occupied_thresh=occ, free_thresh=free, mode=mode)
    return MapFile(np.flipud(data).copy(), resolution, (o[0], o[1], o[2]), bool(negate), occ, free, mode, fields)


def decode(pixels: np.ndarray, *, negate: bool, occupied_thresh: float, free_thresh: float, mode: str) -> np.ndarray:
    v = pixels.astype(np.float64)
    if mode == "raw":
        return np.where(pixels <= 100, pixels, -1).astype(np.int8)
    p = v / 255.0 if negate else (255.0 - v) / 255.0
    out = np.full(pixels.shape, -1, np.int8)
    out[p > occupied_thresh] = 100
    out[p < free_thresh] = 0
    if mode == "scale":
        mid = (p >= free_thresh) & (p <= occupied_thresh)
        span = max(occupied_thresh - free_thresh, 1e-12)
        out[mid] = np.rint(99.0 * (p[mid] - free_thresh) / span).astype(np.int8)
    return out


def encode(data: np.ndarray, *, occupied_thresh: float, free_thresh: float, mode: str) -> np.ndarray:
    """ROS int8 cells (row 0 = lowest y) to PGM pixels (first row = top), negate = 0."""
    if mode == "raw":
        pix = np.where(data < 0, 255, data).astype(np.uint8)
    else:
        p = data.astype(np.float64) / 100.0
        pix = np.full(data.shape, 205, np.uint8)
        known = data >= 0
        pix[known & (p > occupied_thresh)] = 0
        pix[known & (p < free_thresh)] = 254
        if mode == "scale":
            mid = known & (p >= free_thresh) & (p <= occupied_thresh)
            pix[mid] = np.rint(255.0 * (1.0 - p[mid])).astype(np.uint8)
    return np.flipud(pix)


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
    """Write ``<stem>.pgm`` and the YAML at ``path`` (``.yaml`` added when missing), each
    atomically, the image first: a reader never finds a YAML pointing at a half-written image."""
    yaml_path = Path(path)
    if yaml_path.suffix not in (".yaml", ".yml"):
        yaml_path = yaml_path.with_name(yaml_path.name + ".yaml")
    pgm_path = yaml_path.with_suffix(".pgm")
    pixels = encode(data, occupied_thresh=occupied_thresh, free_thresh=free_thresh, mode=mode)
    write_bytes_atomic(pgm_path, encode_pgm(pixels, f"stereors map {resolution:.6f} m/pix"))
    text = (
        f"image: {pgm_path.name}\n"
        f"mode: {mode}\n"
        f"resolution: {resolution!r}\n"
        f"origin: [{origin[0]!r}, {origin[1]!r}, {origin[2]!r}]\n"
        f"negate: 0\n"
        f"occupied_thresh: {occupied_thresh!r}\n"
        f"free_thresh: {free_thresh!r}\n"
    )
    write_bytes_atomic(yaml_path, text.encode())
    return yaml_path, pgm_path
