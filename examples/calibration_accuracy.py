"""Stereo calibration accuracy over random board sets (``synthetic.random_board_views``).

For each seed and image size (320x240, 640x480, 1280x720) a random distorted pair shows 18
chessboard views. Three calibrations of the same views are compared side by side:

- ``stereors``: ``stereors.calibration.calibrate_stereo`` (corners refined from the board
  lines, each camera, the pair with the intrinsics fixed, then the joint refinement);
- ``stereors edges=False``: the same with ``cv2.cornerSubPix`` corners alone (its adaptive
  window), as before the board-line refinement;
- ``cv2 5x5``: plain cv2, corners refined by ``cv2.cornerSubPix`` with a fixed 5 x 5 window
  (half-size 2), each camera calibrated, then the pair with the intrinsics fixed.

Per set it measures the worst of the four focal-length errors (%), the baseline error (%),
the rotation error (degrees, angle of R_estimated R_true^T) and the RMS distance of the
corners from the true ones (px); it prints the mean, 95th percentile and worst of each over
the sets, per image size, then the corner RMS of ``cv2.cornerSubPix`` with every fixed
half-window from 2 to 7 (the best fixed window is the bar for the corner refinement).

    .venv/bin/python examples/calibration_accuracy.py                  # held-out seeds 2000-2009
    .venv/bin/python examples/calibration_accuracy.py --seeds 0 10      # the tuning seeds
    .venv/bin/python examples/calibration_accuracy.py --sizes 1280x720 --supersample 2   # quicker
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np

from stereors import synthetic
from stereors.calibration import calibrate_stereo

FIXED_HALF_WINDOWS = (2, 3, 4, 5, 6, 7)
BARS = {"f": 0.3, "baseline": 0.5, "rotation": 0.1}  # %, %, degrees
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
_CALIB = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
_FIND = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE


def _ordered(corners: np.ndarray, truth: np.ndarray) -> np.ndarray:
    # cv2 may list the board from any of its corners, either way round.
    grid = corners.reshape(6, 9, 2)
    options = [grid, grid[::-1], grid[:, ::-1], grid[::-1, ::-1]]
    return min((g.reshape(-1, 2) for g in options), key=lambda c: float(np.abs(c - truth).sum()))


def _errors(views, k1: np.ndarray, k2: np.ndarray, r: np.ndarray, t: np.ndarray) -> tuple[float, float, float]:
    f_err = max(abs(k[i, i] / kt[i, i] - 1) for k, kt in ((k1, views.K1), (k2, views.K2)) for i in (0, 1))
    b_err = abs(float(np.linalg.norm(t)) / views.baseline - 1)
    rot = float(np.degrees(np.linalg.norm(cv2.Rodrigues(r @ views.R.T)[0])))
    return 100 * f_err, 100 * b_err, rot


def _corner_rms(found: list[np.ndarray | None], truth: np.ndarray) -> float:
    dev = [np.linalg.norm(_ordered(c, t) - t, axis=1) for c, t in zip(found, truth, strict=True) if c is not None]
    return float(np.sqrt(np.mean(np.concatenate(dev) ** 2)))


def _plain_cv2(views, half: int) -> tuple[list, list]:
    """Corners of every view refined by cornerSubPix with a fixed half-window, in true order."""
    out: tuple[list, list] = ([], [])
    for images, truths, dest in ((views.left, views.left_corners, out[0]), (views.right, views.right_corners, out[1])):
        for image, truth in zip(images, truths, strict=True):
            ok, raw = cv2.findChessboardCorners(image, (9, 6), flags=_FIND)
            refined = cv2.cornerSubPix(image, raw, (half, half), (-1, -1), _SUBPIX) if ok else None
            dest.append(None if refined is None else _ordered(refined.reshape(-1, 2), truth))
    return out


def _plain_fit(views, lefts: list, rights: list) -> tuple[float, float, float]:
    pairs = [(a, b) for a, b in zip(lefts, rights, strict=True) if a is not None and b is not None]
    ls = [a.reshape(-1, 1, 2).astype(np.float32) for a, _ in pairs]
    rs = [b.reshape(-1, 1, 2).astype(np.float32) for _, b in pairs]
    objects = [views.object_points] * len(ls)
    size = views.image_size
    _, k1, d1, _, _ = cv2.calibrateCamera(objects, ls, size, None, None, criteria=_CALIB)
    _, k2, d2, _, _ = cv2.calibrateCamera(objects, rs, size, None, None, criteria=_CALIB)
    _, k1, d1, k2, d2, r, t, _, _ = cv2.stereoCalibrate(
        objects, ls, rs, k1, d1, k2, d2, size, flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CALIB
    )
    return _errors(views, k1, k2, r, t)


def set_figures(seed: int, size: tuple[int, int], supersample: int = 4) -> dict[str, tuple[float, ...]]:
    """{method: (f err %, baseline err %, rotation err deg, corner RMS px)} for one board set,
    and {"cv2 win H": (corner RMS px,)} for each fixed half-window H."""
    views = synthetic.random_board_views(seed, size, supersample=supersample)
    out: dict[str, tuple[float, ...]] = {}
    for name, edges in (("stereors", True), ("stereors edges=False", False)):
        calib = calibrate_stereo(
            views.left,
            views.right,
            pattern=(9, 6),
            square_size=views.square,
            drop_outliers=False,
            min_sharpness=0.0,
            edges=edges,
        )
        # The corners the calibration used, against the truth of their views.
        used = [v.left_corners for v in calib.views] + [v.right_corners for v in calib.views]
        used_truth = np.concatenate(
            [views.left_corners[[v.index for v in calib.views]], views.right_corners[[v.index for v in calib.views]]]
        )
        out[name] = (*_errors(views, calib.K1, calib.K2, calib.R, calib.T), _corner_rms(used, used_truth))
    for half in FIXED_HALF_WINDOWS:
        lefts, rights = _plain_cv2(views, half)
        rms = _corner_rms(lefts + rights, np.concatenate([views.left_corners, views.right_corners]))
        out[f"cv2 win {half}"] = (rms,)
        if half == 2:
            out["cv2 5x5"] = (*_plain_fit(views, lefts, rights), rms)
    return out


def _spread(values: np.ndarray) -> str:
    return f"{values.mean():7.3f} {np.percentile(values, 95):7.3f} {values.max():7.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=(2000, 2010), metavar=("FIRST", "STOP"))
    ap.add_argument("--sizes", nargs="*", default=[f"{w}x{h}" for w, h in synthetic.BOARD_SIZES])
    ap.add_argument("--supersample", type=int, default=4, help="rays per pixel along each axis when rendering")
    args = ap.parse_args()
    seeds = range(*args.seeds)
    for text in args.sizes:
        size = tuple(int(v) for v in text.split("x"))
        sets = []
        for seed in seeds:
            sets.append(set_figures(seed, size, args.supersample))
            got = "  ".join(
                f"{name} {sets[-1][name][2]:.3f}" for name in ("stereors", "stereors edges=False", "cv2 5x5")
            )
            print(f"  set {seed}: rotation error deg: {got}", flush=True)
        print(
            f"{text}: {len(sets)} board sets (seeds {seeds.start}-{seeds.stop - 1}), 18 views each "
            f"(supersample {args.supersample}); mean p95 worst"
        )
        print(f"  {'':<22}{'f err %':>24}{'baseline err %':>24}{'rotation err deg':>24}{'corner RMS px':>24}")
        for name in ("stereors", "stereors edges=False", "cv2 5x5"):
            cols = [_spread(np.array([s[name][k] for s in sets])) for k in range(4)]
            print(f"  {name:<22}" + "".join(f"{c:>24}" for c in cols))
        windows = "  ".join(f"{h}: {np.mean([s[f'cv2 win {h}'][0] for s in sets]):.4f}" for h in FIXED_HALF_WINDOWS)
        print(f"  cornerSubPix fixed half-window, mean corner RMS px:  {windows}")
        ours = np.array([s["stereors"] for s in sets])
        plain = np.array([s["cv2 5x5"] for s in sets])
        best = np.min([[s[f"cv2 win {h}"][0] for h in FIXED_HALF_WINDOWS] for s in sets], axis=1)
        missed = [
            seed
            for seed, row in zip(seeds, ours, strict=True)
            if row[0] > BARS["f"] or row[1] > BARS["baseline"] or row[2] > BARS["rotation"]
        ]
        print(
            f"  sets missing a bar (f {BARS['f']} %, baseline {BARS['baseline']} %, rotation {BARS['rotation']} deg): {missed}"
        )
        print(
            "  sets where stereors' rotation is worse than cv2 5x5: "
            f"{[seed for seed, a, b in zip(seeds, ours[:, 2], plain[:, 2], strict=True) if a > b]}"
        )
        print(
            "  sets where stereors' corners are less accurate than cv2's best fixed window: "
            f"{[seed for seed, a, b in zip(seeds, ours[:, 3], best, strict=True) if a > b]}"
        )


if __name__ == "__main__":
    main()
