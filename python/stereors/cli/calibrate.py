"""``stereors calibrate`` and ``stereors rectify``: the command-line face of :mod:`stereors.calibration`.

``calibrate`` pairs the images matched by two globs (natural order, so left2 comes before
left10), calibrates, prints a table of per-view errors and rejections, saves the rig file and
draws the detected corners of a few views. ``rectify`` applies a saved rig to one pair and
writes the rectified images and a side-by-side picture with horizontal lines: on a good
calibration the same feature sits on the same line in both halves.
"""

from __future__ import annotations

import argparse
import glob
import re
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._io import write_image
from ..calibration import Rectifier, StereoCalibration, calibrate_stereo

__all__ = ["add_calibration_commands", "draw_corners", "draw_rectified_pair"]

_LINE_SPACING_PX = 32


def _natural_key(path: str) -> list[Any]:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path)]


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


def _count(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return int(text)


def draw_corners(image: np.ndarray, corners: np.ndarray, pattern: tuple[int, int]) -> np.ndarray:
    """A BGR copy of ``image`` with the detected chessboard corners drawn in order."""
    bgr = _bgr(image)
    cv2.drawChessboardCorners(bgr, pattern, np.asarray(corners, np.float32).reshape(-1, 1, 2), True)
    return bgr


def draw_rectified_pair(left: np.ndarray, right: np.ndarray, *, spacing: int = _LINE_SPACING_PX,
                        roi_left: tuple[int, int, int, int] | None = None,
                        roi_right: tuple[int, int, int, int] | None = None) -> np.ndarray:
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
    return pair


def _expand(pattern: str, what: str) -> list[str]:
    files = sorted((p for p in glob.glob(pattern) if Path(p).is_file()), key=_natural_key)
    if not files:
        raise FileNotFoundError(f"{what} {pattern!r} matches no files")
    return files


def _calibrate(args: argparse.Namespace) -> int:
    if len(args.globs) != 2:
        raise ValueError(
            f"expected two quoted globs LEFT_GLOB RIGHT_GLOB, got {len(args.globs)} arguments "
            "(did the shell expand an unquoted glob? write 'left*.jpg' in quotes)"
        )
    if Path(args.output).suffix.lower() not in (".yaml", ".yml", ".json", ".xml"):
        raise ValueError(f"-o must name a .yaml, .yml, .json or .xml file, got {args.output!r}")
    lefts = _expand(args.globs[0], "LEFT_GLOB")
    rights = _expand(args.globs[1], "RIGHT_GLOB")
    if len(lefts) != len(rights):
        raise ValueError(f"LEFT_GLOB matches {len(lefts)} files but RIGHT_GLOB matches {len(rights)}; they must pair up")
    from tqdm import tqdm  # type: ignore[import-untyped]

    with tqdm(total=len(lefts), desc="views", unit="pair", file=sys.stderr, disable=args.quiet or None) as bar:
        calib = calibrate_stereo(
            lefts, rights, pattern=args.pattern, square_size=args.square, alpha=args.alpha,
            progress=lambda done, total: bar.update(done - bar.n),
        )
    out = calib.save(args.output)
    print(_table(calib))
    print(
        f"\nRMS re-projection error: stereo {calib.rms:.3f} px, left {calib.rms_left:.3f} px, "
        f"right {calib.rms_right:.3f} px ({len(calib.views)} of {len(lefts)} pairs used)"
    )
    print(f"baseline {calib.baseline:.6g} (unit of --square), rectified focal length {calib.focal_px:.2f} px")
    print(f"saved {out}")
    pictures = out.parent / f"{out.stem}_corners"
    for v in calib.views[: args.pictures]:
        halves = [draw_corners(_read_color(p, "view image"), c, calib.pattern)
                  for p, c in ((lefts[v.index], v.left_corners), (rights[v.index], v.right_corners))]
        write_image(pictures / f"view{v.index:03d}.png", np.hstack(halves))
    if args.pictures and calib.views:
        print(f"corner pictures in {pictures}")
    return 0


def _table(calib: StereoCalibration) -> str:
    rows = [(v.index, v.left_name, v.right_name, f"{v.rms_left:.3f}", f"{v.rms_right:.3f}", "used") for v in calib.views]
    rows += [(r.index, r.left_name, r.right_name, "-", "-", f"rejected: {r.reason.value} ({r.detail})")
             for r in calib.rejected]
    rows.sort(key=lambda row: row[0])
    head = ("view", "left", "right", "err L px", "err R px", "status")
    cells = [tuple(str(c) for c in row) for row in [head, *rows]]
    widths = [max(len(r[i]) for r in cells) for i in range(len(head) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1] for r in cells)


def _read_color(path: str, what: str) -> np.ndarray:
    if not Path(path).is_file():
        raise FileNotFoundError(f"{what}: no such image file: {path!r}")
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError(f"{what}: cannot read {path!r} as an image")
    return image


def _rectify(args: argparse.Namespace) -> int:
    calib = StereoCalibration.load(args.rig)
    left = _read_color(args.left, "LEFT")
    right = _read_color(args.right, "RIGHT")
    pair = Rectifier(calib).rectify(left, right)
    out = Path(args.output)
    written = [
        write_image(out / f"{Path(args.left).stem}_rectified.png", pair.left),
        write_image(out / f"{Path(args.right).stem}_rectified.png", pair.right),
        write_image(out / "side_by_side.png",
                    draw_rectified_pair(pair.left, pair.right, roi_left=calib.roi_left, roi_right=calib.roi_right)),
    ]
    for path in written:
        print(f"wrote {path}")
    return 0


def _guarded(fn: Any, name: str) -> Any:
    def run(args: argparse.Namespace) -> int:
        try:
            return int(fn(args))
        except (OSError, ValueError, TypeError) as exc:  # StereoError is a ValueError
            print(f"stereors {name}: error: {exc}", file=sys.stderr)
            return 2

    return run


def add_calibration_commands(sub: Any) -> None:
    """Register ``calibrate`` and ``rectify`` on the ``stereors`` subparsers."""
    cal = sub.add_parser(
        "calibrate", help="calibrate a stereo pair from chessboard views and save the rig",
        description="Calibrate a stereo pair from chessboard views matched by two quoted globs, "
                    "e.g. stereors calibrate 'left*.jpg' 'right*.jpg' --pattern 9x6 --square 0.025 -o rig.yaml. "
                    "Prints per-view errors and rejections, saves the rig (OpenCV FileStorage) and draws the "
                    "detected corners of the first views into <output stem>_corners/.",
    )
    cal.add_argument("globs", nargs="+", metavar="GLOB", help="LEFT_GLOB RIGHT_GLOB, quoted so the shell leaves them alone")
    cal.add_argument("--pattern", type=_pattern_arg, default=(9, 6), help="inner corners COLSxROWS (default: 9x6)")
    cal.add_argument("--square", type=_positive_float, required=True, help="square side, in the unit wanted for depths (e.g. 0.025 m)")
    cal.add_argument("-o", "--output", default="rig.yaml", help="rig file, .yaml/.yml/.json/.xml (default: %(default)s)")
    cal.add_argument("--alpha", type=float, default=0.0, help="stereoRectify alpha: 0 valid pixels only, 1 all pixels (default: 0)")
    cal.add_argument("--pictures", type=_count, default=4, help="views whose corners are drawn, 0 for none (default: %(default)s)")
    cal.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    cal.set_defaults(func=_guarded(_calibrate, "calibrate"))

    rect = sub.add_parser("rectify", help="rectify a stereo pair with a saved rig",
                          description="Rectify one image pair with a rig file from `stereors calibrate`.")
    rect.add_argument("rig", help="rig file written by `stereors calibrate`")
    rect.add_argument("left", metavar="LEFT", help="left image")
    rect.add_argument("right", metavar="RIGHT", help="right image")
    rect.add_argument("-o", "--output", default="rectified", help="output folder (default: %(default)s)")
    rect.set_defaults(func=_guarded(_rectify, "rectify"))
