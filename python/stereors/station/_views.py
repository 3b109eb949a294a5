"""Pictures and measurements of one live result, ready for the page: each view an encoded
image (JPEG for camera-like pictures, PNG for maps, whose cells must stay crisp) and a JSON
description with its units (the colour bar's range in pixels or metres, metres per cell, the
robot's pose, the objects' distances)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from ._adapter import jsonable, occupancy_of

__all__ = ["VIEWS", "TerrainCanvas", "ViewBundle", "colour_bar_png", "render_views", "snapshot_png", "terrain_parts"]

# The views in the order the page shows them, with the step that feeds each.
VIEWS: dict[str, str] = {
    "left": "rectify",
    "disparity": "disparity",
    "depth": "depth",
    "ged": "ged",
    "occupancy": "occupancy",
    "objects": "objects",
    "gap": "gap",
    "terrain": "terrain",
}
_JPEG = "image/jpeg"
_PNG = "image/png"


@dataclass(frozen=True)
class ViewBundle:
    """One result's views: ``images`` view name -> (MIME type, encoded bytes), ``meta`` view
    name -> JSON-ready description (``{"available": False, "reason": ...}`` for a step that is
    not running)."""

    index: int
    timestamp: float
    images: dict[str, tuple[str, bytes]] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    pictures: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def _encode(img: np.ndarray, mime: str, quality: int) -> bytes:
    ext, params = (".jpg", [cv2.IMWRITE_JPEG_QUALITY, quality]) if mime == _JPEG else (".png", [])
    ok, buf = cv2.imencode(ext, img, params)
    if not ok:  # pragma: no cover - cv2 encodes any uint8 image of these kinds
        raise ValueError(f"cannot encode a {img.shape} image as {mime}")
    return buf.tobytes()


def _bgr(img: np.ndarray) -> np.ndarray:
    return img if img.ndim == 3 else cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_GRAY2BGR)


def _nice_length(span: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above ``span`` (a scale bar's length)."""
    if not span > 0:
        return 0.0
    step = 10 ** math.floor(math.log10(span))
    return max(m * step for m in (1, 2, 5) if m * step <= span * (1 + 1e-9))


