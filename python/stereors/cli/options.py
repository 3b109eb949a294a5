"""The options every subcommand shares, written once so their names, units and defaults agree.

Vocabulary (also in the README):

* ``--rig FILE`` - a stereors calibration (``stereors calibrate``; the pairs are rectified
  with it), a rig YAML (``focal_px``, ``baseline``, ``cx``, ``cy``, ``width``, ``height``) or a
  data set's calibration (Middlebury / ETH3D ``calib.txt``, KITTI ``calib_cam_to_cam.txt``);
  or ``--focal PX --baseline M`` for pairs that are already rectified. A metric result needs
  one of them: no command invents a rig.
* ``--matcher`` - the same choices and the same default (the library's) everywhere.
* ``--min-distance M`` - the nearest distance to measure; the disparity search is made wide
  enough for it with the rig.
* Distances in metres, angles in degrees on the command line (radians in Python).
* ``-o/--output`` - the output folder, ``stereors-<command>`` by default.

Defaults are read from the library's signatures (:func:`library_default`), not repeated.
"""

from __future__ import annotations

import argparse
import inspect
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .runner import HelpFormatter

__all__ = [
    "DEFAULT_MATCHER",
    "add_command",
    "add_matcher_options",
    "add_output",
    "add_rig_options",
    "angle_deg",
    "count",
    "fraction",
    "library_default",
    "load_rig",
    "metres",
    "num_disparities_for",
    "positive_int",
    "read_image",
    "read_pair",
    "rig_for_pair",
]

# The matcher resolve_matcher uses for matcher=None: the library's one default.
DEFAULT_MATCHER = "sgbm"


def library_default(fn: Callable[..., Any], name: str) -> Any:
    """The default of parameter ``name`` of ``fn`` (a function or a class's ``__init__``), or of
    the field ``name`` of the frozen config dataclass a mapper class takes (``GEDConfig`` for
    ``GEDMapper``): the defaults live in one place, the library."""
    config = getattr(fn, "Config", None)
    if config is not None and name in getattr(config, "__dataclass_fields__", {}):
        return config.__dataclass_fields__[name].default
    return inspect.signature(fn).parameters[name].default


def add_command(sub: Any, name: str, summary: str, description: str | None = None) -> argparse.ArgumentParser:
    """A subcommand parser with the shared help formatter (every default shown)."""
    return sub.add_parser(name, help=summary, description=description or summary, formatter_class=HelpFormatter)


# --- argument types: each raises ArgumentTypeError, which argparse turns into one line ----


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def number(text: str) -> float:
    """Any finite number."""
    return _number(text)


def metres(text: str) -> float:
    """A distance > 0 in metres."""
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a distance > 0 in metres, got {text!r}")
    return v


def positive(text: str) -> float:
    """A number > 0."""
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def non_negative(text: str) -> float:
    v = _number(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def angle_deg(text: str) -> float:
    """An angle in degrees (finite)."""
    return _number(text)


def fraction(text: str) -> float:
    """A number in (0, 1]."""
    v = _number(text)
    if not 0 < v <= 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}")
    return v


def positive_int(text: str) -> int:
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(text)


def count(text: str) -> int:
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return int(text)


def odd_int(text: str) -> int:
    v = positive_int(text)
    if v % 2 == 0:
        raise argparse.ArgumentTypeError(f"expected an odd whole number, got {text!r}")
    return v


# --- shared option groups -------------------------------------------------------------------


def add_output(p: argparse.ArgumentParser, command: str) -> None:
    p.add_argument("-o", "--output", default=f"stereors-{command}", help="output folder")


def add_rig_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("rig (one of --rig, or --focal with --baseline)")
    g.add_argument(
        "--rig",
        metavar="FILE",
        help="stereors calibration (pairs are rectified with it), rig YAML, Middlebury/ETH3D "
        "calib.txt or KITTI calib_cam_to_cam.txt",
    )
    g.add_argument("--focal", type=positive, metavar="PX", help="focal length of already rectified pairs, pixels")
    g.add_argument("--baseline", type=metres, metavar="M", help="baseline of already rectified pairs, metres")
    g.add_argument(
        "--cx", type=_number, metavar="PX", help="principal point x with --focal, pixels (omitted: image centre)"
    )
    g.add_argument(
        "--cy", type=_number, metavar="PX", help="principal point y with --focal, pixels (omitted: image centre)"
    )


