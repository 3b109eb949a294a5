"""``stereors gap``, ``stereors objects`` and ``stereors terrain``: the measurement applications
on image files (or, with ``--synthetic``, on the built-in scenes of :mod:`stereors.synthetic`).

The rig comes from a calibration file (``--calibration``, the pairs are rectified with it) or
from ``--focal``/``--baseline`` for pairs that are already rectified. Pairs are given as two
quoted globs (natural order). ``terrain`` reads a folder of pairs whose file names carry the
turret yaw in degrees (``left_yaw090.png`` / ``right_yaw090.png``) or a CSV file with the
columns ``left,right,yaw_deg``.
"""

from __future__ import annotations

import argparse
import csv
import glob
import math
import re
import sys
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np

from .._io import write_image
from ..rig import StereoRig

__all__ = ["add_measure_commands", "yaw_pairs"]

_YAW = re.compile(r"yaw[_-]?(-?\d+(?:\.\d+)?)", re.IGNORECASE)


def _natural_key(path: str) -> list[Any]:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path)]


def _read(path: str | Path, what: str) -> np.ndarray:
    if not Path(path).is_file():
        raise FileNotFoundError(f"{what}: no such image file: {str(path)!r}")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"{what}: cannot read {str(path)!r} as an image")
    return image


def _rig_and_rectify(args: argparse.Namespace, size: tuple[int, int]) -> tuple[StereoRig, Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]]:
    if args.calibration:
        from ..calibration import Rectifier, StereoCalibration

        calib = StereoCalibration.load(args.calibration)
        rect = Rectifier(calib)
        return calib.rig, lambda l, r: tuple(rect.rectify(l, r))  # type: ignore[return-value]
    if args.focal is None or args.baseline is None:
        raise ValueError("give --calibration FILE, or --focal PX and --baseline M for rectified pairs")
    w, h = size
    rig = StereoRig(args.focal, args.baseline, (w - 1) / 2 if args.cx is None else args.cx,
                    (h - 1) / 2 if args.cy is None else args.cy, w, h)
    return rig, lambda l, r: (l, r)


def _pairs_from_globs(globs: list[str]) -> list[tuple[str, str]]:
    if len(globs) != 2:
        raise ValueError(f"expected two quoted globs LEFT_GLOB RIGHT_GLOB, got {len(globs)} arguments")
    lefts = sorted((p for p in glob.glob(globs[0]) if Path(p).is_file()), key=_natural_key)
    rights = sorted((p for p in glob.glob(globs[1]) if Path(p).is_file()), key=_natural_key)
    if not lefts or not rights:
        raise FileNotFoundError(f"{globs[0] if not lefts else globs[1]!r} matches no files")
    if len(lefts) != len(rights):
        raise ValueError(f"LEFT_GLOB matches {len(lefts)} files but RIGHT_GLOB {len(rights)}; they must pair up")
    return list(zip(lefts, rights))


def _load_pairs(args: argparse.Namespace, pairs: list[tuple[str, str]]) -> tuple[StereoRig, list[tuple[np.ndarray, np.ndarray]]]:
    images: list[tuple[np.ndarray, np.ndarray]] = []
    for lp, rp in pairs:
        left, right = _read(lp, "LEFT"), _read(rp, "RIGHT")
        if left.shape != right.shape:
            raise ValueError(f"{lp} and {rp} have different sizes {left.shape[:2]} and {right.shape[:2]}")
        if images and left.shape != images[0][0].shape:
            raise ValueError(f"{lp} has size {left.shape[:2]}, unlike the first pair's {images[0][0].shape[:2]}")
        images.append((left, right))
    rig, rectify = _rig_and_rectify(args, (images[0][0].shape[1], images[0][0].shape[0]))
    return rig, [rectify(l, r) for l, r in images]


def _gray(image: np.ndarray) -> np.ndarray:
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def _progress(total: int, what: str, quiet: bool) -> Any:
    from tqdm import tqdm  # type: ignore[import-untyped]

    return tqdm(total=total, desc=what, unit="pair", file=sys.stderr, disable=quiet or None)


def _gap(args: argparse.Namespace) -> int:
    from ..measure.gap import draw_gap, measure_gap

    if args.synthetic:
        from .. import synthetic

        views = [synthetic.gap(args.width, args.near_edge, seed=s) for s in range(args.frames)]
        rig, pairs = views[0].rig, [(v.left_bgr, v.right_bgr) for v in views]
    else:
        rig, pairs = _load_pairs(args, _pairs_from_globs(args.globs))
    with _progress(1, "gap", args.quiet) as bar:
        grays = [(_gray(l), _gray(r)) for l, r in pairs]
        m = measure_gap(*grays[0], rig, frames=grays[1:] or None, module=args.module or None,
                        max_angle_deg=args.max_angle, matcher=args.matcher)
        bar.update(1)
    out = Path(args.output)
    path = write_image(out / "gap.png", draw_gap(pairs[0][0], m))
    if m.found:
        cls = f", class {m.width_class * 100:.0f} cm ({m.modules} modules)" if m.module else ""
        print(f"gap width {m.width * 100:.1f} cm +/- {m.spread * 100:.1f}{cls}; near edge at "
              f"{m.near_range:.3f} m, far side at {m.far_range:.3f} m; {m.confidence * 100:.0f} % of "
              f"{len(m.frames)} frames agree")
    else:
        print(f"no gap measured: {m.reason}")
    print(f"wrote {path}")
    return 0 if m.found else 1


