"""``stereors serve SOURCE --rig FILE``: the live pipeline with the control-station web page.

Binds 127.0.0.1 (this machine only) unless ``--host`` is given; any other host requires a
token on every request, generated and printed at start unless ``--token`` gives one. When the
server stops (Ctrl-C), the matcher settings, the last snapshot and the map are written to
``-o``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any

# The same --param parsing and the same -o files as `stereors live`.
from .live import _param as param_option
from .live import _write_outputs as write_outputs
from .options import add_command, add_output, metres, positive

__all__ = ["add_parser"]

_DEFAULT_STEPS = ("depth", "ged", "occupancy")


def _port(text: str) -> int:
    if not text.strip().isdigit() or int(text) > 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535 (0: any free port), got {text!r}")
    return int(text)


def _stop_like_ctrl_c(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _serve(args: argparse.Namespace) -> int:
    from .._io import write_bytes_atomic
    from ..live import Pipeline, paced
    from ..sources import open_source
    from ..station import Station, is_loopback
    from ..station._auth import check_token_text

    if args.token is not None:
        check_token_text(args.token)  # before any camera is opened
    if args.loop and args.fps is None:
        raise ValueError("--loop replays a recording at --fps: give --fps too")
    source: Any = open_source(args.source, topics=tuple(args.topics) if args.topics else None, layout=args.layout)
    if args.fps is not None:
        source = paced(source, args.fps, loop=args.loop)
    pipeline = Pipeline(
        source, args.rig, steps=list(args.steps), matcher=args.matcher, matcher_params=dict(args.param or [])
    )
    station = Station(
        pipeline, host=args.host, port=args.port, token=args.token, max_fps=args.max_fps, max_depth=args.max_depth
    )
    station.bind()  # before printing, so --port 0 prints the real port
    print(f"stereors serve: open {station.url}", flush=True)
    if station.token is not None and args.token is None:
        print(f"stereors serve: token {station.token} (every request needs it)", flush=True)
    if not is_loopback(args.host):
        print(
            f"stereors serve: listening on {args.host}: anyone on the network with the token can see and tune "
            "the robot's cameras",
            file=sys.stderr,
            flush=True,
        )
    # uvicorn stops gracefully on SIGINT / SIGTERM and then raises the signal again; SIGTERM
    # (a service manager's stop) then ends the session like Ctrl-C, so its files are written.
    previous = signal.signal(signal.SIGTERM, _stop_like_ctrl_c)
    try:
        with pipeline:
            try:
                station.serve()
            except KeyboardInterrupt:
                pass
    finally:
        signal.signal(signal.SIGTERM, previous)
    written = write_outputs(Path(args.output), pipeline, pipeline.stats())
    snapshot = station.snapshot()
    if snapshot is not None:
        write_bytes_atomic(Path(args.output) / "snapshot.png", snapshot)
        written.append("snapshot.png")
    print(f"stereors serve: stopped; written to {args.output}/: {', '.join(written)}", flush=True)
    return 0


def _add_arguments(p: argparse.ArgumentParser) -> None:
    from ..live import LIVE_MATCHERS, STEPS

    p.add_argument(
        "source",
        metavar="SOURCE",
        help="camera:0,1 / camera:0 (side-by-side), a video, LEFT.mp4,RIGHT.mp4, a bag (with --topics), an image "
        "folder or synthetic:N",
    )
    p.add_argument(
        "--rig",
        metavar="FILE",
        help="stereors calibration (frames are rectified with it) or rig YAML (default: the rig the source carries)",
    )
    p.add_argument(
        "--steps",
        nargs="+",
        choices=STEPS,
        default=list(_DEFAULT_STEPS),
        metavar="STEP",
        help=f"what to compute and show, any of {', '.join(STEPS)} (disparity always)",
    )
    add_output(p, "serve")
    p.add_argument(
        "--matcher", choices=sorted(LIVE_MATCHERS), default="bm", help="stereo matcher (tunable on the page)"
    )
    p.add_argument(
        "--param",
        action="append",
        type=param_option,
        metavar="NAME=VALUE",
        help="a matcher parameter to start with (cv2's names for bm/sgbm, e.g. numDisparities=64); repeatable",
    )
    g = p.add_argument_group("web server")
    g.add_argument("--host", default="127.0.0.1", help="address to listen on; any but loopback requires the token")
    g.add_argument("--port", type=_port, default=8000, help="TCP port (0: any free port, printed at start)")
    g.add_argument("--token", help="token required on every request (default: generated when --host is not loopback)")
    g.add_argument("--max-fps", type=positive, default=12.0, help="most frames per second sent to the page")
    g.add_argument("--max-depth", type=metres, default=5.0, help="far end of the depth colour bar and point cloud, m")
    s = p.add_argument_group("source")
    s.add_argument("--topics", nargs=2, metavar=("LEFT", "RIGHT"), help="image topics of a bag")
    s.add_argument("--layout", choices=("side-by-side", "top-bottom"), default="side-by-side", help="one-stream video")
    s.add_argument("--fps", type=positive, help="replay a recording at this frame rate (as a camera would deliver it)")
    s.add_argument("--loop", action="store_true", help="with --fps: replay the recording again and again")


def add_parser(sub: Any) -> None:
    """Register ``stereors serve``."""
    p = add_command(
        sub,
        "serve",
        "live pipeline with a control-station web page",
        "Run the live pipeline on SOURCE and serve a web page with its views (left image, disparity and "
        "depth with colour bars, GED grid, occupancy grid with the robot, objects, gap, terrain), a matcher "
        "tuning panel and downloads. Binds 127.0.0.1 unless --host is given; any other host requires a token "
        "on every request. On Ctrl-C the matcher settings, the last snapshot and the map are written to -o. "
        "Distances in metres.",
    )
    _add_arguments(p)
    p.set_defaults(func=_serve)
