"""cv2.StereoSGBM vs stereors.StereoSGBM, side by side in one run, on real image pairs, in all
four modes.

A child process is started per thread count with RAYON_NUM_THREADS set (rayon's pool is fixed
at first use) and cv2.setNumThreads set to the same number. In it, both libraries run on the
same inputs with calls interleaved (cv2, stereors, cv2, ...) so machine load hits both alike;
each time is the median of --runs calls after a warm-up, and the outputs are checked identical
first. Parameters are the typical ones: P1 = 8*cn*bs^2, P2 = 32*cn*bs^2, uniquenessRatio 10,
speckleWindowSize 100, speckleRange 2, disp12MaxDiff 1.

Peak memory: each (library, mode, size) call also runs alone in a fresh process, which reports
its peak resident memory minus its resident memory just before the call (inputs loaded): "cold"
as the first call of the process, "warm" after one call of another matcher of the same library
on a small crop (the steady state of a program that calls compute repeatedly; the cold figure
also holds the library's one-time costs, such as its code pages faulted in).

Besides the two acceptance sizes in the four modes, three users' settings are rows of their
own (3-channel Aloe after pyrDown with minDisparity 16, 96 disparities and blockSize 16 as in
OpenCV's stereo_match.py sample; the full 1282x1110 Aloe in gray with 240 disparities and
blockSize 2; KITTI colour in MODE_SGBM_3WAY with 240 disparities).

Prints two tables: first on the machine as it is, then with one core kept busy by another
process (a pure-Python spin loop pinned to the last core, started and stopped here): mode,
setting, cv2 ms, stereors ms, ratio cv2/stereors (medians), the load average at the start, and
(first table) the peak memory of each call in MiB, cold and warm.

    python bench/bench_stereosgbm.py [--runs 7] [--threads 2] [--channels 1] [--no-memory] [--no-busy]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path

import cv2
import numpy as np

from _timing import compare

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data")).resolve()

# (width, height, numDisparities, blockSize, pair): the two acceptance sizes, each on a
# real pair whose native size is at least as large.
CONFIGS = [
    (640, 480, 64, 5, ("middlebury2014_trainingQ_motorcycle", "im0.png", "im1.png")),
    (1280, 720, 128, 5, ("opencv_aloe", "aloeL.jpg", "aloeR.jpg")),
]
MODES = {"SGBM": 0, "HH": 1, "3WAY": 2, "HH4": 3}

# Users' settings: (label, mode, loader name, cv2 parameters). P1/P2 as the scripts set them.
USER_ROWS = [
    ("sample: Aloe/2 rgb md16 nd96 bs16", "SGBM", "aloe_pyrdown_rgb",
     dict(minDisparity=16, numDisparities=96, blockSize=16, P1=8 * 3 * 3**2, P2=32 * 3 * 3**2, disp12MaxDiff=1,
          uniquenessRatio=10, speckleWindowSize=100, speckleRange=32)),
    ("Aloe 1282x1110 gray nd240 bs2", "SGBM", "aloe_gray",
     dict(minDisparity=0, numDisparities=240, blockSize=2, P1=8 * 2**2, P2=32 * 2**2, disp12MaxDiff=1,
          uniquenessRatio=10, speckleWindowSize=100, speckleRange=2)),
    ("KITTI rgb 3WAY nd240 bs5", "3WAY", "kitti_rgb",
     dict(minDisparity=0, numDisparities=240, blockSize=5, P1=8 * 3 * 5**2, P2=32 * 3 * 5**2, disp12MaxDiff=1,
          uniquenessRatio=15, speckleWindowSize=0, speckleRange=2, preFilterCap=63)),
]  # fmt: skip


def load_user(name: str) -> tuple[np.ndarray, np.ndarray]:
    if name == "kitti_rgb":
        files = [DATA / "kitti2015_000046" / f"image_{k}_000046_10.png" for k in (2, 3)]
    else:
        files = [DATA / "opencv_aloe" / f for f in ("aloeL.jpg", "aloeR.jpg")]
    flag = cv2.IMREAD_GRAYSCALE if name == "aloe_gray" else cv2.IMREAD_COLOR
    imgs = [cv2.imread(str(f), flag) for f in files]
    if any(i is None for i in imgs):
        raise SystemExit(f"missing test data: {files}")
    if name == "aloe_pyrdown_rgb":
        imgs = [cv2.pyrDown(i) for i in imgs]
    return imgs[0], imgs[1]


def load(pair: tuple[str, str, str], size: tuple[int, int], channels: int) -> tuple[np.ndarray, np.ndarray]:
    folder, lname, rname = pair
    flag = cv2.IMREAD_GRAYSCALE if channels == 1 else cv2.IMREAD_COLOR
    imgs = [cv2.imread(str(DATA / folder / f), flag) for f in (lname, rname)]
    if any(i is None for i in imgs):
        raise SystemExit(f"missing test data in {DATA / folder}")
    return tuple(cv2.resize(i, size, interpolation=cv2.INTER_AREA) for i in imgs)  # type: ignore[return-value]


def params(nd: int, bs: int, cn: int, mode: int) -> dict:
    return dict(minDisparity=0, numDisparities=nd, blockSize=bs, P1=8 * cn * bs * bs, P2=32 * cn * bs * bs,
                disp12MaxDiff=1, uniquenessRatio=10, speckleWindowSize=100, speckleRange=2, mode=mode)  # fmt: skip


def matchers(nd: int, bs: int, cn: int, mode: int):
    import stereors  # after RAYON_NUM_THREADS is set

    p = params(nd, bs, cn, mode)
    return cv2.StereoSGBM.create(**p), stereors.StereoSGBM.create(**p)


def timing_child(threads: int, runs: int, channels: int) -> None:
    import stereors  # after RAYON_NUM_THREADS is set

    cv2.setNumThreads(threads)
    cases = []
    for w, h, nd, bs, pair in CONFIGS:
        left, right = load(pair, (w, h), channels)
        for name, mode in MODES.items():
            cases.append((name, f"{w}x{h} nd{nd} bs{bs}", left, right, params(nd, bs, channels, mode)))
    for label, name, loader, p in USER_ROWS:
        left, right = load_user(loader)
        cases.append((name, label, left, right, dict(p, mode=MODES[name])))
    rows = []
    for name, label, left, right, p in cases:
        theirs, ours = cv2.StereoSGBM.create(**p), stereors.StereoSGBM.create(**p)
        if not np.array_equal(theirs.compute(left, right), ours.compute(left, right)):
            raise SystemExit(f"outputs differ: {name} {label}")
        timed = compare(partial(theirs.compute, left, right), partial(ours.compute, left, right), runs)
        rows.append({"mode": name, "size": label, "cv2": timed.peer_s, "ours": timed.ours_s})
    print(json.dumps(rows))


def memory_child(lib: str, mode: int, config: int, threads: int, channels: int, warm: bool) -> None:
    cv2.setNumThreads(threads)
    w, h, nd, bs, pair = CONFIGS[config]
    left, right = load(pair, (w, h), channels)
    if warm:
        # One call of another matcher on a small crop first: the library's one-time costs
        # (code pages faulted in, thread pools) then fall before the measured call.
        crop_l, crop_r = (np.ascontiguousarray(i[:64, : nd + 96]) for i in (left, right))
        warm_m = matchers(nd, bs, channels, mode)[0 if lib == "cv2" else 1]
        warm_m.compute(crop_l, crop_r)
        del warm_m
    theirs, ours = matchers(nd, bs, channels, mode)
    m = theirs if lib == "cv2" else ours
    with open("/proc/self/statm") as f:
        before = int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    m.compute(left, right)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(max(peak - before, 0))


def run_child(args: list[str], threads: int) -> str:
    # OPENBLAS_NUM_THREADS: numpy's BLAS threads would otherwise spin beside both libraries.
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    return subprocess.run([sys.executable, __file__, *args], env=env, check=True, capture_output=True, text=True).stdout


def busy_core() -> subprocess.Popen:
    """Another process spinning on the last core, as a competing program would."""
    core = (os.cpu_count() or 1) - 1
    spin = f"import os; os.sched_setaffinity(0, {{{core}}})\nwhile True: pass"
    return subprocess.Popen([sys.executable, "-c", spin])


def table(rows: list[dict], title: str, mem: Callable[[dict], list[str]] | None) -> None:
    print(title)
    print(f"{'mode':5} {'setting':34} {'cv2 ms':>8} {'ours ms':>8} {'ratio':>6} {'cv2 MiB':>8} {'ours MiB':>8}"
          f" {'cv2 warm':>8} {'ours warm':>9}")  # fmt: skip
    for r in rows:
        m = mem(r) if mem is not None else ["", "", "", ""]
        print(f"{r['mode']:5} {r['size']:34} {r['cv2'] * 1e3:8.1f} {r['ours'] * 1e3:8.1f} {r['cv2'] / r['ours']:6.2f}"
              f" {m[0]:>8} {m[1]:>8} {m[2]:>8} {m[3]:>9}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--channels", type=int, choices=(1, 3), default=1)
    ap.add_argument("--no-memory", action="store_true")
    ap.add_argument("--no-busy", action="store_true", help="skip the table with one core kept busy")
    ap.add_argument("--timing-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--memory-child", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.timing_child:
        return timing_child(a.threads, a.runs, a.channels)
    if a.memory_child:
        lib, mode, config, warm = a.memory_child
        return memory_child(lib, int(mode), int(config), a.threads, a.channels, warm == "warm")
    common = ["--threads", str(a.threads), "--channels", str(a.channels)]
    timing = ["--timing-child", "--runs", str(a.runs), *common]
    load = os.getloadavg()
    rows = json.loads(run_child(timing, a.threads))

    def mem(r: dict) -> list[str]:
        config = next((i for i, c in enumerate(CONFIGS) if r["size"] == f"{c[0]}x{c[1]} nd{c[2]} bs{c[3]}"), None)
        if config is None:
            return ["", "", "", ""]
        return [f"{int(run_child(['--memory-child', lib, str(MODES[r['mode']]), str(config), warm, *common], a.threads)) / 2**20:8.1f}"
                for warm in ("cold", "warm") for lib in ("cv2", "ours")]  # fmt: skip

    head = f"threads {a.threads}, channels {a.channels} (user rows: their own), median of {a.runs} interleaved calls"
    table(
        rows, f"{head}; load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}", None if a.no_memory else mem
    )
    if a.no_busy:
        return
    busy = busy_core()
    try:
        load = os.getloadavg()
        rows = json.loads(run_child(timing, a.threads))
    finally:
        busy.kill()
        busy.wait()
    print()
    table(
        rows,
        f"{head}; one core kept busy by another process; load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}",
        None,
    )


if __name__ == "__main__":
    main()
