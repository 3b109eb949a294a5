"""Ready-made scenes with known answers, one per seed paper (metres, radians, pixels).

Each function returns a :class:`StereoFrame` (``turret_sweep`` a tuple of them), is
deterministic for a given ``seed`` (the seed picks the textures and the sensor noise, never
the geometry, so the truth is the same for every seed) and renders at ``width`` x
``height`` = 320 x 240 by default through the GED paper's rig (f = 428 px at 320 px wide, B = 7 cm).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..kernels.validate import integer, positive_finite, real
from ..rig import StereoRig
from .camera import StereoCamera, rig_with_fov, seed000_rig
from .frame import StereoFrame
from .lidar import lidar_scan, obstacle_footprint
from .primitives import Box, Cylinder, Disc, Plane, Rectangle
from .render import DEFAULT_SUPERSAMPLE, render_stereo
from .scene import Scene, SceneObject
from .textures import Material, NoiseTexture

__all__ = ["plane_at", "room_with_obstacles", "table_above_lidar", "gap", "blobs", "turret_sweep", "ROOM_BOUNDS"]

# The living room of "Grid-Edge-Depth Map Building": 5 m long, 3 m wide (x from -1.5 to 3.5 m, y from -1.5 to 1.5 m).
ROOM_BOUNDS = (-1.5, 3.5, -1.5, 1.5)
_WALL_HEIGHT = 2.5
CHAIR_SIZE = (0.40, 0.20, 0.45)  # "Grid-Edge-Depth Map Building": side chairs 40 cm deep, 20 cm wide
TABLE_SIZE = (0.40, 0.30, 0.30)  # "Grid-Edge-Depth Map Building": folding tables 30 x 40 cm, 30 cm high
# (name, size, x, y, yaw) of the room's obstacles: five ahead, 1.1 to 2.9 m from the camera
# (the GED paper measured 63 to 200 cm), none hidden behind another, and three beside and behind
# the robot for the turret.
_ROOM_OBSTACLES = (
    ("table 1", TABLE_SIZE, 1.3, 0.0, 0.0),
    ("chair 1", CHAIR_SIZE, 1.5, 0.35, 0.0),
    ("table 2", TABLE_SIZE, 2.0, -0.4, 0.3),
    ("chair 2", CHAIR_SIZE, 2.9, -0.65, -0.4),
    ("chair 3", CHAIR_SIZE, 3.1, 0.05, 0.2),
    ("table 3", TABLE_SIZE, 0.2, 1.0, 0.5),
    ("chair 4", CHAIR_SIZE, -0.9, -0.4, 0.0),
    ("chair 5", CHAIR_SIZE, 0.3, -1.05, 1.2),
)
_SEED001_HEIGHT = 0.255  # camera above the platforms, metres
_SEED001_PITCH = math.radians(5.0)


class _Textures:
    """Hands out noise textures with distinct seeds, so no two surfaces share a pattern."""

    def __init__(self, seed: int, scale: float) -> None:
        self.next = integer(seed, "seed") * 1000
        if self.next < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self.scale = scale

    def material(
        self, colour: tuple[float, float, float], *, scale: float | None = None, contrast: float = 0.8
    ) -> Material:
        self.next += 1
        return Material(colour, NoiseTexture(scale or self.scale, contrast, self.next))


def _frame_options(width: Any, height: Any, rig: Any, default: Any = seed000_rig) -> StereoRig:
    if rig is not None:
        if not isinstance(rig, StereoRig):
            raise TypeError(f"rig must be a stereors.StereoRig or None, got {type(rig).__name__}")
        return rig
    return default(width, height)


def _render(scene: Scene, camera: StereoCamera, opts: dict[str, Any], truth: dict[str, Any]) -> StereoFrame:
    return render_stereo(scene, camera, truth=truth, **opts)


def plane_at(
    distance: float = 1.5,
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> StereoFrame:
    """A textured fronto-parallel plane filling the view at ``distance`` metres: the true
    disparity is f * B / distance on every pixel (``truth["disparity"]``).

    Examples
    --------
    >>> frame = plane_at(2.0)
    >>> round(frame.truth["disparity"], 4), round(float(frame.disparity[120, 160]), 4)
    (14.98, 14.98)
    """
    z = positive_finite(distance, "distance")
    r = _frame_options(width, height, rig)
    # Finest texture octave about 2 px at this distance: sharp but matchable.
    tex = _Textures(seed, 8.0 * z / r.focal_px)
    wall = Plane((z, 0.0, 0.0), (-1.0, 0.0, 0.0), tex.material((0.55, 0.6, 0.65), contrast=1.0))
    scene = Scene((SceneObject("plane", (wall,), "wall"),), light=(-1.0, 0.0, 0.0))
    camera = StereoCamera(r, camera_height=1.0)
    truth = {"distance": z, "disparity": r.focal_px * r.baseline / z}
    return _render(scene, camera, dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed), truth)


def _room_objects(tex: _Textures) -> list[SceneObject]:
    x0, x1, y0, y1 = ROOM_BOUNDS
    hz = _WALL_HEIGHT / 2
    floor = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tex.material((0.45, 0.55, 0.62)))
    walls = [
        (
            "back wall",
            Rectangle((x1, 0.0, hz), (-1, 0, 0), y1 - y0 + 0.2, _WALL_HEIGHT, material=tex.material((0.75, 0.72, 0.7))),
        ),
        (
            "front wall",
            Rectangle((x0, 0.0, hz), (1, 0, 0), y1 - y0 + 0.2, _WALL_HEIGHT, material=tex.material((0.7, 0.75, 0.72))),
        ),
        (
            "left wall",
            Rectangle(
                ((x0 + x1) / 2, y1, hz),
                (0, -1, 0),
                x1 - x0 + 0.2,
                _WALL_HEIGHT,
                material=tex.material((0.72, 0.7, 0.78)),
            ),
        ),
        (
            "right wall",
            Rectangle(
                ((x0 + x1) / 2, y0, hz),
                (0, 1, 0),
                x1 - x0 + 0.2,
                _WALL_HEIGHT,
                material=tex.material((0.68, 0.74, 0.7)),
            ),
        ),
    ]
    objs = [SceneObject("floor", (floor,), "floor")] + [SceneObject(n, (w,), "wall") for n, w in walls]
    for name, size, x, y, yaw in _ROOM_OBSTACLES:
        colour = (0.35, 0.45, 0.75) if name.startswith("chair") else (0.3, 0.6, 0.45)
        objs.append(SceneObject(name, (Box.on_floor(x, y, size, yaw=yaw, material=tex.material(colour, scale=0.03)),)))
    return objs


def _room_camera(rig: StereoRig, yaw: float = 0.0) -> StereoCamera:
    return StereoCamera(rig, x=0.0, y=0.0, camera_height=0.3, pitch=math.radians(3.0), yaw=yaw)


def room_with_obstacles(
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> StereoFrame:
    """The living room of "Grid-Edge-Depth Map Building": a 5 x 3 m room (``ROOM_BOUNDS``) with side chairs (40 x 20 cm,
    45 cm high) and folding tables (40 x 30 cm, 30 cm high) at known places, seen by a robot
    at (0, 0) with its camera 30 cm above the floor, tilted down 3 degrees, looking along +x.

    ``frame.objects`` gives each object's place and nearest depth; ``truth["obstacles"]``
    lists the obstacle names.
    """
    r = _frame_options(width, height, rig)
    objs = _room_objects(_Textures(seed, 0.04))
    truth = {"room_bounds": ROOM_BOUNDS, "obstacles": [o.name for o in objs if o.kind == "obstacle"]}
    opts = dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed)
    return _render(Scene(tuple(objs)), _room_camera(r), opts, truth)


def turret_sweep(
    angles: Sequence[float] = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2),
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> tuple[StereoFrame, ...]:
    """The 360-degree turret of "Terrain Mapping System": the room of :func:`room_with_obstacles` seen from the same
    place at each turret yaw in ``angles`` (radians, counter-clockwise from +x); each frame's
    ``truth["yaw"]`` is its angle."""
    if isinstance(angles, (str, bytes)) or not isinstance(angles, Sequence | np.ndarray):
        raise TypeError(f"angles must be a sequence of yaw angles in radians, got {type(angles).__name__}")
    yaws = [real(a, "angles") for a in angles]
    if not yaws:
        raise ValueError("angles must hold at least one yaw angle")
    if not all(math.isfinite(a) for a in yaws):
        raise ValueError(f"angles must be finite, got {yaws}")
    r = _frame_options(width, height, rig)
    scene = Scene(tuple(_room_objects(_Textures(seed, 0.04))))
    opts = dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed)
    return tuple(_render(scene, _room_camera(r, yaw), opts, {"yaw": yaw, "room_bounds": ROOM_BOUNDS}) for yaw in yaws)


def _table(tex: _Textures, name: str, x: float, y: float, size: tuple[float, float], top: float) -> SceneObject:
    wood = tex.material((0.3, 0.45, 0.6), scale=0.03)
    parts: list[Box | Cylinder] = [Box((x, y, top - 0.02), (size[0], size[1], 0.04), material=wood)]
    leg = 0.025
    for sx in (-1, 1):
        for sy in (-1, 1):
            base = (x + sx * (size[0] / 2 - 0.06), y + sy * (size[1] / 2 - 0.06), 0.0)
            parts.append(Cylinder(base, leg, top - 0.04, tex.material((0.25, 0.25, 0.3), scale=0.02)))
    return SceneObject(name, tuple(parts))


def _chair(tex: _Textures, name: str, x: float, y: float, yaw: float) -> SceneObject:
    seat = tex.material((0.55, 0.35, 0.3), scale=0.03)
    c, s = math.cos(yaw), math.sin(yaw)
    at = lambda dx, dy: (x + c * dx - s * dy, y + s * dx + c * dy)  # noqa: E731 - chair-local to world
    parts: list[Box | Cylinder] = [Box((*at(0, 0), 0.43), (0.42, 0.42, 0.04), yaw, seat)]
    parts.append(Box((*at(-0.19, 0), 0.7), (0.04, 0.42, 0.5), yaw, seat))
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(
                Cylinder((*at(sx * 0.17, sy * 0.17), 0.0), 0.015, 0.41, tex.material((0.2, 0.2, 0.2), scale=0.02))
            )
    return SceneObject(name, tuple(parts))


def table_above_lidar(
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    lidar_height: float = 0.2,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> StereoFrame:
    """Vyroubalová's chair and table scenes: a 1.2 x 0.8 m table (top 75 cm up) and a chair (seat
    45 cm up) in the room; a 2D LIDAR at ``lidar_height`` metres on the robot sees only their
    legs, the camera (50 cm up, tilted down 2 degrees) sees the whole furniture.

    ``truth`` holds ``lidar`` (a :class:`LidarScan` from the robot's pose, 360 degrees at 0.5
    degree steps, 10 m), ``footprint`` (every obstacle's floor projection, 5 cm cells) and
    ``lidar_footprint`` (only what cuts the LIDAR plane), both :class:`Footprint` grids over
    ``ROOM_BOUNDS``, and ``lidar_height``.
    """
    r = _frame_options(width, height, rig)
    lh = positive_finite(lidar_height, "lidar_height")
    if lh >= 0.41:
        raise ValueError(f"lidar_height must be below the chair seat (0.41 m) to pass under it, got {lh}")
    tex = _Textures(seed, 0.04)
    objs = _room_objects(tex)[:5]  # floor and walls
    objs += [_table(tex, "table", 2.2, -0.1, (1.2, 0.8), 0.75), _chair(tex, "chair", 1.5, 0.6, -0.5)]
    scene = Scene(tuple(objs))
    camera = StereoCamera(r, camera_height=0.5, pitch=math.radians(2.0))
    truth = {
        "lidar_height": lh,
        "lidar": lidar_scan(scene, (0.0, 0.0, 0.0), height=lh),
        "footprint": obstacle_footprint(scene, ROOM_BOUNDS),
        "lidar_footprint": obstacle_footprint(scene, ROOM_BOUNDS, z_min=lh, z_max=lh),
        "room_bounds": ROOM_BOUNDS,
    }
    opts = dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed)
    return _render(scene, camera, opts, truth)


def gap(
    width: float = 0.22,
    near_edge: float = 0.27,
    *,
    image_width: int = 320,
    image_height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> StereoFrame:
    """The gap of "Stereo vision in modular robots": two platforms with a ``width``-metre gap whose near edge is
    ``near_edge`` metres ahead, seen by a camera 25.5 cm above them tilted down 5 degrees.

    Here ``width`` is the gap's, so the image size is ``image_width`` x ``image_height``
    pixels. The default rig has a 90-degree vertical field of view (f = 120 px at 240 px
    high, B = 7 cm) so the near edge, 43 degrees below the horizon at 27 cm, is in view.
    ``truth`` gives ``gap_width``, ``near_edge`` and ``far_edge`` (horizontal distances from
    the camera, m), ``near_edge_range`` / ``far_edge_range`` (Euclidean from the left camera,
    m) and ``near_edge_row`` / ``far_edge_row`` (left-image row of each edge at the centre
    column).
    """
    gw = positive_finite(width, "width")
    ne = positive_finite(near_edge, "near_edge")
    r = _frame_options(image_width, image_height, rig, lambda w, h: rig_with_fov(w, h, math.radians(90.0)))
    tex = _Textures(seed, 0.05)
    top = 0.3  # platform height above the gap's floor
    far_len, side = 3.0, 6.0
    near = Box(((ne - 1.0) / 2, 0.0, top / 2), (ne + 1.0, side, top), material=tex.material((0.5, 0.6, 0.7)))
    far = Box((ne + gw + far_len / 2, 0.0, top / 2), (far_len, side, top), material=tex.material((0.6, 0.55, 0.5)))
    bottom = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), tex.material((0.3, 0.3, 0.35)))
    back = Plane((ne + gw + far_len, 0.0, 0.0), (-1.0, 0.0, 0.0), tex.material((0.7, 0.7, 0.7), scale=0.12))
    scene = Scene(
        (
            SceneObject("near platform", (near,), "platform"),
            SceneObject("far platform", (far,), "platform"),
            SceneObject("gap floor", (bottom,), "floor"),
            SceneObject("back wall", (back,), "wall"),
        )
    )
    camera = StereoCamera(r, camera_height=top + _SEED001_HEIGHT, pitch=_SEED001_PITCH)
    left = camera.left_origin
    edges = np.array([[ne, left[1], top], [ne + gw, left[1], top]])
    _, rows, _ = camera.project_left(edges)
    truth = {
        "gap_width": gw,
        "near_edge": ne,
        "far_edge": ne + gw,
        "near_edge_range": float(np.linalg.norm(edges[0] - left)),
        "far_edge_range": float(np.linalg.norm(edges[1] - left)),
        "near_edge_row": float(rows[0]),
        "far_edge_row": float(rows[1]),
        "camera_above_platform": _SEED001_HEIGHT,
        "pitch": _SEED001_PITCH,
    }
    opts = dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed)
    return _render(scene, camera, opts, truth)


# (name, shape, size in metres, x ahead, y left, z up) of Arunakumari et al.'s bright objects.
_BLOBS = (
    ("disc 1", "disc", 0.05, 0.8, 0.2, 0.36),
    ("disc 2", "disc", 0.08, 1.4, -0.25, 0.2),
    ("square", "square", 0.12, 1.1, 0.0, 0.45),
    ("disc 3", "disc", 0.1, 2.0, 0.3, 0.15),
)


def blobs(
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    seed: int = 0,
    supersample: int = DEFAULT_SUPERSAMPLE,
    noise: float = 0.0,
    right_gain: float = 1.0,
) -> StereoFrame:
    """Arunakumari et al.'s bright objects on a dark background: glowing discs (radius in metres) and a
    square (side in metres) facing the camera at known distances, before a dark wall at 3 m.

    ``truth["blobs"]`` lists, per blob: ``name``, ``shape``, ``size`` (radius or side, m),
    ``centre`` (world, m), ``depth`` (left camera z, m), ``disparity`` (px) and the
    centroid pixels ``left_xy`` and ``right_xy``.
    """
    r = _frame_options(width, height, rig)
    dark = Material((0.06, 0.06, 0.07), None)
    glow = Material((1.0, 1.0, 1.0), None, emissive=True)
    objs = [
        SceneObject("wall", (Plane((3.0, 0.0, 0.0), (-1.0, 0.0, 0.0), dark),), "wall"),
        SceneObject("floor", (Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), dark),), "floor"),
    ]
    camera = StereoCamera(r, camera_height=0.3)
    listed = []
    for name, shape, size, x, y, z in _BLOBS:
        part = (
            Disc((x, y, z), (-1.0, 0.0, 0.0), size, glow)
            if shape == "disc"
            else Rectangle((x, y, z), (-1.0, 0.0, 0.0), size, size, material=glow)
        )
        objs.append(SceneObject(name, (part,), "blob"))
        u, v, depth = camera.project_left(np.array([x, y, z]))
        d = r.focal_px * r.baseline / float(depth[0])
        listed.append(
            {
                "name": name,
                "shape": shape,
                "size": size,
                "centre": (x, y, z),
                "depth": float(depth[0]),
                "disparity": d,
                "left_xy": (float(u[0]), float(v[0])),
                "right_xy": (float(u[0]) - d, float(v[0])),
            }
        )
    opts = dict(supersample=supersample, noise=noise, right_gain=right_gain, seed=seed)
    return _render(Scene(tuple(objs), ambient=1.0), camera, opts, {"blobs": listed})
