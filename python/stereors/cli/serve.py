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
from typing import Any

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
    from ..calibration.rig_files import load_rig
    from ..live import Pipeline, paced
    from ..sources import open_source
    from ..station import Station, is_loopback
    from ..station._auth import check_token_text

    if args.token is not None:
        check_token_text(args.token)  # before any camera is opened
    if args.loop and str(args.source).startswith("camera:"):
        raise ValueError("--loop replays a recording; a camera is live already")
    source = open_source(
        args.source, topics=tuple(args.topics) if args.topics else None, layout=args.layout, fps=args.fps
    )
    rig = load_rig(args.rig) if args.rig else source.rig
    if rig is None:
        raise ValueError(
            f"{args.source} carries no rig: give --rig FILE (stereors calibration, rig YAML, Middlebury/ETH3D "
            "calib.txt or KITTI calib_cam_to_cam.txt)"
        )
    if not str(args.source).startswith("camera:"):
        # A recording plays at its frame rate, as a camera would deliver it.
        source = paced(source, args.fps, loop=args.loop, preload=args.loop)
    pipeline = Pipeline(source, rig, steps=list(args.steps), matcher=args.matcher)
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
            written = station.save_session(args.output)
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"stereors serve: stopped; {', '.join(p.name for p in written)} written to {args.output}", flush=True)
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
    p.add_argument("--matcher", choices=list(LIVE_MATCHERS), default="bm", help="stereo matcher (tunable on the page)")
    g = p.add_argument_group("web server")
    g.add_argument("--host", default="127.0.0.1", help="address to listen on; any but loopback requires the token")
    g.add_argument("--port", type=_port, default=8000, help="TCP port (0: any free port, printed at start)")
    g.add_argument("--token", help="token required on every request (default: generated when --host is not loopback)")
    g.add_argument("--max-fps", type=positive, default=12.0, help="most frames per second sent to the page")
    g.add_argument("--max-depth", type=metres, default=5.0, help="far end of the depth colour bar and point cloud, m")
    s = p.add_argument_group("source")
    s.add_argument("--topics", nargs=2, metavar=("LEFT", "RIGHT"), help="image topics of a bag")
    s.add_argument("--layout", choices=("side-by-side", "top-bottom"), default="side-by-side", help="one-stream video")
    s.add_argument("--fps", type=positive, default=10.0, help="frame rate a recording is played at, frames per second")
    s.add_argument(
        "--loop", action="store_true", help="hold a recording in memory and play it again and again (demos, tests)"
    )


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
