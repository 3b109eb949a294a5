"""``stereors run PIPELINE SOURCE... -o OUT``: one pipeline over whole recordings (image
folders, videos, side-by-side videos, ROS 1 / ROS 2 bags, cameras), with a progress bar,
per-frame files, a summary per recording, the accumulated map of a map pipeline, and
optionally an MCAP recording of the results; resumable, and parallel over local processes
(``--workers``) or a Dask cluster (``--dask``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import cv2

from ..errors import StereoError
from ..matching.registry import MATCHERS

__all__ = ["add_run_command"]

# Command-line option -> pipeline parameter; each pipeline takes the ones in its PARAMS.
_OPTIONS = (
    "matcher",
    "num_disparities",
    "block_size",
    "format",
    "pictures",
    "max_depth",
    "camera_height",
    "pitch",
    "resolution",
    "max_range",
    "map_size",
    "min_range",
    "turret_height",
    "rows",
    "cols",
    "far",
    "module",
)


def _fail(message: str) -> int:
    print(f"stereors run: {message}", file=sys.stderr)
    return 2


def _out_folders(out: Path, names: list[str]) -> list[Path]:
    if len(names) == 1:
        return [out]
    seen: dict[str, int] = {}
    folders = []
    for n in names:
        k = seen.get(n, 0)
        seen[n] = k + 1
        folders.append(out / (n if k == 0 else f"{n}_{k}"))
    return folders


def _run(args: argparse.Namespace) -> int:
    from ..batch import McapResults, run
    from ..batch._pipelines import PIPELINES
    from ..sources import open_source

    try:
        return _run_checked(args, run, PIPELINES, open_source, McapResults)
    except KeyboardInterrupt:
        print("\nstereors run: interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    except (StereoError, ValueError, TypeError, OSError) as exc:
        return _fail(str(exc))
    except cv2.error as exc:  # OpenCV's own checks, e.g. of matcher settings
        return _fail(f"OpenCV: {str(exc).strip().splitlines()[-1]}")


def _run_checked(args: argparse.Namespace, run: Any, pipelines: Any, open_source: Any, mcap_cls: Any) -> int:
    accepted = pipelines[args.pipeline].PARAMS
    params: dict[str, Any] = {}
    for name in _OPTIONS:
        value = getattr(args, name)
        if value is None:
            continue
        if name not in accepted:
            return _fail(f"pipeline {args.pipeline} takes no --{name.replace('_', '-')}")
        params[name] = value
    opts = dict(
        topics=tuple(args.topics) if args.topics else None,
        layout=args.layout,
        tolerance=args.tolerance,
        fps=args.fps,
        max_frames=args.max_frames,
        poses=args.poses,
    )
    srcs = [open_source(s, **opts) for s in args.sources]
    folders = _out_folders(Path(args.output), [s.name for s in srcs])
    if args.mcap and len(srcs) > 1:
        return _fail("--mcap takes one SOURCE (write one MCAP file per recording)")
    for src, folder in zip(srcs, folders, strict=False):
        r = run(
            args.pipeline,
            src,
            folder,
            rig=args.rig,
            workers=args.workers,
            dask=args.dask,
            segment=args.segment,
            resume=not args.no_resume,
            progress=not args.no_progress,
            keep_data=bool(args.mcap),
            retries=args.retries,
            **params,
        )
        if args.mcap:
            with mcap_cls(args.mcap) as writer:
                last = 0
                for res in r:
                    writer.write(res, points_frame="map" if args.pipeline == "terrain" else None)
                    last = res.stamp_ns
                if getattr(r, "accumulated", None) is not None and args.pipeline == "occupancy":
                    writer.write_map(r.accumulated.grid(), last)
        else:
            for _ in r:
                pass
        s = r.summary
        for note in s["notes"]:
            print(f"note: {note}", file=sys.stderr)
        maps = ", ".join(str(s[k]) for k in ("map", "cloud") if k in s)
        print(
            f"{src.name}: {s['frames']} frames ({s['computed']} computed, {s['resumed']} resumed) in "
            f"{s['seconds']:.1f} s, {s['fps']:.2f} frames/s -> {folder}" + (f" (map: {maps})" if maps else "")
        )
    if args.mcap:
        print(f"results recording: {args.mcap}")
    return 0


def add_run_command(sub: Any) -> None:
    from ..batch._pipelines import PIPELINES
    from .options import add_command

    p = add_command(
        sub,
        "run",
        "run a pipeline over whole recordings (folders, videos, bags)",
        "Run PIPELINE over every frame of each SOURCE: a folder with left/ and right/ "
        "images, LEFT_GLOB,RIGHT_GLOB, a side-by-side video, LEFT.mp4,RIGHT.mp4, a ROS 1 .bag or ROS 2 "
        "bag (with --topics), camera:0,1 / camera:0, or synthetic:N. A rerun into the same -o "
        "resumes: finished frames are skipped.",
    )
    p.add_argument("pipeline", choices=list(PIPELINES))
    p.add_argument("sources", nargs="+", metavar="SOURCE")
    p.add_argument(
        "-o", "--output", default="stereors-run", help="output folder (one subfolder per SOURCE when several)"
    )
    p.add_argument("--rig", help="calibration file or rig YAML (default: the bag's CameraInfo)")
    p.add_argument("--topics", nargs=2, metavar=("LEFT", "RIGHT"), help="image topics of a bag")
    p.add_argument(
        "--tolerance", type=float, default=0.005, help="bag pairing: largest stamp difference, s (default: %(default)s)"
    )
    p.add_argument(
        "--layout", choices=("side-by-side", "top-bottom"), default="side-by-side", help="one-stream video layout"
    )
    p.add_argument("--fps", type=float, default=10.0, help="frame rate giving image folders their timestamps")
    p.add_argument(
        "--poses", metavar="CSV", help="image folders: x,y,yaw per pair (metres, radians), for the map pipelines"
    )
    p.add_argument("--max-frames", type=int, help="stop a live camera after this many frames")
    p.add_argument("--matcher", choices=sorted(MATCHERS), help="stereo matcher (default: the pipeline's own)")
    p.add_argument("--num-disparities", type=int, help="disparities searched, pixels (default: the pipeline's own)")
    p.add_argument("--block-size", type=int, help="matching window, pixels (default: the matcher's own)")
    p.add_argument(
        "--format", choices=("png", "npy"), help="disparity/depth files: 16-bit PNG (default) or float32 .npy"
    )
    p.add_argument(
        "--pictures", action="store_const", const=True, help="disparity / depth: also colour-coded disparity PNGs"
    )
    p.add_argument("--max-depth", type=float, help="cloud: farthest point kept, metres")
    p.add_argument("--camera-height", type=float, help="occupancy: metres above the floor (with --pitch)")
    p.add_argument("--pitch", type=float, help="occupancy / terrain: downward tilt, degrees")
    p.add_argument("--resolution", type=float, help="occupancy: metres per cell")
    p.add_argument("--max-range", type=float, help="occupancy / terrain: farthest point mapped, metres")
    p.add_argument("--map-size", type=float, help="occupancy: side of the square map, metres")
    p.add_argument("--min-range", type=float, help="terrain / gap: nearest point, metres")
    p.add_argument("--turret-height", type=float, help="terrain: camera height, metres")
    p.add_argument("--rows", type=int, help="ged: grid rows")
    p.add_argument("--cols", type=int, help="ged: grid columns")
    p.add_argument("--far", type=float, help="ged: 'nothing found' depth, metres")
    p.add_argument("--module", type=float, help="gap: width quantum, metres")
    p.add_argument("--workers", type=int, default=1, help="local worker processes (default: %(default)s)")
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on the Dask scheduler at ADDRESS, or 'local' for a LocalCluster of --workers processes",
    )
    p.add_argument("--segment", type=int, help="frames per parallel task")
    p.add_argument("--retries", type=int, default=2, help="further tries of a failed task (default: %(default)s)")
    p.add_argument("--mcap", metavar="OUT.mcap", help="also write the results as an MCAP recording (ROS 2 messages)")
    p.add_argument("--no-resume", action="store_true", help="compute every frame again")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


add_parser = add_run_command  # the name every cli module registers its subcommand with
