"""``stereors calibrate``: the command-line face of :mod:`stereors.calibration`.

Pairs the images matched by two globs (natural order, so left2 comes before left10),
calibrates, prints a table of per-view errors and rejections, saves the rig file and draws
the detected corners of a few views. The drawing helpers are shared with ``stereors rectify``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._io import write_image
from ..calibration import StereoCalibration, calibrate_stereo
from .options import add_command, add_output, library_default, pairs_from_globs

__all__ = ["add_parser", "draw_corners", "draw_rectified_pair"]

_LINE_SPACING_PX = 32


def _pattern_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected COLSxROWS inner corners such as 9x6, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def _bgr(image: np.ndarray) -> np.ndarray:
    """A uint8 BGR copy of a gray, BGR or BGRA image of any cv2 depth."""
    if image.dtype != np.uint8:
        image = cv2.normalize(image, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    if image.ndim == 2 or image.shape[2] == 1:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    return cv2.cvtColor(image, cv2.COLOR_BGRA2BGR) if image.shape[2] == 4 else image.copy()


def _alpha(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v == -1 or 0 <= v <= 1):
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1] (or -1 for OpenCV's default), got {text!r}")
    return v


def _count(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return int(text)


def draw_corners(image: np.ndarray, corners: np.ndarray, pattern: tuple[int, int]) -> np.ndarray:
    """A BGR copy of ``image`` with the detected chessboard corners drawn in order."""
    bgr = _bgr(image)
    cv2.drawChessboardCorners(bgr, pattern, np.asarray(corners, np.float32).reshape(-1, 1, 2), True)
    return bgr


def draw_rectified_pair(
    left: np.ndarray,
    right: np.ndarray,
    *,
    spacing: int = _LINE_SPACING_PX,
    roi_left: tuple[int, int, int, int] | None = None,
    roi_right: tuple[int, int, int, int] | None = None,
) -> np.ndarray:
    """Left and right rectified images side by side with a horizontal line every ``spacing`` rows
    and the valid ROIs outlined."""
    halves = []
    for image, roi in ((left, roi_left), (right, roi_right)):
        bgr = _bgr(image)
        if roi is not None and roi[2] > 0 and roi[3] > 0:
            x, y, w, h = roi
            cv2.rectangle(bgr, (x, y), (x + w - 1, y + h - 1), (0, 200, 255), 1)
        halves.append(bgr)
    pair = np.hstack(halves)
    for y in range(spacing // 2, pair.shape[0], spacing):
        cv2.line(pair, (0, y), (pair.shape[1] - 1, y), (0, 255, 0), 1, cv2.LINE_AA)
    from ..visualize import draw_text_box

    scale = 0.65 * max(1.0, pair.shape[1] / 1280)
    legend = [
        f"rectified left | right; green lines every {spacing} px: a feature sits on the same line in both",
        "orange: the valid region of each image" if roi_left is not None else "(no valid-region outline)",
    ]
    draw_text_box(pair, legend, (4, pair.shape[0] - int(44 * scale / 0.45)), scale=scale)
    return pair


def _check_writable(target: Path) -> None:
    """Refuse an output path that cannot be written before the (long) calibration runs."""
    for parent in [target.parent, *target.parent.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"-o {str(target)!r} cannot be written: {str(parent)!r} is a file, not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise ValueError(f"-o {str(target)!r} cannot be written: folder {str(parent)!r} is not writable")
            break
    if target.is_dir():
        raise ValueError(f"-o {str(target)!r} is a folder; give a rig file name or a folder to put rig.yaml in")


def _calibrate(args: argparse.Namespace) -> int:
    pairs = pairs_from_globs(args.globs)
    lefts, rights = [l for l, _ in pairs], [r for _, r in pairs]
    target = Path(args.output)
    if target.suffix.lower() not in (".yaml", ".yml", ".json", ".xml"):
        if target.suffix or (target.exists() and not target.is_dir()):
            raise ValueError(f"-o must name a folder or a .yaml, .yml, .json or .xml rig file, got {args.output!r}")
        target = target / "rig.yaml"
    _check_writable(target)
    pattern = _pattern_arg(args.pattern) if isinstance(args.pattern, str) else args.pattern
    from tqdm import tqdm  # type: ignore[import-untyped]

    with tqdm(total=len(lefts), desc="views", unit="pair", file=sys.stderr, disable=args.quiet or None) as bar:
        calib = calibrate_stereo(
            lefts,
            rights,
            pattern=pattern,
            square_size=args.square,
            alpha=args.alpha,
            progress=lambda done, total: bar.update(done - bar.n),
        )
    out = calib.save(target)
    print(_table(calib))
    print(
        f"\nRMS re-projection error: stereo {calib.rms:.3f} px, left {calib.rms_left:.3f} px, "
        f"right {calib.rms_right:.3f} px ({len(calib.views)} of {len(lefts)} pairs used)"
    )
    print(f"baseline {calib.baseline:.6g} (unit of --square), rectified focal length {calib.focal_px:.2f} px")
    print(f"saved {out}")
    pictures = out.parent / f"{out.stem}_corners"
    for v in calib.views[: args.pictures]:
        halves = [
            draw_corners(_read_color(p, "view image"), c, calib.pattern)
            for p, c in ((lefts[v.index], v.left_corners), (rights[v.index], v.right_corners))
        ]
        write_image(pictures / f"view{v.index:03d}.png", np.hstack(halves))
    if args.pictures and calib.views:
        print(f"corner pictures in {pictures}")
    return 0


def _table(calib: StereoCalibration) -> str:
    rows = [
        (v.index, v.left_name, v.right_name, f"{v.rms_left:.3f}", f"{v.rms_right:.3f}", "used") for v in calib.views
    ]
    rows += [
        (r.index, r.left_name, r.right_name, "-", "-", f"rejected: {r.reason.value} ({r.detail})")
        for r in calib.rejected
    ]
    rows.sort(key=lambda row: row[0])
    head = ("view", "left", "right", "err L px", "err R px", "status")
    cells = [tuple(str(c) for c in row) for row in [head, *rows]]
    widths = [max(len(r[i]) for r in cells) for i in range(len(head) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths, strict=False)) + "  " + r[-1] for r in cells)


def _read_color(path: str, what: str) -> np.ndarray:
    if not Path(path).is_file():
        raise FileNotFoundError(f"{what}: no such image file: {path!r}")
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError(f"{what}: cannot read {path!r} as an image")
    return image


def add_parser(sub: Any) -> None:
    """Register ``stereors calibrate``."""
    cal = add_command(
        sub,
        "calibrate",
        "calibrate a stereo pair from chessboard views and save the rig",
        "Calibrate a stereo pair from chessboard views matched by two quoted globs, "
        "e.g. stereors calibrate 'left*.jpg' 'right*.jpg' --pattern 9x6 --square 0.025 -o rig.yaml. "
        "Prints per-view errors and rejections, saves the rig (OpenCV FileStorage) and draws the "
        "detected corners of the first views into <output stem>_corners/. -o is the output folder "
        "(the rig is saved there as rig.yaml) or a rig file name ending .yaml/.yml/.json/.xml.",
    )
    cal.add_argument(
        "globs", nargs="+", metavar="GLOB", help="LEFT_GLOB RIGHT_GLOB, quoted so the shell leaves them alone"
    )
    cal.add_argument("--pattern", type=_pattern_arg, default="9x6", help="inner corners COLSxROWS")
    cal.add_argument(
        "--square",
        type=_positive_float,
        required=True,
        help="square side in metres (e.g. 0.025); depths come out in its unit",
    )
    add_output(cal, "calibrate")
    cal.add_argument(
        "--alpha",
        type=_alpha,
        default=library_default(calibrate_stereo, "alpha"),
        help="stereoRectify alpha: 0 valid pixels only, 1 all pixels, -1 OpenCV's default",
    )
    cal.add_argument("--pictures", type=_count, default=4, help="views whose corners are drawn, 0 for none")
    cal.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    cal.set_defaults(func=_calibrate)
