"""The live pipeline end to end: frames of the synthetic room replayed at 30 fps (held in
memory, so rendering costs nothing) through ``stereors.live.Pipeline`` with the GED and
occupancy steps, at 320x240 and 640x480, for the drop-in StereoBM (with the maps' default
left-right checks, which need each pair's mirror matched too, and without them) and the
dense presets. The camera's mounting (30 cm, 3 degrees down) is given to the occupancy step,
as a robot that knows it does.

For each configuration, in a child process with RAYON_NUM_THREADS and cv2.setNumThreads set
to --threads:

* **30 fps**: the source delivers 30 frames per second for --seconds; reported are the results
  per second and the grab-to-result latency (median, 95th percentile) after a 1 s warm-up,
  and the frames dropped;
* **capacity**: the same with the source at 240 fps (the pipeline keeps the newest frames
  and drops the rest);
* **plain loop**: what a user writes without ``stereors.live``: on each frame in turn
  ``GEDMapper.compute`` then ``StereoOccupancyMapper.compute_all`` (the same settings), the
  grids integrated in log-odds. Each mapper matches the pair itself, and its mirror for its
  left-right check: 4 matches per frame where the pipeline makes 2 and hands them to both
  maps (the maps are identical, tests/test_live.py checks it). ratio = capacity / plain loop:
  the pipeline's advantage from sharing the match *and* from its threads;
* **shared loop**: the plain loop with the match shared as the pipeline does (2 matches per
  frame), no threads: ratio = capacity / shared loop is what the threads alone give.

    python bench/bench_live.py [--seconds 5] [--threads 2] [--only 320x240] [--matchers bm,dense]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

SIZES = ((320, 240), (640, 480))
# The maps' own defaults check left against right (GED also maps the right view), so each pair
# is matched twice (the pair and its mirror); "bm 1-match" turns both off: one match per pair.
ONE_MATCH = {"ged": {"lr_check": None, "reference": "left"}, "occupancy": {"lr_check": None}}
MATCHERS = (("bm", "bm", {}), ("bm 1-match", "bm", ONE_MATCH), ("dense_fast", "dense_fast", {}), ("dense", "dense", {}))
STEPS = ["ged", "occupancy"]
# The synthetic robot's camera: 30 cm above the floor, 3 degrees down (the occupancy step's units).
MOUNTING = {"camera_height": 0.3, "pitch": 3.0}


def _with_mounting(step_params: dict) -> dict:
    return {**step_params, "occupancy": {**MOUNTING, **step_params.get("occupancy", {})}}


def _frames(w: int, h: int, n: int = 6) -> list:
    from stereors import sources

    return list(sources.synthetic(n, width=w, height=h))


def _run_pipeline(frames: list, rig, matcher: str, step_params: dict, fps: float, seconds: float) -> dict:
    from stereors.live import Pipeline, paced

    done: list[tuple[float, float, float]] = []
    src = paced(frames, fps, loop=True)
    p = Pipeline(src, rig, steps=STEPS, matcher=matcher, step_params=step_params)
    p.subscribe(lambda r: done.append((time.perf_counter(), r.latency_ms, time.process_time())))
    t0 = time.perf_counter()
    with p:
        time.sleep(seconds + 1.0)
        stats = p.stats()
    steady = [(t, lat, cpu) for t, lat, cpu in done if t - t0 > 1.0]
    if len(steady) < 2:
        nan = float("nan")
        return {"fps": 0.0, "cpu_ms": nan, "lat_med": nan, "lat_p95": nan, "dropped": stats.frames_dropped}
    lats = sorted(lat for _, lat, _ in steady)
    return {
        "fps": (len(steady) - 1) / (steady[-1][0] - steady[0][0]),
        "cpu_ms": (steady[-1][2] - steady[0][2]) / (len(steady) - 1) * 1e3,
        "lat_med": statistics.median(lats),
        "lat_p95": lats[min(len(lats) - 1, int(round(0.95 * (len(lats) - 1))))],
        "dropped": stats.frames_dropped,
        "frames_in": stats.frames_in,
        "stage_ms": stats.stage_ms,
    }


def _loop_rate(one, frames: list, seconds: float) -> tuple[float, float]:
    """Frames per second and process CPU milliseconds per frame of ``one`` over the frames."""
    one(frames[0])  # warm-up
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        one(frames[n % len(frames)])
        n += 1
    return n / (time.perf_counter() - t0), (time.process_time() - c0) / n * 1e3


def _plain_loop(frames: list, rig, matcher: str, step_params: dict, seconds: float) -> tuple[float, float]:
    """The user's loop: the public mappers one after another, each matching on its own."""
    from stereors import GEDMapper, OccupancyGrid
    from stereors.batch._map_steps import OccupancyAccumulator
    from stereors.live import MatcherSettings
    from stereors.maps.stereo_occupancy import StereoOccupancyMapper

    settings = MatcherSettings.make(matcher, {})
    _, match = settings.build()
    n, b = settings.num_disparities, settings.block_size
    ged_params = {k: v for k, v in step_params.get("ged", {}).items()}
    occ_params = dict(step_params.get("occupancy", {}))
    height, pitch = occ_params.pop("camera_height"), math.radians(occ_params.pop("pitch"))
    # The live GED step's settings: its 5 x 5 grid to 5 m, no histogram equalisation.
    ged = GEDMapper(rig, matcher=match, num_disparities=n, block_size=b, equalize=False, **ged_params)
    occ = StereoOccupancyMapper(
        rig, matcher=match, num_disparities=n, block_size=b, camera_height=height, pitch=pitch, **occ_params
    )
    like = OccupancyGrid.empty((240, 240), resolution=0.05, origin=(-6.0, -6.0), frame="map")
    acc = OccupancyAccumulator()

    def one(f) -> None:
        ged.compute(f.left, f.right)
        acc.add({"grid": occ.compute_all(f.left, f.right, like=like, pose=f.pose).grid})
        acc.grid()

    return _loop_rate(one, frames, seconds)


