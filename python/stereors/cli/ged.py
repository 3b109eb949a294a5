"""``stereors ged``: the grid-edge-depth obstacle map (nearest edge per grid cell, metres) of
one stereo pair.

The rig is required (``--rig`` or ``--focal``/``--baseline``): GED prints metres, and metres
from an invented rig would be wrong without a sign. When many matched pixels sit at the top of
the disparity search, the nearest objects are out of its reach; the command says so.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .._io import write_image
from ..maps.ged import GEDMapper
from ..matching.registry import resolve_matcher
from .options import (
    add_command,
    add_matcher_options,
    add_output,
    add_rig_options,
    check_range_reaches,
    check_rig_options,
    library_default,
    metres,
    nearest_distance,
    num_disparities_for,
    odd_int,
    positive_int,
    read_pair,
    rig_for_pair,
)

__all__ = ["add_parser"]


def _default(name: str) -> Any:
    return library_default(GEDMapper, name)


def block_size_for(matcher: str) -> int:
    """The library's window for ``matcher``: GEDMapper's (the paper's SAD window) for the SAD
    matchers, resolve_matcher's for the others (a 25 px window over-smooths SGBM's costs)."""
    if matcher in ("sad", "sad_integer"):
        return int(_default("block_size"))
    return int(library_default(resolve_matcher, "block_size"))


def _ged(args: argparse.Namespace) -> int:
    from ..figures import disparity_picture, edges_picture

    check_rig_options(args)
    left, right = read_pair(args.left, args.right)
    rig, rectify = rig_for_pair(args, left.shape[1], left.shape[0])
    left, right = rectify(left, right)
    n = num_disparities_for(args, rig)
    if args.block_size is None:
        args.block_size = block_size_for(args.matcher)
    if args.block_size > min(left.shape[:2]):
        raise ValueError(
            f"--block-size {args.block_size} does not fit in the {left.shape[1]}x{left.shape[0]} px images"
        )
    if args.rows > left.shape[0] or args.cols > left.shape[1]:
        raise ValueError(f"--rows {args.rows} / --cols {args.cols} exceed the image's pixels")
    mapper = GEDMapper(
        rig,
        num_disparities=n,
        block_size=args.block_size,
        rows=args.rows,
        cols=args.cols,
        far=args.far,
        reference=args.reference,
        matcher=args.matcher,
        min_edge_pixels=args.min_edge_pixels,
        ground=args.ground,
    )
    ged = mapper.compute(left, right)
    check_range_reaches("ged", ged.disparity, n, rig)
    out = Path(args.output)
    ged.plot(out / "ged_grid.png")
    write_image(
        out / "disparity.png",
        disparity_picture(ged.disparity, title=f"disparity ({args.reference} view)", max_disparity=n),
    )
    write_image(out / "edges.png", edges_picture(ged.edges, title="Sobel edges"))
    print(
        f"GED map ({args.rows} x {args.cols}), nearest edge distance per cell in metres "
        f"('far' = none within {args.far:g} m, '?' = under half the cell has a disparity):"
    )
    for row, seen in zip(ged.min_depth, ged.measured, strict=False):
        print(
            "  "
            + " ".join(
                (f"{v:6.2f}" if v < args.far else "   far") + (" " if s else "?")
                for v, s in zip(row, seen, strict=False)
            )
        )
    print(f"disparity search 0..{n} px (nearest measurable {nearest_distance(rig, n):.2f} m)")
    print(f"pictures written to {out.resolve()}: ged_grid.png, disparity.png, edges.png")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors ged``."""
    p = add_command(
        sub,
        "ged",
        "grid-edge-depth obstacle map of a stereo pair (metres per cell)",
        "Nearest edge distance per grid cell of one stereo pair, in metres. Needs the rig.",
    )
    p.add_argument("left", metavar="LEFT", help="left image file")
    p.add_argument("right", metavar="RIGHT", help="right image file")
    add_rig_options(p)
    add_output(p, "ged")
    add_matcher_options(p, num_disparities=_default("num_disparities"))
    p.add_argument(
        "--block-size",
        type=odd_int,
        metavar="PX",
        help=f"odd matching window side, pixels (omitted: {_default('block_size')} for sad and sad_integer, "
        f"the paper's, else {library_default(resolve_matcher, 'block_size')}, the matchers' own)",
    )
    p.add_argument("--rows", type=positive_int, default=_default("rows"), help="grid rows")
    p.add_argument("--cols", type=positive_int, default=_default("cols"), help="grid columns")
    p.add_argument(
        "--far", type=metres, default=_default("far"), help="distance reported where nothing is found, metres"
    )
    p.add_argument(
        "--reference", choices=("right", "left"), default=_default("reference"), help="view the grid is drawn on"
    )
    p.add_argument(
        "--min-edge-pixels",
        type=positive_int,
        default=_default("min_edge_pixels"),
        help="the k-th smallest edge distance per cell (1 = the plain minimum)",
    )
    p.add_argument(
        "--ground",
        choices=("keep", "remove"),
        default=_default("ground"),
        help="drop floor edges found by the ground plane",
    )
    p.set_defaults(func=_ged)
