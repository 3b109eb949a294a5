"""``stereors objects``: distance (metres) and size of the bright objects seen in both images
of each pair two quoted globs match, or of the built-in scene with ``--synthetic``.

A pair that cannot be measured gets its reason on its own line; the others go on.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._io import write_image
from ..measure.objects import detect_blobs, measure_objects
from .options import (
    add_command,
    add_matcher_options,
    add_output,
    add_rig_options,
    add_synthetic_options,
    check_rig_options,
    fraction,
    library_default,
    load_pairs,
    pairs_from_globs,
    progress,
)

__all__ = ["add_parser"]

_THRESHOLDS = ("otsu", "triangle")


def _threshold(text: str) -> str | int:
    import argparse as ap

    if text in _THRESHOLDS:
        return text
    if text.isdigit() and 0 <= int(text) <= 255:
        return int(text)
    raise ap.ArgumentTypeError(f"expected otsu, triangle or a gray level 0..255, got {text!r}")


def _objects(args: argparse.Namespace) -> int:
    from ..measure.objects import draw_objects

    if args.synthetic:
        from .. import synthetic

        v = synthetic.blobs(seed=args.seed)
        rig, pairs, names = v.rig, [(v.left_bgr, v.right_bgr)], ["synthetic blobs"]
    else:
        check_rig_options(args)
        files = pairs_from_globs(args.globs)
        rig, pairs = load_pairs(args, files)
        names = [Path(l).name for l, _ in files]
    out = Path(args.output)
    found = 0
    with progress(len(pairs), "objects", args.quiet) as bar:
        for k, ((left, right), name) in enumerate(zip(pairs, names, strict=False)):
            res = measure_objects(
                left,
                right,
                rig,
                threshold=args.threshold,
                scale=args.scale,
                matcher=args.matcher,
                min_distance=args.min_distance,
            )
            print(f"{name}: {len(res)} object(s)" + (f" - {res.reason}" if res.reason else ""))
            for o in res:
                print(
                    f"  at ({o.centroid_left[0]:.1f}, {o.centroid_left[1]:.1f}) px: {o.distance:.3f} +/- "
                    f"{o.sigma:.3f} m, {o.width:.3f} x {o.height:.3f} m"
                )
            if res.unmatched_left:
                print(f"  {len(res.unmatched_left)} blob(s) of the left image have no partner in the right image")
            found += len(res)
            print(f"  wrote {write_image(out / f'objects_{k:03d}.png', draw_objects(left, res))}")
            bar.update(1)
    return 0 if found else 1


def add_parser(sub: Any) -> None:
    """Register ``stereors objects``."""
    p = add_command(
        sub,
        "objects",
        "distance and size of bright objects, metres",
        "Distance and size of each bright object seen in both images of each pair.",
    )
    p.add_argument("globs", nargs="*", metavar="GLOB", help="quoted LEFT_GLOB RIGHT_GLOB of the pairs")
    add_rig_options(p)
    add_output(p, "objects")
    add_matcher_options(p, min_distance=library_default(measure_objects, "min_distance"))
    p.add_argument(
        "--threshold",
        type=_threshold,
        default=library_default(detect_blobs, "threshold"),
        help="otsu, triangle or a gray level 0..255",
    )
    p.add_argument(
        "--scale",
        type=fraction,
        default=library_default(detect_blobs, "scale"),
        help="resize factor before detection, (0, 1]",
    )
    add_synthetic_options(p)
    p.set_defaults(func=_objects)
