"""Seeded random scenes for accuracy measurements on scenes nobody tuned on.

Each function draws a whole scene from one integer seed (numpy's PCG64), so a seed names a
scene for ever: :func:`random_room` (seed 000's obstacle map: a room of random size with
random boxes and cylinders, textures from strong to nearly uniform), :func:`random_table`
(seed 002's fusion: a table whose top the LIDAR passes under) and :func:`random_board_views`
(calibration: a random distorted stereo pair and chessboard views at 320x240, 640x480 or
1280x720). The camera pose, sensor noise and right-camera gain are drawn too; what was drawn
is in ``frame.truth`` (rooms, tables) or the returned views (boards). Metres, radians, pixels.

Keep the seeds you tune on apart from the seeds you report: the example scripts report
seeds from 1000 up, the tests use a handful below 100.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np

from ..kernels.validate import integer
from ..rig import StereoRig
from .camera import StereoCamera, seed000_rig
from .chessboard import PATTERN_SIZE, ChessboardViews, _board, _board_views, _project, _render_distorted
from .frame import StereoFrame
from .lidar import lidar_scan, obstacle_footprint
from .primitives import Box, Cylinder, Plane, Rectangle
from .render import DEFAULT_SUPERSAMPLE, render_stereo
from .scene import Scene, SceneObject
from .textures import Material, NoiseTexture

__all__ = ["random_room", "random_table", "random_board_views", "BOARD_SIZES", "WEAK_CONTRAST"]

# Image sizes (width, height) of the calibration views.
BOARD_SIZES = ((320, 240), (640, 480), (1280, 720))
# Obstacles whose texture contrast is below this count as "nearly uniform" in the truth.
WEAK_CONTRAST = 0.08
_WALL_HEIGHT = 2.5
_MIN_OBSTACLE_DEPTH = 0.75  # nearest face ahead of the camera, metres (f B / 48 = 0.62 m)
_MAX_TRIES = 200
# Least height of a tabletop's underside above the camera, metres: a camera level with the
# top sees only its front edge, and nothing can map the cells behind that edge.
_UNDERSIDE_CLEARANCE = 0.05


def _seed(seed: Any) -> int:
    s = integer(seed, "seed")
    if not 0 <= s < 2**31:
        raise ValueError(f"seed must be an integer in [0, 2**31), got {s}")
    return s


def _grey(colour: tuple[float, float, float]) -> float:
    b, g, r = colour
    return 0.114 * b + 0.587 * g + 0.299 * r


class _Draw:
    """The seeded generator and the texture seeds it hands out (no two surfaces alike)."""

    def __init__(self, seed: int, salt: int) -> None:
        self.rng = np.random.default_rng([seed, salt])
        self.next_texture = seed * 1000 + salt * 100_000_000

    def colour(self, lo: float = 0.2, hi: float = 0.85) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.rng.uniform(lo, hi, 3))  # type: ignore[return-value]

    def material(self, colour: tuple[float, float, float], contrast: float, scale: float) -> Material:
        self.next_texture += 1
        return Material(colour, NoiseTexture(scale, contrast, self.next_texture % 2**52))

    def contrast(self) -> float:
        # A third of the surfaces nearly uniform, the rest log-uniform from weak to strong.
        if self.rng.random() < 1 / 3:
            return float(self.rng.uniform(0.0, WEAK_CONTRAST))
        return float(math.exp(self.rng.uniform(math.log(WEAK_CONTRAST), math.log(1.0))))

    def sensor(self) -> dict[str, float]:
        return {"noise": float(self.rng.uniform(0.5, 3.0)), "right_gain": float(self.rng.uniform(0.9, 1.1))}


def _room_shell(draw: _Draw, bounds: tuple[float, float, float, float]) -> list[SceneObject]:
    x0, x1, y0, y1 = bounds
    rng = draw.rng
    hz = _WALL_HEIGHT / 2
    floor_colour = draw.colour(0.3, 0.7)
    floor = Plane(
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 1.0),
        draw.material(floor_colour, float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.02, 0.08))),
    )
    walls = (
        ("back wall", ((x1, (y0 + y1) / 2, hz), (-1, 0, 0), y1 - y0 + 0.2)),
        ("front wall", ((x0, (y0 + y1) / 2, hz), (1, 0, 0), y1 - y0 + 0.2)),
        ("left wall", (((x0 + x1) / 2, y1, hz), (0, -1, 0), x1 - x0 + 0.2)),
        ("right wall", (((x0 + x1) / 2, y0, hz), (0, 1, 0), x1 - x0 + 0.2)),
    )
    objs = [SceneObject("floor", (floor,), "floor")]
    for name, (centre, normal, span) in walls:
        m = draw.material(draw.colour(0.45, 0.85), float(rng.uniform(0.2, 1.0)), float(rng.uniform(0.03, 0.12)))
        objs.append(SceneObject(name, (Rectangle(centre, normal, span, _WALL_HEIGHT, material=m),), "wall"))
    return objs


def _obstacle_material(draw: _Draw, floor: Material) -> tuple[Material, float]:
    # The face may carry almost no texture, but its outline must show against the floor: a
    # grey level at least 0.1 from the floor's (a shape a person can see).
    contrast = draw.contrast()
    for _ in range(_MAX_TRIES):
        colour = draw.colour(0.1, 0.9)
        if abs(_grey(colour) - _grey(floor.colour)) >= 0.1:
            break
    return draw.material(colour, contrast, float(draw.rng.uniform(0.01, 0.06))), contrast


def _camera_pose(draw: _Draw, height: tuple[float, float], pitch_deg: tuple[float, float]) -> dict[str, float]:
    rng = draw.rng
    return {
        "camera_height": float(rng.uniform(*height)),
        "pitch": math.radians(float(rng.uniform(*pitch_deg))),
        "roll": math.radians(float(rng.uniform(-2.0, 2.0))),
    }


def random_room(
    seed: int,
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    supersample: int = DEFAULT_SUPERSAMPLE,
) -> StereoFrame:
    """A random room with random obstacles, seen by a randomly mounted stereo camera.

    The room reaches 3 to 6 m ahead of the robot (which stands at the origin looking along +x)
    and 1.2 to 2.5 m to each side. It holds 2 to 7 obstacles on the floor: boxes (0.15 to
    0.6 m long and wide, 0.15 to 0.9 m high, any yaw) and cylinders (radius 0.05 to 0.25 m),
    0.75 m or more ahead of the camera, not overlapping. Each obstacle's texture contrast
    is drawn from 0 (a uniform face) to 1; a third are below :data:`WEAK_CONTRAST`. The
    camera is 0.2 to 0.6 m above the floor, pitched down -2 to 10 degrees and rolled up to 2
    degrees; sensor noise 0.5 to 3 grey levels, right-camera gain 0.9 to 1.1.

    Parameters
    ----------
    seed : int
        Names the scene (0 <= seed < 2**31).
    width, height : int
        Image size, pixels, for seed 000's rig (f = 428 px at 320 wide, B = 7 cm).
    rig : StereoRig, optional
        Another rectified rig instead.
    supersample : int
        Rays per pixel along each axis.

    Returns
    -------
    StereoFrame
        ``truth`` holds ``seed``, ``room_bounds`` (x0, x1, y0, y1), ``obstacles`` (names),
        ``weak_texture`` (names of obstacles with contrast below :data:`WEAK_CONTRAST`),
        ``contrast`` (name -> contrast), ``camera_height`` (of the left optical centre,
        which a roll lifts or lowers by up to B/2 sin(roll)), ``pitch`` and ``roll``.

    Examples
    --------
    >>> frame = random_room(3)
    >>> frame.left.shape, 2 <= len(frame.truth["obstacles"]) <= 7
    ((240, 320), True)
    """
    s = _seed(seed)
    r = rig if rig is not None else seed000_rig(width, height)
    if not isinstance(r, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig or None, got {type(r).__name__}")
    draw = _Draw(s, 1)
    rng = draw.rng
    bounds = (
        -float(rng.uniform(0.5, 1.5)),
        float(rng.uniform(3.0, 6.0)),
        -float(rng.uniform(1.2, 2.5)),
        float(rng.uniform(1.2, 2.5)),
    )
    pose = _camera_pose(draw, (0.2, 0.6), (-2.0, 10.0))
    objs = _room_shell(draw, bounds)
    floor_material = objs[0].parts[0].material
    placed: list[tuple[float, float, float]] = []  # (x, y, footprint radius)
    contrasts: dict[str, float] = {}
    for i in range(int(rng.integers(2, 8))):
        for _ in range(_MAX_TRIES):
            cylinder = rng.random() < 0.3
            if cylinder:
                radius = float(rng.uniform(0.05, 0.25))
                reach = radius
            else:
                length, wide = (float(v) for v in rng.uniform(0.15, 0.6, 2))
                reach = 0.5 * math.hypot(length, wide)
            h = float(rng.uniform(0.15, 0.9))
            x = float(rng.uniform(_MIN_OBSTACLE_DEPTH + reach, bounds[1] - reach - 0.05))
            y = float(rng.uniform(bounds[2] + reach + 0.05, bounds[3] - reach - 0.05))
            if x - reach < _MIN_OBSTACLE_DEPTH or x > bounds[1] - reach:
                continue
            if all(math.hypot(x - px, y - py) > reach + pr + 0.05 for px, py, pr in placed):
                break
        else:
            continue
        material, contrast = _obstacle_material(draw, floor_material)
        name = f"obstacle {i + 1}"
        if cylinder:
            part: Box | Cylinder = Cylinder((x, y, 0.0), radius, h, material)
        else:
            part = Box.on_floor(x, y, (length, wide, h), yaw=float(rng.uniform(0, math.pi)), material=material)
        objs.append(SceneObject(name, (part,)))
        placed.append((x, y, reach))
        contrasts[name] = contrast
    camera = StereoCamera(r, camera_height=pose["camera_height"], pitch=pose["pitch"], roll=pose["roll"])
    pose["camera_height"] = float(camera.left_origin[2])  # what the ground plane of the left view sees
    truth = {
        "seed": s,
        "room_bounds": bounds,
        "obstacles": list(contrasts),
        "weak_texture": [n for n, c in contrasts.items() if c < WEAK_CONTRAST],
        "contrast": contrasts,
        **pose,
    }
    return render_stereo(Scene(tuple(objs)), camera, supersample=supersample, seed=s, truth=truth, **draw.sensor())


def _table(
    draw: _Draw, x: float, y: float, size: tuple[float, float], top_thick: tuple[float, float], yaw: float
) -> SceneObject:
    rng = draw.rng
    top, thick = top_thick
    wood = draw.material(draw.colour(0.15, 0.8), draw.contrast(), float(rng.uniform(0.01, 0.05)))
    parts: list[Box | Cylinder] = [Box((x, y, top - thick / 2), (size[0], size[1], thick), yaw, wood)]
    leg_r = float(rng.uniform(0.015, 0.035))
    inset = float(rng.uniform(0.04, 0.1))
    c, s = math.cos(yaw), math.sin(yaw)
    legs = draw.material(draw.colour(0.1, 0.6), float(rng.uniform(0.2, 0.8)), 0.02)
    for sx in (-1, 1):
        for sy in (-1, 1):
            dx, dy = sx * (size[0] / 2 - inset), sy * (size[1] / 2 - inset)
            parts.append(Cylinder((x + c * dx - s * dy, y + s * dx + c * dy, 0.0), leg_r, top - thick, legs))
    return SceneObject("table", tuple(parts))


def random_table(
    seed: int,
    *,
    width: int = 320,
    height: int = 240,
    rig: StereoRig | None = None,
    lidar_height: float = 0.2,
    supersample: int = DEFAULT_SUPERSAMPLE,
) -> StereoFrame:
    """A random table above a 2D LIDAR's plane (seed 002's case), in a random room.

    The table's near edge is 1.0 to 2.0 m ahead, its top 0.6 to 0.8 m up (0.02 to 0.05 m
    thick, any texture from uniform to strong), 0.5 to 1.2 m deep and 0.6 to 1.4 m wide,
    turned up to 0.5 rad, with four legs the LIDAR at ``lidar_height`` sees. The camera is
    0.2 to 0.6 m up, pitched down -2 to 10 degrees and rolled up to 2 degrees; its height,
    the top's height, thickness and distance are drawn again until the tabletop's near edge is inside
    the top of the view (2 degrees in) and its underside at least 5 cm above the camera (a
    camera pitched further down sees no table above its own height, and one level with the
    top sees only its front edge): steep pitches come with cameras close below the top.
    Sensor noise 0.5 to 3 grey levels, right-camera gain 0.9 to 1.1.

    Returns
    -------
    StereoFrame
        ``truth`` holds ``seed``, ``room_bounds``, ``lidar`` (the scan from the robot's pose,
        360 degrees at 0.5 degree steps, 10 m), ``footprint`` (every obstacle's floor
        projection, 5 cm cells), ``table`` (the table's alone), ``lidar_height``,
        ``camera_height``, ``pitch``, ``roll``, ``table_top`` and ``table_thickness``.
    """
    s = _seed(seed)
    r = rig if rig is not None else seed000_rig(width, height)
    if not isinstance(r, StereoRig):
        raise TypeError(f"rig must be a stereors.StereoRig or None, got {type(r).__name__}")
    draw = _Draw(s, 2)
    rng = draw.rng
    half_fov = math.atan(r.height / 2 / r.focal_px)
    # The pitch is drawn once (uniform over its range), the rest again until the table is in
    # view: drawing the pitch again too would leave few tables seen at a steep pitch.
    pose = _camera_pose(draw, (0.2, 0.6), (-2.0, 10.0))
    for _ in range(_MAX_TRIES * 20):
        pose["camera_height"] = float(rng.uniform(0.2, 0.6))
        top = float(rng.uniform(0.6, 0.8))
        thick = float(rng.uniform(0.02, 0.05))
        near = float(rng.uniform(1.0, 2.0))
        up = math.atan2(top - pose["camera_height"], near) + pose["pitch"]
        clear = top - thick - pose["camera_height"]
        if up < half_fov - math.radians(2.0) and clear >= _UNDERSIDE_CLEARANCE:
            break
    size = (float(rng.uniform(0.5, 1.2)), float(rng.uniform(0.6, 1.4)))
    yaw = float(rng.uniform(-0.5, 0.5))
    # The near edge of the turned top is `near` ahead: its nearest corner along x.
    half_x = 0.5 * (abs(math.cos(yaw)) * size[0] + abs(math.sin(yaw)) * size[1])
    x = near + half_x
    y = float(rng.uniform(-0.25, 0.25)) * x
    bounds = (
        -1.0,
        x + half_x + float(rng.uniform(0.5, 2.0)),
        -float(rng.uniform(1.5, 2.5)),
        float(rng.uniform(1.5, 2.5)),
    )
    objs = _room_shell(draw, bounds) + [_table(draw, x, y, size, (top, thick), yaw)]
    scene = Scene(tuple(objs))
    lidar_plane = float(lidar_height)
    camera = StereoCamera(r, camera_height=pose["camera_height"], pitch=pose["pitch"], roll=pose["roll"])
    pose["camera_height"] = float(camera.left_origin[2])
    truth = {
        "seed": s,
        "room_bounds": bounds,
        "lidar_height": lidar_plane,
        "lidar": lidar_scan(scene, (0.0, 0.0, 0.0), height=lidar_plane),
        "footprint": obstacle_footprint(scene, bounds),
        "table": obstacle_footprint(Scene((objs[-1],)), bounds),
        "table_top": top,
        "table_thickness": thick,
        **pose,
    }
    return render_stereo(scene, camera, supersample=supersample, seed=s, truth=truth, **draw.sensor())


def _random_camera(rng: np.random.Generator, w: int, h: int, f: float) -> tuple[np.ndarray, np.ndarray]:
    fx = f * float(rng.uniform(0.99, 1.01))
    k = np.array(
        [
            [fx, 0.0, (w - 1) / 2 + float(rng.uniform(-0.02, 0.02)) * w],
            [0.0, fx * float(rng.uniform(0.995, 1.005)), (h - 1) / 2 + float(rng.uniform(-0.02, 0.02)) * h],
            [0.0, 0.0, 1.0],
        ]
    )
    d = np.array(
        [rng.uniform(-0.3, 0.0), rng.uniform(-0.05, 0.15), rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3), 0.0]
    )
    return k, d


def random_board_views(
    seed: int,
    size: tuple[int, int] = (320, 240),
    *,
    n: int = 18,
    square: float = 0.025,
    supersample: int = 4,
) -> ChessboardViews:
    """``n`` stereo views of a 9 x 6 chessboard seen by a random, distorted, unrectified pair.

    Each camera has its own K (f = 1.0 to 1.5 image widths, principal point within 2 % of
    the centre) and distortion (k1 -0.3 to 0, k2 -0.05 to 0.15, p1, p2 within 0.001); the
    right one sits 5 to 12 cm to the right, turned up to about 1 degree about each axis.
    The board fills 50 to 90 % of the image width (a calibration guide's advice: fill the
    view), tilted up to about 25 degrees, wholly inside both images; each image gets 0.5 to
    2 grey levels of noise.

    Parameters
    ----------
    seed : int
        Names the set.
    size : (int, int)
        (width, height) pixels, e.g. one of :data:`BOARD_SIZES`.
    n : int
        Views (>= 1).
    square : float
        Square side, metres.
    supersample : int
        Rays per pixel along each axis of the ideal view.

    Returns
    -------
    ChessboardViews
    """
    s = _seed(seed)
    if not isinstance(size, (tuple, list)) or len(size) != 2:
        raise TypeError(f"size must be a (width, height) pair of pixels, got {size!r}")
    w, h = integer(size[0], "size[0]"), integer(size[1], "size[1]")
    if w < 64 or h < 48:
        raise ValueError(f"size must be at least 64 x 48 pixels for a readable board, got {w} x {h}")
    count = integer(n, "n")
    if count < 1:
        raise ValueError(f"n must be at least 1 view, got {count}")
    sq = float(square)
    rng = np.random.default_rng([s, 3, w, h])
    f = w * float(rng.uniform(1.0, 1.5))
    k1, d1 = _random_camera(rng, w, h, f)
    k2, d2 = _random_camera(rng, w, h, f)
    rot, _ = cv2.Rodrigues(rng.uniform(-0.018, 0.018, 3))
    baseline = float(rng.uniform(0.05, 0.12))
    t = -rot @ np.array([baseline, rng.uniform(-0.003, 0.003), rng.uniform(-0.003, 0.003)])
    board_width = (PATTERN_SIZE[0] + 3) * sq  # the checks and their white margin
    right_to_world, right_origin = rot.T, -rot.T @ t
    lefts: list[np.ndarray] = []
    rights: list[np.ndarray] = []
    lc, rc = [], []
    noise = float(rng.uniform(0.5, 2.0))
    for _ in range(count):
        for _try in range(_MAX_TRIES * 5):
            tilt = rng.uniform([-0.45, -0.45, -0.3], [0.45, 0.45, 0.3])
            board_rot, _ = cv2.Rodrigues(tilt)
            fill = float(rng.uniform(0.5, 0.9))
            z = f * board_width / (w * fill)
            # Anywhere the board still fits, so corners reach the image's distorted rim.
            free_x, free_y = max(0.0, 0.5 * w * (1 - fill)), max(0.0, 0.5 * h - 0.35 * fill * w)
            centre = np.array([rng.uniform(-1, 1) * free_x * z / f, rng.uniform(-1, 1) * free_y * z / f, z])
            scene, corners, outline = _board(centre, board_rot, sq)
            ok = True
            for k, d, r_, t_ in ((k1, d1, np.eye(3), np.zeros(3)), (k2, d2, rot, t)):
                uv = _project(outline, k, d, r_, t_)
                cam_z = (outline @ r_.T + t_)[:, 2]
                inside = (uv[:, 0] > 6) & (uv[:, 0] < w - 7) & (uv[:, 1] > 6) & (uv[:, 1] < h - 7)
                ok = ok and bool(np.all(inside) and np.all(cam_z > 0))
            if ok:
                break
        else:
            raise ValueError(f"no board pose fits in a {w} x {h} image for seed {s}")
        for images, k, d, to_world, origin in (
            (lefts, k1, d1, np.eye(3), np.zeros(3)),
            (rights, k2, d2, right_to_world, right_origin),
        ):
            clean = _render_distorted(scene, k, d, to_world, origin, (w, h), supersample).astype(np.float64)
            images.append(np.clip(np.rint(clean + rng.normal(0.0, noise, clean.shape)), 0, 255).astype(np.uint8))
        lc.append(_project(corners, k1, d1, np.eye(3), np.zeros(3)))
        rc.append(_project(corners, k2, d2, rot, t))
    return _board_views(lefts, rights, lc, rc, (k1, d1, k2, d2, rot, t), (w, h), sq)