def _objects(args: argparse.Namespace) -> int:
    from ..measure.objects import draw_objects, measure_objects

    if args.synthetic:
        from .. import synthetic

        v = synthetic.blobs(seed=args.seed)
        rig, pairs, names = v.rig, [(v.left_bgr, v.right_bgr)], ["synthetic blobs"]
    else:
        files = _pairs_from_globs(args.globs)
        rig, pairs = _load_pairs(args, files)
        names = [Path(l).name for l, _ in files]
    out = Path(args.output)
    found = 0
    with _progress(len(pairs), "objects", args.quiet) as bar:
        for k, ((left, right), name) in enumerate(zip(pairs, names)):
            res = measure_objects(left, right, rig, threshold=args.threshold, scale=args.scale, matcher=args.matcher)
            print(f"{name}: {len(res)} object(s)" + (f" - {res.reason}" if res.reason else ""))
            for o in res:
                print(f"  at ({o.centroid_left[0]:.1f}, {o.centroid_left[1]:.1f}) px: {o.distance:.3f} +/- "
                      f"{o.sigma:.3f} m, {o.width * 100:.1f} x {o.height * 100:.1f} cm")
            if res.unmatched_left:
                print(f"  {len(res.unmatched_left)} blob(s) of the left image have no partner in the right image")
            found += len(res)
            print(f"  wrote {write_image(out / f'objects_{k:03d}.png', draw_objects(left, res))}")
            bar.update(1)
    return 0 if found else 1


def yaw_pairs(source: str | Path) -> list[tuple[Path, Path, float]]:
    """(left, right, yaw in radians) of a terrain sweep: a CSV with columns left, right,
    yaw_deg (paths relative to the CSV), or a folder whose ``left*``/``right*`` file names
    carry ``yaw<degrees>``. Raises ``ValueError`` for a missing, unpaired or repeated yaw."""
    src = Path(source)
    items: list[tuple[Path, Path, float]] = []
    if src.is_file():
        with src.open(newline="") as fh:
            reader = csv.DictReader(fh)
            missing = {"left", "right", "yaw_deg"} - set(reader.fieldnames or ())
            if missing:
                raise ValueError(f"{src}: the CSV needs columns left, right, yaw_deg; missing {sorted(missing)}")
            for n, row in enumerate(reader, start=2):
                try:
                    yaw = float(row["yaw_deg"])
                except (TypeError, ValueError):
                    raise ValueError(f"{src} line {n}: yaw_deg {row['yaw_deg']!r} is not a number") from None
                if not math.isfinite(yaw):
                    raise ValueError(f"{src} line {n}: yaw_deg must be finite, got {yaw}")
                items.append((src.parent / row["left"], src.parent / row["right"], math.radians(yaw)))
    elif src.is_dir():
        def by_yaw(prefix: str) -> dict[float, Path]:
            found: dict[float, Path] = {}
            for p in sorted(src.glob(f"{prefix}*")):
                m = _YAW.search(p.stem)
                if m is None:
                    raise ValueError(f"{p.name}: no yaw in the file name (expected e.g. {prefix}_yaw090.png)")
                yaw = float(m.group(1))
                if yaw in found:
                    raise ValueError(f"yaw {yaw} degrees appears twice: {found[yaw].name} and {p.name}")
                found[yaw] = p
            return found

        lefts, rights = by_yaw("left"), by_yaw("right")
        if set(lefts) != set(rights):
            odd = sorted(set(lefts) ^ set(rights))
            raise ValueError(f"yaw angles {odd} degrees have a left or a right image but not both")
        items = [(lefts[y], rights[y], math.radians(y)) for y in sorted(lefts)]
    else:
        raise FileNotFoundError(f"no such folder or CSV file: {str(src)!r}")
    if not items:
        raise ValueError(f"{src}: no stereo pairs found")
    seen: dict[float, int] = {}
    for k, (_, _, yaw) in enumerate(items):
        key = round(math.degrees(yaw) % 360.0, 4)
        if key in seen:
            raise ValueError(f"{src}: yaw {math.degrees(yaw):g} degrees is given twice (pairs {seen[key] + 1} and {k + 1})")
        seen[key] = k
    return items


