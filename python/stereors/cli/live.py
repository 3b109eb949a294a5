"""``stereors live SOURCE --rig FILE``: the live pipeline (:class:`stereors.live.Pipeline`)
from the command line, with a status line (frame rate, latency, dropped frames) updated in
place, an optional MCAP recording of inputs and results, and an optional Foxglove stream;
until ``--duration`` / ``--frames`` / the end of a recording, or Ctrl-C."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from .options import add_command, add_output, positive, positive_int

__all__ = ["add_parser"]


def _param(text: str) -> tuple[str, Any]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    v = value.strip()
    if v.lower() in ("true", "false"):
        return name.strip(), v.lower() == "true"
    try:
        return name.strip(), int(v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name.strip()} takes an integer or true/false, got {v!r}") from None


def _status(s: Any) -> str:
    lat = "-" if math.isnan(s.latency_ms_median) else f"{s.latency_ms_median:.0f} ms (p95 {s.latency_ms_p95:.0f})"
    line = f"{s.fps:5.1f} fps  latency {lat}  frames {s.frames_processed}/{s.frames_in}  dropped {s.frames_dropped}"
    return f"{line}  [{s.error}]" if s.error else line


def _run(args: argparse.Namespace) -> int:
    from ..live import LiveRecording, Pipeline, paced
    from ..sources import open_source

    source: Any = open_source(args.source, topics=tuple(args.topics) if args.topics else None, layout=args.layout)
    if args.fps is not None:
        source = paced(source, args.fps, loop=args.loop)
    elif args.loop:
        raise ValueError("--loop replays a recording at --fps: give --fps too")
    params = dict(args.param or [])
    lidar = None
    if args.lidar_map:
        from ..maps.occupancy import OccupancyGrid

        if "occupancy" not in args.steps:
            raise ValueError("--lidar-map needs --steps ... occupancy")
        lidar = OccupancyGrid.load(args.lidar_map)
    pipeline = Pipeline(
        source, args.rig, steps=args.steps, matcher=args.matcher, matcher_params=params, lidar_map=lidar
    )
    recording = LiveRecording(args.record, pipeline.rig) if args.record else None
    bridge = None
    if args.foxglove:
        from ..live import FoxgloveBridge

        bridge = FoxgloveBridge(pipeline.rig, host=args.foxglove_host, port=args.foxglove_port)
        print(f"Foxglove: ws://{args.foxglove_host}:{bridge.port}", file=sys.stderr)
    for sub in (recording, bridge):
        if sub is not None:
            pipeline.subscribe(sub)
    tty = sys.stderr.isatty() and not args.quiet
    start = time.monotonic()
    how = "finished"
    try:
        pipeline.start()
        last_shown = 0.0
        while True:
            time.sleep(0.05)
            s = pipeline.stats()
            if tty and time.monotonic() - last_shown > 0.5:
                print("\r" + _status(s).ljust(100)[:150], end="", file=sys.stderr, flush=True)
                last_shown = time.monotonic()
            if args.frames is not None and s.frames_processed >= args.frames:
                how = f"{args.frames} frames"
                break
            if args.duration is not None and time.monotonic() - start >= args.duration:
                how = f"{args.duration:g} s"
                break
            if s.finished or not s.running:
                break
    except KeyboardInterrupt:
        how = "Ctrl-C"
    finally:
        pipeline.stop()
        if bridge is not None:
            bridge.close()
    if tty:
        print(file=sys.stderr)
    s = pipeline.stats()
    if recording is not None:
        recording.close()
    written = _write_outputs(Path(args.output), pipeline, s)
    seconds = time.monotonic() - start
    print(
        f"stopped ({how}) after {seconds:.1f} s: {s.frames_processed} of {s.frames_in} frames processed, "
        f"{s.frames_dropped} dropped; {_status(s)}"
    )
    print(f"written to {args.output}/: {', '.join(written)}")
    if recording is not None:
        print(f"recording: {args.record} ({recording.frames} frames)")
    if s.error and s.frames_processed == 0:
        print(f"stereors live: error: {s.error}", file=sys.stderr)
        return 1
    return 0


def _write_outputs(out: Path, pipeline: Any, stats: Any) -> list[str]:
    """The run's summary, its final matcher settings (FileStorage, read by the drop-ins and
    cv2) and the maps of the newest result."""
    from .._io import write_bytes_atomic
    from ..cloud import save_ply

    out.mkdir(parents=True, exist_ok=True)
    pipeline.save_matcher(out / "matcher.yml")
    name, params = pipeline.matcher_settings()
    figures = {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in dataclasses.asdict(stats).items()}
    summary = {**figures, "matcher": name, "matcher_params": params, "steps": list(pipeline.steps)}
    write_bytes_atomic(out / "summary.json", json.dumps(summary, indent=1, default=str).encode())
    written = ["summary.json", "matcher.yml"]
    r = pipeline.latest()
    if r is not None and r.occupancy is not None:
        r.occupancy.save(out / "map.yaml")
        written.append("map.yaml")
    if r is not None and r.terrain is not None:
        save_ply(out / "terrain.ply", *r.terrain)
        written.append("terrain.ply")
    return written


def add_parser(sub: Any) -> None:
    from ..live import LIVE_MATCHERS, STEPS

    p = add_command(
        sub,
        "live",
        "run the live pipeline: cameras (or a replay) to disparity and maps, in real time",
        "Run SOURCE (camera:L,R for two USB cameras, camera:N for a side-by-side one, a video, "
        "a bag with --topics, synthetic:N) through rectification, matching and the chosen maps "
        "in concurrent threads, showing frame rate, latency and dropped frames. Ctrl-C stops. At the "
        "end, -o gets summary.json, the matcher settings (matcher.yml) and the newest maps.",
    )
    p.add_argument("source", metavar="SOURCE")
    p.add_argument("--rig", help="calibration file or rig YAML (default: the source's own rig)")
    p.add_argument("--steps", nargs="+", choices=STEPS, default=["disparity"], help="maps to compute per frame")
    p.add_argument("--matcher", choices=sorted(LIVE_MATCHERS), default="bm", help="stereo matcher")
    p.add_argument(
        "--param",
        action="append",
        type=_param,
        metavar="NAME=VALUE",
        help="a matcher parameter (cv2's names for bm/sgbm, e.g. numDisparities=64); repeatable",
    )
    p.add_argument(
        "--lidar-map",
        metavar="MAP.yaml",
        help="occupancy: a map_server LIDAR map the stereo map is made over and fused into",
    )
    p.add_argument("--record", metavar="OUT.mcap", help="record the inputs and results to an MCAP file")
    p.add_argument("--duration", type=positive, help="stop after this many seconds")
    p.add_argument("--frames", type=positive_int, help="stop after this many processed frames")
    p.add_argument("--fps", type=positive, help="replay a recording at this frame rate (as a camera would deliver it)")
    p.add_argument("--loop", action="store_true", help="with --fps: replay the recording again and again")
    p.add_argument("--topics", nargs=2, metavar=("LEFT", "RIGHT"), help="image topics of a bag")
    p.add_argument(
        "--layout", choices=("side-by-side", "top-bottom"), default="side-by-side", help="one-stream video layout"
    )
    p.add_argument("--foxglove", action="store_true", help="also stream to Foxglove (foxglove-sdk WebSocket server)")
    p.add_argument("--foxglove-host", default="127.0.0.1", help="address the Foxglove server listens on")
    p.add_argument("--foxglove-port", type=int, default=8765, help="port of the Foxglove server")
    add_output(p, "live")
    p.add_argument("--quiet", action="store_true", help="no status line")
    p.set_defaults(func=_run)
