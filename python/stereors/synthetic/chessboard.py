"""Chessboard calibration views with known intrinsics, lens distortion and extrinsics.

A 9 x 6 inner-corner board (10 x 7 squares on a white margin) is shown at ``n`` seeded poses
to a stereo pair that is *not* rectified: each camera has its own K (pixels) and
distortion D (OpenCV's k1, k2, p1, p2, k3), and the right camera is turned by a small R and
shifted by T (metres) from the left one, in cv2.stereoCalibrate's convention
X_right = R X_left + T. The world frame is the left camera's (x right, y down, z forward).

Distortion is rendered by ray casting an ideal pinhole view on a canvas large enough for the
undistorted field of view, then resampling it at each distorted pixel's ideal position
(cv2.undistortPoints, iterated to 1e-12).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from ..kernels.validate import integer, positive_finite
from .camera import SEED000_BASELINE, SEED000_FOCAL_PX
from .primitives import Rectangle
from .render import render_view
from .scene import Scene, SceneObject
from .textures import CheckerTexture, Material

__all__ = ["ChessboardViews", "chessboard_views", "PATTERN_SIZE"]

PATTERN_SIZE = (9, 6)  # inner corners (columns, rows), as cv2.findChessboardCorners wants
_MAX_POSE_TRIES = 500
_MARGIN_PX = 6.0
_UNDISTORT = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)


@dataclass(frozen=True)
class ChessboardViews:
    """Calibration views and the truth a calibration should recover.

    Attributes
    ----------
    left, right : tuple of numpy.ndarray
        uint8 (H, W) gray images, one pair per board pose.
    K1, D1, K2, D2 : numpy.ndarray
        True camera matrices (3x3, pixels) and distortion (5,) of the left and right cameras.
    R, T : numpy.ndarray
        True rotation (3x3) and translation (3,) metres from the left to the right camera frame.
    image_size : (int, int)
        (width, height) pixels.
    pattern_size : (int, int)
        Inner corners (9, 6).
    square : float
        Square side, metres.
    object_points : numpy.ndarray
        float32 (54, 3) corner coordinates on the board, metres, row by row.
    left_corners, right_corners : numpy.ndarray
        float64 (n, 54, 2) true corner pixels in each image (same order as object_points).
    """

    left: tuple[np.ndarray, ...]
    right: tuple[np.ndarray, ...]
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    image_size: tuple[int, int]
    pattern_size: tuple[int, int]
    square: float
    object_points: np.ndarray
    left_corners: np.ndarray
    right_corners: np.ndarray

    @property
    def baseline(self) -> float:
        """Distance between the optical centres, metres."""
        return float(np.linalg.norm(self.T))


def _true_cameras(w: int, h: int) -> tuple[np.ndarray, ...]:
    f = SEED000_FOCAL_PX * w / 320.0
    k1 = np.array([[f, 0.0, (w - 1) / 2 + 0.012 * w], [0.0, f * 1.002, (h - 1) / 2 - 0.01 * h], [0.0, 0.0, 1.0]])
    k2 = np.array(
        [[f * 1.004, 0.0, (w - 1) / 2 - 0.008 * w], [0.0, f * 1.006, (h - 1) / 2 + 0.006 * h], [0.0, 0.0, 1.0]]
    )
    d1 = np.array([-0.12, 0.06, 0.0008, -0.0006, 0.0])
    d2 = np.array([-0.10, 0.04, -0.0005, 0.0007, 0.0])
    rot, _ = cv2.Rodrigues(np.array([0.004, -0.012, 0.003]))
    t = -rot @ np.array([SEED000_BASELINE, 0.0015, -0.001])
    return k1, d1, k2, d2, rot, t


def _board(centre: np.ndarray, rot: np.ndarray, square: float) -> tuple[Scene, np.ndarray, np.ndarray]:
    """The board scene, its inner corners (54, 3) and its outline corners (4, 3), metres."""
    cols, rows = PATTERN_SIZE[0] + 1, PATTERN_SIZE[1] + 1
    normal, up = rot @ np.array([0.0, 0.0, -1.0]), rot @ np.array([0.0, -1.0, 0.0])
    checks = Rectangle(
        tuple(centre),
        tuple(normal),
        cols * square,
        rows * square,
        tuple(up),
        Material((0.92, 0.92, 0.92), CheckerTexture(square, 0.92)),
    )
    # A white margin one square wide, a millimetre behind the checks.
    margin = Rectangle(
        tuple(centre - 0.001 * normal),
        tuple(normal),
        (cols + 2) * square,
        (rows + 2) * square,
        tuple(up),
        Material((0.92, 0.92, 0.92), None),
    )
    f = checks.frame
    corner0 = centre - f[0] * cols * square / 2 - f[1] * rows * square / 2
    pts = np.array(
        [
            corner0 + f[0] * (i + 1) * square + f[1] * (j + 1) * square
            for j in range(PATTERN_SIZE[1])
            for i in range(PATTERN_SIZE[0])
        ]
    )
    scene = Scene(
        (SceneObject("board", (checks, margin), "board"),), light=(0.1, -0.3, -1.0), ambient=0.75, background=0.3
    )
    return scene, pts, margin.corners


def _project(points: np.ndarray, k: np.ndarray, d: np.ndarray, rot: np.ndarray, t: np.ndarray) -> np.ndarray:
    rvec, _ = cv2.Rodrigues(rot)
    uv, _ = cv2.projectPoints(points.reshape(-1, 1, 3), rvec, t.reshape(3, 1), k, d)
    return uv.reshape(-1, 2)


@functools.lru_cache(maxsize=2)
def _ideal_positions(k_bytes: bytes, d_bytes: bytes, size: tuple[int, int]) -> np.ndarray:
    """(h, w, 2) undistorted position of every pixel of a camera (K, D as float64 bytes): the
    same for every view the camera renders, and the costly part of rendering one."""
    k = np.frombuffer(k_bytes, np.float64).reshape(3, 3)
    d = np.frombuffer(d_bytes, np.float64)
    w, h = size
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pix = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    ideal = cv2.undistortPoints(pix, k, d, P=k, criteria=_UNDISTORT).reshape(h, w, 2)
    ideal.flags.writeable = False
    return ideal


def _render_distorted(
    scene: Scene,
    k: np.ndarray,
    d: np.ndarray,
    cam_to_world: np.ndarray,
    origin: np.ndarray,
    size: tuple[int, int],
    supersample: int,
) -> np.ndarray:
    ideal = _ideal_positions(
        np.ascontiguousarray(k, np.float64).tobytes(), np.ascontiguousarray(d, np.float64).ravel().tobytes(), size
    )
    lo = np.floor(ideal.reshape(-1, 2).min(axis=0)) - 2
    hi = np.ceil(ideal.reshape(-1, 2).max(axis=0)) + 2
    cw, ch = int(hi[0] - lo[0]) + 1, int(hi[1] - lo[1]) + 1
    view = render_view(
        scene,
        cam_to_world,
        origin,
        fx=k[0, 0],
        fy=k[1, 1],
        cx=k[0, 2] - lo[0],
        cy=k[1, 2] - lo[1],
        width=cw,
        height=ch,
        supersample=supersample,
    )
    maps = (ideal - lo).astype(np.float32)
    colour = cv2.remap(view.colour, maps[..., 0], maps[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    bgr = np.clip(np.rint(colour * 255.0), 0, 255).astype(np.uint8)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)


def chessboard_views(
    n: int = 12,
    *,
    width: int = 320,
    height: int = 240,
    seed: int = 0,
    square: float = 0.025,
    supersample: int = 4,
) -> ChessboardViews:
    """``n`` stereo views (n >= 1) of a 9 x 6 chessboard of ``square``-metre squares.

    The board is 0.4 to 0.75 m from the left camera (for 25 mm squares; poses scale with
    ``square``), tilted up to about 25 degrees, and always wholly inside both images.
    """
    count = integer(n, "n")
    if count < 1:
        raise ValueError(f"n must be at least 1 view, got {count}")
    w, h = integer(width, "width"), integer(height, "height")
    if w < 64 or h < 48:
        raise ValueError(f"width x height must be at least 64 x 48 pixels for a readable board, got {w} x {h}")
    sq = positive_finite(square, "square")
    seed_v = integer(seed, "seed")
    if seed_v < 0:
        raise ValueError(f"seed must be >= 0, got {seed_v}")
    k1, d1, k2, d2, rot, t = _true_cameras(w, h)
    right_to_world, right_origin = rot.T, -rot.T @ t
    rng = np.random.default_rng(seed_v)
    lefts, rights, lc, rc = [], [], [], []
    scale = sq / 0.025
    for _ in range(count):
        for _try in range(_MAX_POSE_TRIES):
            tilt = rng.uniform([-0.45, -0.45, -0.3], [0.45, 0.45, 0.3])
            board_rot, _ = cv2.Rodrigues(tilt)
            z = rng.uniform(0.4, 0.75) * scale
            centre = np.array([rng.uniform(-0.3, 0.3) * z, rng.uniform(-0.25, 0.25) * z, z])
            scene, corners, outline = _board(centre, board_rot, sq)
            ok = True
            for k, d, r_, t_ in ((k1, d1, np.eye(3), np.zeros(3)), (k2, d2, rot, t)):
                uv = _project(outline, k, d, r_, t_)
                cam_z = (outline @ r_.T + t_)[:, 2]
                inside = (
                    (uv[:, 0] > _MARGIN_PX)
                    & (uv[:, 0] < w - 1 - _MARGIN_PX)
                    & (uv[:, 1] > _MARGIN_PX)
                    & (uv[:, 1] < h - 1 - _MARGIN_PX)
                )
                ok = ok and bool(np.all(inside) and np.all(cam_z > 0))
            if ok:
                break
        else:
            raise ValueError(f"square = {sq} m: no board pose fits in a {w} x {h} image")
        lefts.append(_render_distorted(scene, k1, d1, np.eye(3), np.zeros(3), (w, h), supersample))
        rights.append(_render_distorted(scene, k2, d2, right_to_world, right_origin, (w, h), supersample))
        lc.append(_project(corners, k1, d1, np.eye(3), np.zeros(3)))
        rc.append(_project(corners, k2, d2, rot, t))
    return _board_views(lefts, rights, lc, rc, (k1, d1, k2, d2, rot, t), (w, h), sq)


def _board_views(
    lefts: list, rights: list, lc: list, rc: list, rig: tuple, size: tuple[int, int], sq: float
) -> ChessboardViews:
    """The views with their truth: the rig (K1, D1, K2, D2, R, T), the board's object points
    (metres, z = 0) and the projected corners of each view (pixels)."""
    k1, d1, k2, d2, rot, t = rig
    obj = np.array([(i * sq, j * sq, 0.0) for j in range(PATTERN_SIZE[1]) for i in range(PATTERN_SIZE[0])], np.float32)
    return ChessboardViews(
        left=tuple(lefts),
        right=tuple(rights),
        K1=k1,
        D1=d1,
        K2=k2,
        D2=d2,
        R=rot,
        T=t,
        image_size=size,
        pattern_size=PATTERN_SIZE,
        square=sq,
        object_points=obj,
        left_corners=np.array(lc),
        right_corners=np.array(rc),
    )