def add_matcher_options(
    p: argparse.ArgumentParser, *, num_disparities: int | None = None, min_distance: float | None = None
) -> None:
    """``--matcher`` and, with a library default for it, ``--num-disparities``; ``--min-distance``
    always (its default, when given, is the library's nearest distance)."""
    from ..matching.registry import MATCHERS

    g = p.add_argument_group("matching")
    g.add_argument("--matcher", choices=sorted(MATCHERS), default=DEFAULT_MATCHER, help="dense stereo matcher")
    if num_disparities is not None:
        g.add_argument(
            "--num-disparities",
            type=positive_int,
            default=num_disparities,
            metavar="N",
            help="disparities searched, pixels (see --min-distance)",
        )
    help_text = "nearest distance to measure, metres; sets the disparity search from the rig"
    if num_disparities is not None:
        help_text += " (overrides --num-disparities)"
    g.add_argument("--min-distance", type=metres, default=min_distance, metavar="M", help=help_text)


def natural_key(path: str) -> list[Any]:
    """Sort key putting left2 before left10."""
    import re

    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path)]


def expand_glob(pattern: str, what: str) -> list[str]:
    """The files ``pattern`` matches, in natural order; FileNotFoundError when none."""
    import glob

    files = sorted((p for p in glob.glob(pattern) if Path(p).is_file()), key=natural_key)
    if not files:
        raise FileNotFoundError(f"{what} {pattern!r} matches no files")
    return files


def pairs_from_globs(globs: list[str]) -> list[tuple[str, str]]:
    """(left, right) paths of two quoted globs, paired in natural order."""
    if len(globs) != 2:
        raise ValueError(
            f"expected two quoted globs LEFT_GLOB RIGHT_GLOB, got {len(globs)} arguments "
            "(did the shell expand an unquoted glob? write 'left*.png' in quotes)"
        )
    lefts, rights = expand_glob(globs[0], "LEFT_GLOB"), expand_glob(globs[1], "RIGHT_GLOB")
    if len(lefts) != len(rights):
        raise ValueError(
            f"LEFT_GLOB matches {len(lefts)} files but RIGHT_GLOB matches {len(rights)}; they must pair up"
        )
    return list(zip(lefts, rights, strict=False))


# --- reading inputs -------------------------------------------------------------------------

from ..calibration.rig_files import load_rig  # noqa: E402  (re-exported for the subcommands)


def read_image(path: str | Path, what: str) -> np.ndarray:
    """A BGR uint8 image from a file the user named; one-line errors."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{what}: no such image file {str(p)!r}")
    image = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"{what}: cannot read {str(p)!r} as an image")
    return image


def read_pair(left: str | Path, right: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Left and right BGR images of the same size."""
    a, b = read_image(left, "LEFT"), read_image(right, "RIGHT")
    if a.shape != b.shape:
        raise ValueError(
            f"LEFT {str(left)!r} and RIGHT {str(right)!r} have different sizes "
            f"({a.shape[1]}x{a.shape[0]} and {b.shape[1]}x{b.shape[0]} px)"
        )
    return a, b


Rectify = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

NO_RIG = (
    "a metric result needs the rig: give --rig FILE (stereors calibration, rig YAML, Middlebury/ETH3D "
    "calib.txt or KITTI calib_cam_to_cam.txt), or --focal PX and --baseline M for rectified pairs"
)


def check_rig_options(args: argparse.Namespace) -> None:
    """Refuse a missing or contradictory rig before any work is done."""
    if args.rig and (args.focal is not None or args.baseline is not None):
        raise ValueError("give either --rig FILE or --focal/--baseline, not both")
    if args.rig and (args.cx is not None or args.cy is not None):
        raise ValueError("--cx/--cy go with --focal and --baseline; a --rig file has its own principal point")
    if not args.rig and (args.focal is None) != (args.baseline is None):
        raise ValueError("--focal and --baseline go together")
    if not args.rig and args.focal is None:
        raise ValueError(NO_RIG)


