"""Disparity to a coloured point cloud, and binary PLY files of it (through ``plyfile``).

Points are in the left camera's frame (x right, y down, z forward), in the unit of the
rig's baseline (metres by convention), as :func:`stereors.reproject_image_to_3d` gives them.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._io import read_regular, regular_file, write_bytes_atomic
from .kernels.depth import reproject_image_to_3d
from .rig import StereoRig

__all__ = ["load_ply", "point_cloud", "save_ply"]


def point_cloud(
    disparity: np.ndarray,
    rig: StereoRig,
    image: np.ndarray | None = None,
    *,
    max_depth: float = math.inf,
    min_depth: float = 0.0,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The 3-D points of the valid pixels of a disparity map, with their colours.

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) left-view disparity in pixels, NaN or <= 0 where invalid (what every
        stereors matcher returns), of the rig's size.
    rig : StereoRig
        The rectified rig (its ``Q`` reprojects the pixels).
    image : numpy.ndarray, optional
        The left image, uint8 gray (H, W) or BGR (H, W, 3): each point gets its pixel's colour.
    max_depth, min_depth : float
        Keep points with ``min_depth < z <= max_depth``, in the baseline's unit (metres).

    Returns
    -------
    points : numpy.ndarray
        float32 (N, 3) x, y, z of the kept pixels in row-major pixel order, metres.
    colors : numpy.ndarray or None
        uint8 (N, 3) RGB of those pixels (gray repeated), None without ``image``.

    Examples
    --------
    >>> rig = StereoRig(focal_px=100.0, baseline=0.1, cx=1.0, cy=0.5, width=3, height=2)
    >>> d = np.array([[10.0, np.nan, 5.0], [0.0, 20.0, 10.0]], np.float32)
    >>> pts, _ = point_cloud(d, rig, max_depth=1.5)
    >>> pts[:, 2].tolist()
    [1.0, 0.5, 1.0]
    """
    if not isinstance(rig, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig, got {type(rig).__name__}")
    d = np.asarray(disparity)
    if d.dtype not in (np.float32, np.float64) or d.ndim != 2:
        raise TypeError(f"disparity must be a float32 (H, W) array of pixels, got {d.dtype} {d.shape}")
    if d.shape != (rig.height, rig.width):
        raise ValueError(f"disparity must have the rig's size {rig.width}x{rig.height}, got {d.shape[1]}x{d.shape[0]}")
    hi, lo = float(max_depth), float(min_depth)
    if not (hi > 0 and lo >= 0 and hi > lo) or math.isnan(hi):
        raise ValueError(f"need max_depth > min_depth >= 0 (metres), got max_depth={max_depth}, min_depth={min_depth}")
    d = d.astype(np.float32, copy=False)
    valid = np.isfinite(d) & (d > 0)
    xyz = reproject_image_to_3d(np.where(valid, d, np.float32(0)).astype(np.float32), rig.Q)
    z = xyz[..., 2]
    keep = valid & (z > lo) & (z <= hi)
    points = np.ascontiguousarray(xyz[keep], dtype=np.float32)
    if image is None:
        return points, None
    img = np.asarray(image)
    if img.dtype != np.uint8 or img.shape[:2] != d.shape or img.ndim not in (2, 3):
        raise ValueError(
            f"image must be uint8 gray or BGR of the disparity's size {d.shape}, got {img.dtype} {img.shape}"
        )
    if img.ndim == 2:
        colors = np.repeat(img[keep][:, None], 3, axis=1)
    else:
        colors = img[keep][:, 2::-1]  # BGR to RGB
    return points, np.ascontiguousarray(colors, dtype=np.uint8)


def _ply_bytes(points: np.ndarray, colors: np.ndarray | None, comment: str) -> bytes:
    from plyfile import PlyData, PlyElement  # type: ignore[import-untyped]

    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    rec = np.empty(len(points), dtype=fields)
    for k, n in enumerate("xyz"):
        rec[n] = points[:, k]
    if colors is not None:
        for k, n in enumerate(("red", "green", "blue")):
            rec[n] = colors[:, k]
    buf = io.BytesIO()
    PlyData(
        [PlyElement.describe(rec, "vertex")], text=False, byte_order="<", comments=[comment] if comment else []
    ).write(buf)
    return buf.getvalue()


def save_ply(
    path: str | os.PathLike[str], points: Any, colors: Any = None, *, comment: str = "stereors point cloud, metres"
) -> Path:
    """Write a binary little-endian PLY of float x y z (and uchar red green blue) vertices,
    atomically (a temporary file renamed into place); Open3D, MeshLab, CloudCompare and
    Foxglove read it.

    Parameters
    ----------
    points : array_like
        (N, 3) finite coordinates, metres (stored as float32).
    colors : array_like, optional
        (N, 3) uint8 RGB.
    """
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3 or not np.issubdtype(p.dtype, np.number):
        raise ValueError(f"points must be an (N, 3) array of numbers, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite (drop invalid pixels first, as point_cloud does)")
    c = None
    if colors is not None:
        c = np.asarray(colors)
        if c.shape != p.shape or c.dtype != np.uint8:
            raise ValueError(f"colors must be uint8 of the points' shape {p.shape}, got {c.dtype} {c.shape}")
    return write_bytes_atomic(path, _ply_bytes(p.astype(np.float32), c, comment))


def load_ply(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray | None]:
    """The float32 (N, 3) points and uint8 (N, 3) RGB colours (None when the file has none)
    of a PLY file's ``vertex`` element (any PLY format ``plyfile`` reads).

    Raises ``ValueError`` naming the file when it is no PLY or has no x, y, z vertices.
    """
    from plyfile import PlyData

    p = regular_file(path, "PLY file")
    data = read_regular(p, "PLY file")
    try:
        ply = PlyData.read(io.BytesIO(data))
        v = ply["vertex"].data
    except Exception as exc:  # noqa: BLE001 - plyfile raises several types for a damaged file
        raise ValueError(f"{p} is not a readable PLY point cloud: {exc}") from None
    names = v.dtype.names or ()
    if not all(n in names for n in "xyz"):
        raise ValueError(f"{p}: the vertex element has no x, y, z properties")
    points = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float32)
    colors = None
    if all(n in names for n in ("red", "green", "blue")):
        colors = np.stack([v["red"], v["green"], v["blue"]], axis=1).astype(np.uint8)
    return points, colors
