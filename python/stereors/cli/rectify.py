"""``stereors rectify``: apply a saved calibration to every pair two quoted globs match.

Writes each pair's rectified images and a side-by-side picture with a horizontal line every
32 rows: on a good calibration the same feature sits on the same line in both halves.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._io import write_image
from .calibrate import draw_rectified_pair
from .options import add_command, add_output, load_rig, pairs_from_globs, read_pair

__all__ = ["add_parser"]


def _rectify(args: argparse.Namespace) -> int:
    from ..calibration import Rectifier, StereoCalibration

    if not args.rig:
        raise ValueError("rectify needs --rig FILE, a calibration written by `stereors calibrate`")
    calib = load_rig(args.rig)
    if not isinstance(calib, StereoCalibration):
        raise ValueError(
            f"--rig {args.rig!r} describes an already rectified rig; rectify needs a calibration "
            "written by `stereors calibrate`"
        )
    pairs = pairs_from_globs(args.globs)
    rectifier = Rectifier(calib)
    out = Path(args.output)
    for lp, rp in pairs:
        left, right = read_pair(lp, rp)
        if (left.shape[1], left.shape[0]) != calib.image_size:
            raise ValueError(
                f"{lp} is {left.shape[1]}x{left.shape[0]} px but the calibration is of "
                f"{calib.image_size[0]}x{calib.image_size[1]} px images"
            )
        pair = rectifier.rectify(left, right)
        side = draw_rectified_pair(pair.left, pair.right, roi_left=calib.roi_left, roi_right=calib.roi_right)
        for path in (
            write_image(out / f"{Path(lp).stem}_rectified.png", pair.left),
            write_image(out / f"{Path(rp).stem}_rectified.png", pair.right),
            write_image(out / f"{Path(lp).stem}_side_by_side.png", side),
        ):
            print(f"wrote {path}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors rectify``."""
    p = add_command(
        sub,
        "rectify",
        "rectify stereo pairs with a saved calibration",
        "Rectify every pair two quoted globs match (natural order), e.g. stereors rectify "
        "'left*.jpg' 'right*.jpg' --rig rig.yaml, and draw each side by side with horizontal lines.",
    )
    p.add_argument("globs", nargs="+", metavar="GLOB", help="LEFT_GLOB RIGHT_GLOB (one pair: two file names)")
    p.add_argument("--rig", metavar="FILE", help="calibration written by `stereors calibrate` (required)")
    add_output(p, "rectify")
    p.set_defaults(func=_rectify)