def rig_for_pair(args: argparse.Namespace, width: int, height: int) -> tuple[Any, Rectify]:
    """The rectified rig for ``width`` x ``height`` pairs and the function that rectifies a pair."""
    from ..calibration import Rectifier, StereoCalibration
    from ..rig import StereoRig

    check_rig_options(args)
    if args.rig:
        loaded = load_rig(args.rig)
        if isinstance(loaded, StereoCalibration):
            rect = Rectifier(loaded)
            rig = loaded.rig
            if (rig.width, rig.height) != (width, height):
                raise ValueError(
                    f"--rig {args.rig!r} is a calibration of {rig.width}x{rig.height} px images, "
                    f"the pair is {width}x{height} px"
                )
            return rig, lambda l, r: tuple(rect.rectify(l, r))  # type: ignore[return-value]
        rig = loaded
        if (rig.width, rig.height) != (width, height):
            raise ValueError(
                f"--rig {args.rig!r} is for {rig.width}x{rig.height} px images, the pair is {width}x{height} px"
            )
        return rig, lambda l, r: (l, r)
    rig = StereoRig(
        args.focal,
        args.baseline,
        (width - 1) / 2 if args.cx is None else args.cx,
        (height - 1) / 2 if args.cy is None else args.cy,
        width,
        height,
    )
    return rig, lambda l, r: (l, r)


def num_disparities_for(args: argparse.Namespace, rig: Any) -> int:
    """``--num-disparities``, or the search ``--min-distance`` needs with ``rig`` (rounded up to 16),
    no wider than the image allows."""
    n = getattr(args, "num_disparities", None)
    if args.min_distance is not None:
        n = rig.disparity_range(args.min_distance)[0]
        if n >= rig.width:
            raise ValueError(
                f"--min-distance {args.min_distance:g} m needs a disparity search of {n} px, wider than "
                f"the {rig.width} px image; the nearest measurable distance with this rig is about "
                f"{rig.focal_px * rig.baseline / (rig.width // 2):.3g} m"
            )
    if n is not None and n >= rig.width:
        raise ValueError(f"--num-disparities {n} is not narrower than the {rig.width} px image")
    return int(n) if n is not None else 0


def nearest_distance(rig: Any, num_disparities: int) -> float:
    """The distance at the top of a 0..num_disparities search, metres (with the rig's ``doffs``,
    the principal-point offset between the cameras, when it has one)."""
    return float(rig.focal_px * rig.baseline / (max(num_disparities, 1) + getattr(rig, "doffs", 0.0)))


def check_range_reaches(command: str, disparity: np.ndarray, num_disparities: int, rig: Any) -> None:
    """Warn when many matched pixels sit at the top of the disparity search: they are nearer
    than the search reaches, so their distances read too far."""
    from .runner import warn

    d = disparity[np.isfinite(disparity)]
    if d.size == 0:
        warn(command, "no pixel was matched; check that the pair is rectified and the rig is right")
        return
    top = float((d >= num_disparities - 2).mean())
    if top > 0.02:
        near = nearest_distance(rig, num_disparities)
        warn(
            command,
            f"{100 * top:.0f} % of the matched pixels sit at the top of the disparity search "
            f"({num_disparities} px, {near:.2f} m with this rig): whatever is nearer reads too far. "
            f"Give --min-distance M (the nearest distance in the scene) or a larger --num-disparities",
        )


def load_pairs(
    args: argparse.Namespace, files: list[tuple[str, str]]
) -> tuple[Any, list[tuple[np.ndarray, np.ndarray]]]:
    """The rig and the rectified pairs of ``files``, all of one size."""
    check_rig_options(args)
    images: list[tuple[np.ndarray, np.ndarray]] = []
    for lp, rp in files:
        left, right = read_pair(lp, rp)
        if images and left.shape != images[0][0].shape:
            raise ValueError(
                f"{lp} is {left.shape[1]}x{left.shape[0]} px, unlike the first pair's "
                f"{images[0][0].shape[1]}x{images[0][0].shape[0]} px"
            )
        images.append((left, right))
    rig, rectify = rig_for_pair(args, images[0][0].shape[1], images[0][0].shape[0])
    return rig, [rectify(l, r) for l, r in images]


def add_synthetic_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--synthetic", action="store_true", help="run on the built-in synthetic scene instead of files")
    p.add_argument("--seed", type=count, default=0, help="synthetic scene seed")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def progress(total: int, what: str, quiet: bool) -> Any:
    import sys

    from tqdm import tqdm  # type: ignore[import-untyped]

    return tqdm(total=total, desc=what, unit="pair", file=sys.stderr, disable=quiet or None)
