"""Stereo calibration accuracy over random board sets (``synthetic.random_board_views``).

For each seed and image size (320x240, 640x480, 1280x720) a random distorted pair shows 18
chessboard views. ``stereors.calibration.calibrate_stereo`` calibrates it (and again with
``joint=False``: the fit with the intrinsics fixed, without the joint refinement); beside it, plain
cv2 does the same fit (each camera, then the pair with the intrinsics fixed) from corners
refined by ``cv2.cornerSubPix`` with a fixed window of half-size 2 (a 5 x 5 window), 3, 5
(11 x 11, OpenCV's samples) and 8. Per set it measures the worst focal-length error of the
four focal lengths (%), the baseline error (%), the rotation error (degrees) and the RMS
distance of the refined corners from the true ones (px); it prints the mean, 95th
percentile and worst of each over the sets, per image size.

    .venv/bin/python examples/calibration_accuracy.py                  # held-out seeds 1000-1009
    .venv/bin/python examples/calibration_accuracy.py --seeds 0 10      # the tuning seeds
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np

from stereors import synthetic
from stereors.calibration import calibrate_stereo, find_corners

FIXED_HALF_WINDOWS = (2, 3, 5, 8)
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
_CALIB = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)


def _plain_corners(image: np.ndarray, half: int) -> np.ndarray | None:
    found, raw = cv2.findChessboardCorners(
        image, (9, 6), flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    )
    if not found:
        return None
    return cv2.cornerSubPix(image, raw, (half, half), (-1, -1), _SUBPIX).reshape(-1, 2)


def _ordered(corners: np.ndarray, truth: np.ndarray) -> np.ndarray:
    # cv2 may list the board from any of its corners, either way round.
    grid = corners.reshape(6, 9, 2)
    options = [grid, grid[::-1], grid[:, ::-1], grid[::-1, ::-1]]
    return min((g.reshape(-1, 2) for g in options), key=lambda c: float(np.abs(c - truth).sum()))


def _fit(views, lefts: list, rights: list) -> tuple[np.ndarray, ...]:
    objects = [views.object_points] * len(lefts)
    size = views.image_size
    _, k1, d1, _, _ = cv2.calibrateCamera(objects, lefts, size, None, None, criteria=_CALIB)
    _, k2, d2, _, _ = cv2.calibrateCamera(objects, rights, size, None, None, criteria=_CALIB)
    _, k1, d1, k2, d2, r, t, _, _ = cv2.stereoCalibrate(
        objects, lefts, rights, k1, d1, k2, d2, size, flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CALIB
    )
    return k1, k2, r, t


def _errors(views, k1: np.ndarray, k2: np.ndarray, r: np.ndarray, t: np.ndarray) -> tuple[float, float, float]:
    f_err = max(abs(k[i, i] / kt[i, i] - 1) for k, kt in ((k1, views.K1), (k2, views.K2)) for i in (0, 1))
    b_err = abs(float(np.linalg.norm(t)) / views.baseline - 1)
    rot = float(np.degrees(np.linalg.norm(cv2.Rodrigues(r @ views.R.T)[0])))
    return 100 * f_err, 100 * b_err, rot


def set_figures(seed: int, size: tuple[int, int]) -> dict[str, tuple[float, float, float, float]]:
    views = synthetic.random_board_views(seed, size)
    out = {}
    calib = calibrate_stereo(
        views.left, views.right, pattern=(9, 6), square_size=views.square, drop_outliers=False, min_sharpness=0.0
    )
    fixed = calibrate_stereo(
        views.left,
        views.right,
        pattern=(9, 6),
        square_size=views.square,
        drop_outliers=False,
        min_sharpness=0.0,
        joint=False,
    )
    ours = [(find_corners(l), find_corners(r)) for l, r in zip(views.left, views.right, strict=False)]
    dev = [
        np.linalg.norm(_ordered(c, tc) - tc, axis=1)
        for pair, tl, tr in zip(ours, views.left_corners, views.right_corners, strict=False)
        for c, tc in zip(pair, (tl, tr), strict=False)
        if c is not None
    ]
    out["stereors"] = (
        *_errors(views, calib.K1, calib.K2, calib.R, calib.T),
        float(np.sqrt(np.mean(np.concatenate(dev) ** 2))),
    )
    out["joint=False"] = (*_errors(views, fixed.K1, fixed.K2, fixed.R, fixed.T), out["stereors"][3])
    for half in FIXED_HALF_WINDOWS:
        lefts, rights, dev = [], [], []
        for l, r, tl, tr in zip(views.left, views.right, views.left_corners, views.right_corners, strict=False):
            cl, cr = _plain_corners(l, half), _plain_corners(r, half)
            if cl is None or cr is None:
                continue
            cl, cr = _ordered(cl, tl), _ordered(cr, tr)
            lefts.append(cl.reshape(-1, 1, 2).astype(np.float32))
            rights.append(cr.reshape(-1, 1, 2).astype(np.float32))
            dev += [np.linalg.norm(cl - tl, axis=1), np.linalg.norm(cr - tr, axis=1)]
        out[f"cv2 win {half}"] = (
            *_errors(views, *_fit(views, lefts, rights)),
            float(np.sqrt(np.mean(np.concatenate(dev) ** 2))),
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=(1000, 1010), metavar=("FIRST", "STOP"))
    ap.add_argument("--sizes", nargs="*", default=[f"{w}x{h}" for w, h in synthetic.BOARD_SIZES])
    args = ap.parse_args()
    seeds = range(*args.seeds)
    for text in args.sizes:
        size = tuple(int(v) for v in text.split("x"))
        sets = [set_figures(s, size) for s in seeds]
        print(f"{text}: {len(sets)} board sets (seeds {seeds.start}-{seeds.stop - 1}), 18 views each")
        print(
            f"  {'corners':<12}{'f err % mean/p95/worst':>26}{'baseline err %':>24}{'rotation err deg':>26}"
            f"{'corner RMS px':>24}"
        )
        for name in sets[0]:
            cols = []
            for k in range(4):
                v = np.array([s[name][k] for s in sets])
                cols.append(f"{v.mean():7.3f} {np.percentile(v, 95):7.3f} {v.max():7.3f}")
            print(f"  {name:<12}" + "".join(f"{c:>25} " for c in cols))
        rot_ours = np.array([s["stereors"][2] for s in sets])
        rot_5 = np.array([s["cv2 win 2"][2] for s in sets])
        print(
            f"  sets where stereors' rotation is worse than cv2 with a 5x5 window: "
            f"{[s for s, a, b in zip(seeds, rot_ours, rot_5, strict=False) if a > b]}"
        )
        rms_ours = np.array([s["stereors"][3] for s in sets])
        rms_best = np.min([[s[f"cv2 win {h}"][3] for h in FIXED_HALF_WINDOWS] for s in sets], axis=1)
        print(
            f"  sets where stereors' corners are less accurate than cv2's best fixed window: "
            f"{[s for s, a, b in zip(seeds, rms_ours, rms_best, strict=False) if a > b]}"
        )


if __name__ == "__main__":
    main()
