"""``stereors gap``: the width of the gap ahead (metres) from one or more stereo pairs of the
same scene, given as two quoted globs, or from the built-in scene with ``--synthetic``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._io import write_image
from ..measure.gap import measure_gap
from .options import (
    add_command,
    add_matcher_options,
    add_output,
    add_rig_options,
    add_synthetic_options,
    angle_deg,
    check_rig_options,
    library_default,
    load_pairs,
    metres,
    non_negative,
    pairs_from_globs,
    positive_int,
    progress,
)

__all__ = ["add_parser"]


def _gap(args: argparse.Namespace) -> int:
    from ..kernels.gray import gray_u8
    from ..measure.gap import draw_gap

    if args.synthetic:
        from .. import synthetic

        views = [synthetic.gap(args.width, args.near_edge, seed=args.seed + s) for s in range(args.frames)]
        rig, pairs = views[0].rig, [(v.left_bgr, v.right_bgr) for v in views]
    else:
        check_rig_options(args)
        rig, pairs = load_pairs(args, pairs_from_globs(args.globs))
    min_range = args.min_distance
    with progress(1, "gap", args.quiet) as bar:
        grays = [(gray_u8(l, "left"), gray_u8(r, "right")) for l, r in pairs]
        m = measure_gap(
            *grays[0],
            rig,
            frames=grays[1:] or None,
            module=args.module or None,
            max_angle_deg=args.max_angle,
            matcher=args.matcher,
            min_range=min_range,
        )
        bar.update(1)
    path = write_image(Path(args.output) / "gap.png", draw_gap(pairs[0][0], m))
    if m.found:
        cls = f", class {m.width_class:.2f} m ({m.modules} modules of {m.module:g} m)" if m.module else ""
        print(
            f"gap width {m.width:.3f} m +/- {m.spread:.3f} m{cls}; near edge at {m.near_range:.3f} m, far side at "
            f"{m.far_range:.3f} m; {m.confidence * 100:.0f} % of {len(m.frames)} frames agree"
        )
    else:
        print(f"no gap measured: {m.reason}")
    print(f"wrote {path}")
    return 0 if m.found else 1


def add_parser(sub: Any) -> None:
    """Register ``stereors gap``."""
    p = add_command(
        sub,
        "gap",
        "measure the width of a gap ahead, metres",
        "Width of the gap ahead from pairs of the same scene (several are combined by the median).",
    )
    p.add_argument("globs", nargs="*", metavar="GLOB", help="quoted LEFT_GLOB RIGHT_GLOB of the pairs")
    add_rig_options(p)
    add_output(p, "gap")
    add_matcher_options(p, min_distance=library_default(measure_gap, "min_range"))
    p.add_argument(
        "--module",
        type=non_negative,
        default=library_default(measure_gap, "module"),
        help="quantise the width to multiples of this, metres; 0 = off",
    )
    p.add_argument(
        "--max-angle",
        type=angle_deg,
        default=library_default(measure_gap, "max_angle_deg"),
        help="largest edge angle from horizontal, degrees",
    )
    add_synthetic_options(p)
    p.add_argument("--width", type=metres, default=0.22, help="synthetic gap width, metres")
    p.add_argument("--near-edge", type=metres, default=0.3, help="synthetic near-edge distance, metres")
    p.add_argument("--frames", type=positive_int, default=3, help="synthetic frames to combine")
    p.set_defaults(func=_gap)