def _terrain(args: argparse.Namespace) -> int:
    from ..measure.terrain import TerrainMapper

    if args.synthetic:
        from .. import synthetic

        angles = [2 * math.pi * k / args.positions for k in range(args.positions)]
        views = synthetic.turret_sweep(angles, seed=args.seed)
        rig, pairs = views[0].rig, [(v.left_bgr, v.right_bgr) for v in views]
        yaws = angles
        offset, pitch, min_range = (0.0, 0.0, 0.3), math.radians(3.0), 0.5
    else:
        items = yaw_pairs(args.source)
        rig, pairs = _load_pairs(args, [(str(l), str(r)) for l, r, _ in items])
        yaws = [y for _, _, y in items]
        offset, pitch, min_range = (args.offset_x, 0.0, args.height), math.radians(args.pitch), args.min_range
    mapper = TerrainMapper(rig, turret_offset=offset, pitch=pitch, matcher=args.matcher, min_range=min_range,
                           max_range=args.max_range)
    with _progress(len(pairs), "terrain", args.quiet) as bar:
        for (left, right), yaw in zip(pairs, yaws):
            mapper.add(left, right, yaw)
            bar.update(1)
    out = Path(args.output)
    files = mapper.save_pictures(out)
    files["cloud"] = mapper.save_ply(out / "terrain.ply")
    obs = mapper.obstacle_points()
    print(f"{len(mapper.frames)} turret positions, {len(mapper.points)} points "
          f"({len(obs)} above the floor) within {args.max_range:g} m")
    for name, path in files.items():
        print(f"  {name:<12} {path}")
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", default="stereors-out", help="output folder (default: %(default)s)")
    p.add_argument("--calibration", help="calibration file of `stereors calibrate`; pairs are rectified with it")
    p.add_argument("--focal", type=float, help="focal length of already rectified pairs, pixels")
    p.add_argument("--baseline", type=float, help="baseline of already rectified pairs, metres")
    p.add_argument("--cx", type=float, help="principal point x, pixels (default: image centre)")
    p.add_argument("--cy", type=float, help="principal point y, pixels (default: image centre)")
    p.add_argument("--matcher", default="sgbm", choices=("sgbm", "bm", "sad"), help="dense matcher (default: %(default)s)")
    p.add_argument("--synthetic", action="store_true", help="run on the built-in synthetic scene instead of files")
    p.add_argument("--seed", type=int, default=0, help="synthetic scene seed (default: %(default)s)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def _guarded(fn: Callable[[argparse.Namespace], int], name: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        try:
            return int(fn(args))
        except (OSError, ValueError, TypeError) as exc:  # StereoError is a ValueError
            print(f"stereors {name}: error: {exc}", file=sys.stderr)
            return 2

    return run


def add_measure_commands(sub: Any) -> None:
    """Register ``gap``, ``objects`` and ``terrain`` on the ``stereors`` subparsers."""
    gap = sub.add_parser("gap", help="measure the width of a gap ahead (Canny + Hough edge, range before and after it)")
    gap.add_argument("globs", nargs="*", metavar="GLOB", help="quoted LEFT_GLOB RIGHT_GLOB of the pairs (several = averaged)")
    _common(gap)
    gap.add_argument("--module", type=float, default=0.11, help="quantise to multiples of this, metres; 0 = off (default: %(default)s)")
    gap.add_argument("--max-angle", type=float, default=5.0, help="largest edge angle from horizontal, degrees")
    gap.add_argument("--width", type=float, default=0.22, help="synthetic gap width, metres")
    gap.add_argument("--near-edge", type=float, default=0.3, help="synthetic near-edge distance, metres")
    gap.add_argument("--frames", type=int, default=3, help="synthetic frames to average (default: %(default)s)")
    gap.set_defaults(func=_guarded(_gap, "gap"))

    obj = sub.add_parser("objects", help="distance and size of bright objects (threshold, blobs, pinhole model)")
    obj.add_argument("globs", nargs="*", metavar="GLOB", help="quoted LEFT_GLOB RIGHT_GLOB of the pairs")
    _common(obj)
    obj.add_argument("--threshold", default="otsu", type=lambda t: int(t) if t.isdigit() else t,
                     help="otsu, triangle or a gray level (default: %(default)s)")
    obj.add_argument("--scale", type=float, default=1.0, help="resize factor before detection, (0, 1]")
    obj.set_defaults(func=_guarded(_objects, "objects"))

    ter = sub.add_parser("terrain", help="360-degree terrain map from a turret sweep (per-yaw depth, one map)")
    ter.add_argument("source", nargs="?", default="", help="folder of left_yawDEG/right_yawDEG images, or a CSV left,right,yaw_deg")
    _common(ter)
    ter.add_argument("--height", type=float, default=0.3, help="camera height above the floor, metres")
    ter.add_argument("--offset-x", type=float, default=0.0, help="rig centre ahead of the turret axis, metres")
    ter.add_argument("--pitch", type=float, default=0.0, help="downward tilt of the rig, degrees")
    ter.add_argument("--min-range", type=float, default=0.3, help="nearest point kept, metres (sets the disparity search)")
    ter.add_argument("--max-range", type=float, default=3.0, help="farthest point kept, metres")
    ter.add_argument("--positions", type=int, default=12, help="synthetic turret positions (default: %(default)s)")
    ter.set_defaults(func=_guarded(_terrain, "terrain"))
