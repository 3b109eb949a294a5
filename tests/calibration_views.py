"""Synthetic chessboard views of a known stereo rig, for calibration tests.

Each square of the board is a polygon whose edges are sampled densely and projected with
``cv2.projectPoints`` (so lens distortion bends them as it would a real edge), filled on a
4x supersampled canvas and area-averaged down: anti-aliased edges that cornerSubPix can
locate to a small fraction of a pixel. The board sits on a white plate with a one-square
margin, in front of a mid-grey background.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SIZE = (640, 480)  # (width, height)
PATTERN = (9, 6)
SQUARE = 0.025  # metres
SUPERSAMPLE = 8
EDGE_SAMPLES = 12


@dataclass(frozen=True)
class SyntheticRig:
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray


def known_rig() -> SyntheticRig:
    """A slightly converging 6 cm rig with different, mildly distorted lenses."""
    k1 = np.array([[520.0, 0.0, 318.5], [0.0, 521.0, 242.0], [0.0, 0.0, 1.0]])
    k2 = np.array([[512.0, 0.0, 325.0], [0.0, 513.5, 236.5], [0.0, 0.0, 1.0]])
    d1 = np.array([[-0.12, 0.05, 0.0, 0.0, 0.0]])
    d2 = np.array([[-0.10, 0.03, 0.0, 0.0, 0.0]])
    r, _ = cv2.Rodrigues(np.deg2rad(np.array([0.4, -1.5, 0.3])))
    t = np.array([[-0.060], [0.0008], [0.0012]])
    return SyntheticRig(k1, d1, k2, d2, r, t)


def _square_outline(i: int, j: int) -> np.ndarray:
    """Board-frame outline (metres) of square (column i, row j), counting the outer squares from -1."""
    s = np.linspace(0.0, 1.0, EDGE_SAMPLES, endpoint=False)
    x0, y0 = i * SQUARE, j * SQUARE
    edges = [
        np.stack([x0 + s * SQUARE, np.full_like(s, y0)], 1),
        np.stack([np.full_like(s, x0 + SQUARE), y0 + s * SQUARE], 1),
        np.stack([x0 + SQUARE - s * SQUARE, np.full_like(s, y0 + SQUARE)], 1),
        np.stack([np.full_like(s, x0), y0 + SQUARE - s * SQUARE], 1),
    ]
    pts = np.concatenate(edges)
    return np.concatenate([pts, np.zeros((len(pts), 1))], 1)


def _fill(canvas: np.ndarray, outline: np.ndarray, rvec, tvec, k, d, value: int) -> None:
    img, _ = cv2.projectPoints(outline, rvec, tvec, k, d)
    # Pixel centres: low-res coordinate u sits at hi-res (u + 0.5) * s - 0.5.
    hi = (img.reshape(-1, 2) + 0.5) * SUPERSAMPLE - 0.5
    fixed = np.round(hi * 16).astype(np.int32)  # 4 fractional bits
    cv2.fillPoly(canvas, [fixed], value, lineType=cv2.LINE_8, shift=4)


def render(rvec: np.ndarray, tvec: np.ndarray, k: np.ndarray, d: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The board at pose (rvec, tvec) in one camera, uint8 gray with a little sensor noise."""
    w, h = SIZE
    canvas = np.full((h * SUPERSAMPLE, w * SUPERSAMPLE), 110, np.uint8)
    cols, rows = PATTERN
    plate = np.array([[-2, -2], [cols + 1, -2], [cols + 1, rows + 1], [-2, rows + 1]], float) * SQUARE
    dense = np.concatenate([np.linspace(plate[a], plate[(a + 1) % 4], 40, endpoint=False) for a in range(4)])
    _fill(canvas, np.concatenate([dense, np.zeros((len(dense), 1))], 1), rvec, tvec, k, d, 235)
    for j in range(-1, rows):
        for i in range(-1, cols):
            if (i + j) % 2 == 0:
                _fill(canvas, _square_outline(i, j), rvec, tvec, k, d, 25)
    image = cv2.resize(canvas, SIZE, interpolation=cv2.INTER_AREA).astype(np.float64)
    image += rng.normal(0.0, 1.0, image.shape)
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def _inside(rvec, tvec, k, d, margin: float = 12.0) -> bool:
    cols, rows = PATTERN
    plate = np.array([[-2, -2, 0], [cols + 1, -2, 0], [cols + 1, rows + 1, 0], [-2, rows + 1, 0]], float) * SQUARE
    img, _ = cv2.projectPoints(plate, rvec, tvec, k, d)
    img = img.reshape(-1, 2)
    w, h = SIZE
    return bool(np.all(img >= margin) and np.all(img[:, 0] <= w - 1 - margin) and np.all(img[:, 1] <= h - 1 - margin))


def board_poses(n: int, rig: SyntheticRig, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Board poses in the left camera frame, 0.3-0.6 m away, tilted up to ~40 degrees, spread over
    the image, each fully inside both images (drawn until ``n`` fit)."""
    cols, rows = PATTERN
    centre = np.array([(cols - 1) / 2, (rows - 1) / 2, 0.0]) * SQUARE
    poses: list[tuple[np.ndarray, np.ndarray]] = []
    while len(poses) < n:
        tilt = np.deg2rad(np.array([rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(-25, 25)]))
        r, _ = cv2.Rodrigues(tilt)
        z = rng.uniform(0.3, 0.6)
        target = np.array([rng.uniform(-0.35, 0.25) * z, rng.uniform(-0.3, 0.3) * z, z])
        t = (target - r @ centre).reshape(3, 1)  # the board centre lands on target
        rvec = cv2.Rodrigues(r)[0]
        rvec_r = cv2.Rodrigues(rig.R @ r)[0]
        if _inside(rvec, t, rig.K1, rig.D1) and _inside(rvec_r, rig.R @ t + rig.T, rig.K2, rig.D2):
            poses.append((rvec, t))
    return poses


def stereo_views(n: int = 14, seed: int = 3) -> tuple[SyntheticRig, list[np.ndarray], list[np.ndarray]]:
    """``n`` left/right views of the board seen by :func:`known_rig`."""
    rig = known_rig()
    rng = np.random.default_rng(seed)
    lefts, rights = [], []
    for rvec, tvec in board_poses(n, rig, rng):
        r_board, _ = cv2.Rodrigues(rvec)
        r_right = rig.R @ r_board
        t_right = rig.R @ tvec + rig.T
        lefts.append(render(rvec, tvec, rig.K1, rig.D1, rng))
        rights.append(render(cv2.Rodrigues(r_right)[0], t_right, rig.K2, rig.D2, rng))
    return rig, lefts, rights