def _scale_bar(img: np.ndarray, px_per_m: float) -> float:
    """Draw a scale bar at the bottom right of ``img``; returns its length in metres."""
    h, w = img.shape[:2]
    length = _nice_length(w / 4 / px_per_m)
    if length <= 0:
        return 0.0
    bar = max(1, int(round(length * px_per_m)))
    x1, y1 = w - 10, h - 12
    x0 = x1 - bar
    label = f"{length:g} m"
    font = cv2.FONT_HERSHEY_SIMPLEX
    (tw, th), _ = cv2.getTextSize(label, font, 0.45, 1)
    cv2.rectangle(img, (x0 - 6, y1 - th - 14), (x1 + 4, y1 + 8), (255, 255, 255), -1)
    cv2.rectangle(img, (x0, y1), (x1, y1 + 4), (0, 0, 0), -1)
    cv2.putText(img, label, (x0 + (bar - tw) // 2, y1 - 6), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return length


def occupancy_picture(grid: Any, pose: tuple[float, float, float] | None) -> tuple[np.ndarray, dict[str, Any]]:
    """The grid as map_server reads it (+y up), the robot as a red arrow along its heading and a
    scale bar; with its description (metres, radians)."""
    rows, cols = grid.shape
    s = max(1, 480 // max(rows, cols))
    img = np.ascontiguousarray(grid.plot(scale=s))
    meta: dict[str, Any] = {
        "resolution_m": grid.resolution,
        "origin_m": list(grid.origin),
        "cells": [rows, cols],
        "frame": grid.frame,
        "occupied_cells": int(grid.occupied().sum()),
        "free_cells": int(grid.free().sum()),
        "pose": None,
    }
    if pose is not None:
        x, y, heading = pose
        px = (x - grid.origin[0]) / grid.resolution * s
        py = (rows - (y - grid.origin[1]) / grid.resolution) * s
        length = max(12.0, 0.1 * max(img.shape[:2]))
        tip = (px + length * math.cos(heading), py - length * math.sin(heading))
        p0 = (int(round(px)), int(round(py)))
        p1 = (int(round(tip[0])), int(round(tip[1])))
        cv2.arrowedLine(img, p0, p1, (0, 0, 220), 2, cv2.LINE_AA, tipLength=0.35)
        cv2.circle(img, p0, 5, (0, 0, 220), -1, cv2.LINE_AA)
        meta["pose"] = {"x_m": x, "y_m": y, "heading_rad": heading, "heading_deg": math.degrees(heading)}
    meta["scale_bar_m"] = _scale_bar(img, s / grid.resolution)
    return img, meta


def _num_disparities(settings: dict[str, Any]) -> int | None:
    for key in ("numDisparities", "num_disparities"):
        v = settings.get(key)
        if isinstance(v, (int, float)) and v > 0:
            return int(v)
    return None


class TerrainCanvas:
    """The terrain map as it fills in: every result's terrain points (map frame, metres) drawn
    from above onto one fixed picture centred where the robot started, x forward up and y left
    to the left; later points overwrite earlier ones, so memory stays one picture however long
    the robot runs.

    Parameters
    ----------
    half_extent : float
        Metres from the centre to each edge of the picture.
    size : int
        Side of the picture, pixels.
    """

    def __init__(self, half_extent: float = 5.0, size: int = 480) -> None:
        self.half_extent, self.size = float(half_extent), int(size)
        self.m_per_px = 2.0 * self.half_extent / self.size
        self.image = np.full((self.size, self.size, 3), 255, np.uint8)
        self.filled = np.zeros((self.size, self.size), bool)
        self.centre: tuple[float, float] | None = None
        self.points = 0  # points drawn so far (a pixel may hold many)
        self.version = 0  # grows with every drawing, so an unchanged map is not encoded again

    def _to_px(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self.centre is not None
        c = self.size / 2
        u = np.floor(c - (y - self.centre[1]) / self.m_per_px).astype(np.int64)
        v = np.floor(c - (x - self.centre[0]) / self.m_per_px).astype(np.int64)
        return u, v

    def add(self, points: np.ndarray, colours: np.ndarray | None, pose: tuple[float, float, float] | None) -> None:
        """Draw (N, 3) points with their (N, 3) uint8 RGB colours (dark gray without)."""
        if self.centre is None:
            self.centre = (pose[0], pose[1]) if pose is not None else (0.0, 0.0)
        p = np.asarray(points, np.float64).reshape(-1, 3)
        if p.size == 0:
            return
        u, v = self._to_px(p[:, 0], p[:, 1])
        inside = (u >= 0) & (u < self.size) & (v >= 0) & (v < self.size) & np.isfinite(p).all(axis=1)
        bgr = np.full((len(p), 3), 60, np.uint8) if colours is None else np.asarray(colours, np.uint8)[:, ::-1]
        self.image[v[inside], u[inside]] = bgr[inside]
        self.filled[v[inside], u[inside]] = True
        self.points += int(inside.sum())
        self.version += 1

    def picture(self, pose: tuple[float, float, float] | None) -> np.ndarray:
        """The map so far with the robot (red arrow) and a scale bar."""
        img = self.image.copy()
        if pose is not None and self.centre is not None:
            u, v = self._to_px(np.array([pose[0]]), np.array([pose[1]]))
            p0 = (int(u[0]), int(v[0]))
            # Heading 0 points along +x (up the picture); +heading turns toward +y (left).
            tip = (int(round(p0[0] - 24 * math.sin(pose[2]))), int(round(p0[1] - 24 * math.cos(pose[2]))))
            cv2.arrowedLine(img, p0, tip, (0, 0, 220), 2, cv2.LINE_AA, tipLength=0.35)
            cv2.circle(img, p0, 5, (0, 0, 220), -1, cv2.LINE_AA)
        _scale_bar(img, 1.0 / self.m_per_px)
        return img


def terrain_parts(terrain: Any) -> tuple[np.ndarray, np.ndarray | None] | None:
    """(points, colours) of a result's terrain step (a (points, colours) pair, or an object
    with ``points`` and ``colours``)."""
    if isinstance(terrain, tuple) and len(terrain) == 2:
        return np.asarray(terrain[0]), None if terrain[1] is None else np.asarray(terrain[1])
    points = getattr(terrain, "points", None)
    if isinstance(points, np.ndarray):
        colours = getattr(terrain, "colours", None)
        return points, colours if isinstance(colours, np.ndarray) else None
    return None


def _not_running(step: str) -> dict[str, Any]:
    return {"available": False, "reason": f"the {step} step is not running (start with --steps ... {step})"}


def render_views(
    result: Any,
    *,
    matcher_params: dict[str, Any],
    max_depth: float = 5.0,
    jpeg_quality: int = 80,
    canvas: TerrainCanvas | None = None,
    cache: dict[str, Any] | None = None,
) -> ViewBundle:
    """Encode every view of ``result`` (a :class:`stereors.live.LiveResult`).

    ``matcher_params`` are the settings the disparity was computed with (``numDisparities``
    sets the top of the disparity colour bar); ``max_depth`` (metres) the far end of the depth
    colour bar; ``canvas`` the terrain map the results so far were drawn on (the caller adds
    each result's points to it, see :meth:`TerrainCanvas.add`); ``cache`` (a dict kept by the
    caller between frames) lets an unchanged map picture be reused instead of drawn and
    encoded again.
    """
    from ..measure.gap import draw_gap
    from ..measure.objects import draw_objects
    from ..visualize import colorize_depth, colorize_disparity, draw_grid

    pictures: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {}
    keys: dict[str, Any] = {}  # what each map picture shows, to reuse it from ``cache``
    left = _bgr(np.asarray(result.left))
    h, w = left.shape[:2]
    pictures["left"] = left
    meta["left"] = {"size_px": [w, h]}

    d = np.asarray(result.disparity, np.float32)
    n = _num_disparities(matcher_params)
    finite = d[np.isfinite(d)]
    top = float(n) if n is not None else (float(finite.max()) if finite.size else 1.0)
    pictures["disparity"] = colorize_disparity(d, max_disparity=top)
    meta["disparity"] = {
        "bar": {"lo": 0.0, "hi": top, "unit": "px", "reversed": False},
        "valid_fraction": float(finite.size / max(d.size, 1)),
        "median_px": float(np.median(finite)) if finite.size else None,
        # What computed this frame's disparity: the page shows when a new setting took effect.
        "matcher": str(getattr(result, "matcher", "") or ""),
        "matcher_params": dict(getattr(result, "matcher_params", None) or matcher_params),
    }

    if result.depth is not None:
        z = np.asarray(result.depth, np.float32)
        pictures["depth"] = colorize_depth(z, max_depth=max_depth)
        valid = z[np.isfinite(z) & (z > 0)]
        meta["depth"] = {
            "bar": {"lo": 0.0, "hi": max_depth, "unit": "m", "reversed": True},
            "nearest_m": float(valid.min()) if valid.size else None,
            "median_m": float(np.median(valid)) if valid.size else None,
        }
    else:
        meta["depth"] = _not_running("depth")

    ged = getattr(result, "ged", None)
    if ged is not None:
        cells = np.asarray(ged.min_depth, np.float64)
        pictures["ged"] = draw_grid(_bgr(np.asarray(ged.image)), cells, far=float(ged.far))
        meta["ged"] = {
            "cells": list(cells.shape),
            "far_m": float(ged.far),
            "min_depth_m": np.round(cells, 3),
            "occupied": np.asarray(ged.occupied, bool),
            "nearest_m": float(cells.min()) if cells.size else None,
        }
    else:
        meta["ged"] = _not_running("ged")

    pose = getattr(result, "pose", None)
    occ = occupancy_of(result)
    if occ is not None:
        grid, robot = occ
        keys["occupancy"] = (hash(grid.data.tobytes()), grid.resolution, grid.origin, robot)
        hit = cache.get("occupancy") if cache is not None else None
        if hit is not None and hit[0] == keys["occupancy"]:
            pictures["occupancy"], meta["occupancy"] = hit[1], dict(hit[2])
        else:
            pictures["occupancy"], meta["occupancy"] = occupancy_picture(grid, robot)
    else:
        meta["occupancy"] = _not_running("occupancy")

    objects = getattr(result, "objects", None)
    if objects is not None:
        pictures["objects"] = draw_objects(left, objects)
        meta["objects"] = {
            "objects": [
                {"distance_m": o.distance, "sigma_m": o.sigma, "width_m": o.width, "height_m": o.height}
                for o in objects
            ],
            "reason": getattr(objects, "reason", ""),
        }
    else:
        meta["objects"] = _not_running("objects")

    gap = getattr(result, "gap", None)
    if gap is not None:
        pictures["gap"] = draw_gap(left, gap)
        meta["gap"] = {
            "found": bool(gap.found),
            "reason": gap.reason,
            "width_m": gap.width,
            "near_range_m": gap.near_range,
            "far_range_m": gap.far_range,
        }
    else:
        meta["gap"] = _not_running("gap")

    terrain = getattr(result, "terrain", None)
    if terrain is not None and canvas is not None and canvas.centre is not None:
        keys["terrain"] = (canvas.version, pose)
        hit = cache.get("terrain") if cache is not None else None
        pictures["terrain"] = hit[1] if hit is not None and hit[0] == keys["terrain"] else canvas.picture(pose)
        meta["terrain"] = {
            "points": canvas.points,
            "area_m2": float(canvas.filled.sum()) * canvas.m_per_px**2,
            "half_extent_m": canvas.half_extent,
            "m_per_px": canvas.m_per_px,
        }
    elif terrain is not None:
        meta["terrain"] = {"available": False, "reason": "the terrain map has no points yet"}
    else:
        meta["terrain"] = _not_running("terrain")

    images = {}
    for name, img in pictures.items():
        mime = _PNG if name in ("occupancy", "terrain") else _JPEG
        hit = cache.get(name) if cache is not None else None
        if hit is not None and name in keys and hit[0] == keys[name]:
            images[name] = hit[3]  # the map has not changed since the last frame: same bytes
        else:
            images[name] = (mime, _encode(img, mime, jpeg_quality))
            if cache is not None and name in keys:
                cache[name] = (keys[name], img, dict(meta[name]), images[name])
        meta[name].setdefault("available", True)
    return ViewBundle(int(result.index), float(result.timestamp), images, jsonable(meta), pictures)


def colour_bar_png(width: int = 256, height: int = 1) -> bytes:
    """The disparity and depth pictures' colour map (turbo) as a left-to-right ramp, PNG."""
    ramp = np.tile(np.arange(256, dtype=np.uint8)[None, :], (height, 1))
    img = cv2.applyColorMap(ramp, cv2.COLORMAP_TURBO)
    if width != 256:
        img = cv2.resize(img, (width, height), interpolation=cv2.INTER_LINEAR)
    return _encode(img, _PNG, 0)


def snapshot_png(bundle: ViewBundle, *, tile_height: int = 240) -> bytes:
    """Every view of ``bundle`` side by side in rows of four, each titled, one PNG."""
    tiles = []
    for name in VIEWS:
        img = bundle.pictures.get(name)
        if img is None:
            continue
        h, w = img.shape[:2]
        tile = cv2.resize(img, (max(1, round(w * tile_height / h)), tile_height), interpolation=cv2.INTER_AREA)
        band = np.full((24, tile.shape[1], 3), 255, np.uint8)
        cv2.putText(band, name, (6, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
        tiles.append(np.vstack([band, tile]))
    rows = []
    for k in range(0, len(tiles), 4):
        row = tiles[k : k + 4]
        rows.append(np.hstack(row))
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=255) for r in rows]
    return _encode(np.vstack(rows), _PNG, 0)