def _shared_loop(frames: list, rig, matcher: str, step_params: dict, seconds: float) -> tuple[float, float]:
    """The pipeline's own steps and its shared match, one after another in one thread."""
    from stereors.kernels.gray import gray_u8
    from stereors.live import MatcherSettings
    from stereors.live._frame_disparity import FrameDisparity, match_pairs
    from stereors.live._steps import LiveSteps

    settings = MatcherSettings.make(matcher, {})
    _, match = settings.build()
    shared = FrameDisparity()
    steps = LiveSteps(rig, ("disparity", *STEPS), shared, settings.num_disparities, settings.block_size, step_params)

    def one(f) -> None:
        lg, rg = gray_u8(f.left, "left"), gray_u8(f.right, "right")
        _, known = match_pairs(match, lg, rg, steps.mirrored)
        shared.bind(match, known)
        steps.run(f, {})

    return _loop_rate(one, frames, seconds)


def child(threads: int, seconds: float, only: str | None, matchers: list[str]) -> None:
    import cv2

    cv2.setNumThreads(threads)
    rows = []
    for w, h in SIZES:
        if only and only != f"{w}x{h}":
            continue
        frames = _frames(w, h)
        from stereors.synthetic import seed000_rig

        rig = seed000_rig(w, h)
        for label, name, params in MATCHERS:
            if matchers and label.split()[0] not in matchers:
                continue
            step_params = _with_mounting(params)
            paced30 = _run_pipeline(frames, rig, name, step_params, 30.0, seconds)
            cap = _run_pipeline(frames, rig, name, step_params, 240.0, seconds)
            plain, plain_cpu = _plain_loop(frames, rig, name, step_params, seconds)
            shared, shared_cpu = _shared_loop(frames, rig, name, step_params, seconds)
            rows.append(
                {
                    "size": f"{w}x{h}",
                    "matcher": label,
                    "p30": paced30,
                    "cap": cap,
                    "plain": plain,
                    "plain_cpu": plain_cpu,
                    "shared": shared,
                    "shared_cpu": shared_cpu,
                }
            )
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(json.dumps(rows))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", help="one size, e.g. 320x240")
    ap.add_argument("--matchers", default="", help="comma-separated rows: bm, dense_fast, dense (default: all)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        return child(a.threads, a.seconds, a.only, [m for m in a.matchers.split(",") if m])
    env = dict(os.environ, RAYON_NUM_THREADS=str(a.threads), OPENBLAS_NUM_THREADS="1")
    cmd = [sys.executable, __file__, "--child", "--threads", str(a.threads), "--seconds", str(a.seconds)]
    if a.only:
        cmd += ["--only", a.only]
    if a.matchers:
        cmd += ["--matchers", a.matchers]
    load = os.getloadavg()[0]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    rows = json.loads(out)
    print(f"stereors live: synthetic room at 30 fps, steps {'+'.join(['match', *STEPS])}, threads {a.threads}, "
          f"{a.seconds:g} s per run; load average {load:.1f} before, {os.getloadavg()[0]:.1f} after")  # fmt: skip
    print(f"{'size':8} {'matcher':11} | {'fps@30':>6} {'lat med':>8} {'lat p95':>8} {'dropped':>7} | "
          f"{'capacity':>8} {'plain':>6} {'ratio':>6} {'shared':>6} {'ratio':>6} | "
          f"{'CPU ms/frame: live':>18} {'plain':>6} {'shared':>6}")  # fmt: skip
    for r in rows:
        p, c = r["p30"], r["cap"]
        print(f"{r['size']:8} {r['matcher']:11} | {p['fps']:6.1f} {p['lat_med']:6.0f}ms {p['lat_p95']:6.0f}ms "
              f"{p['dropped']:7d} | {c['fps']:8.1f} {r['plain']:6.1f} {c['fps'] / r['plain']:6.2f} "
              f"{r['shared']:6.1f} {c['fps'] / r['shared']:6.2f} | "
              f"{c['cpu_ms']:18.1f} {r['plain_cpu']:6.1f} {r['shared_cpu']:6.1f}")  # fmt: skip
    print("fps@30: results per second with the source at 30 fps; capacity: with the source at 240 fps;")
    print("plain: the public mappers called one after another, each matching on its own (GEDMapper.compute,")
    print("  StereoOccupancyMapper.compute_all); the pipeline matches each pair (and its mirror) once for both;")
    print("shared: the pipeline's steps with its shared match, in one thread (what the threads alone add);")
    print("ratio = capacity / that loop; CPU ms/frame: process CPU time per result (all threads), at capacity.")


if __name__ == "__main__":
    main()
