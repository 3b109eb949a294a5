"""The kernels' runtime: they work in a forked child (whether or not the parent used them,
and when the fork happens while a kernel runs in another thread), stop promptly on Ctrl-C,
and refuse work or memory they cannot have with a clear error instead of hanging or
aborting the interpreter.

Each scenario runs in its own interpreter with a timeout, so a regression fails the test
instead of hanging (or killing) the test run."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
import time

import pytest

# The kernels of the fork scenarios: name -> a deterministic result, from a common set-up.
_KERNELS = """
import numpy as np
import stereors

rng = np.random.default_rng(7)
L = rng.integers(0, 256, (96, 160), dtype=np.uint8)
R = np.roll(L, -6, axis=1)
RIG = stereors.StereoRig(focal_px=300.0, baseline=0.1, cx=80.0, cy=48.0, width=160, height=96)


def run(name):
    if name == "sad":
        return np.nan_to_num(stereors.sad_disparity(L, R, num_disparities=16, block_size=9)).tobytes()
    if name == "bm":
        return stereors.StereoBM_create(16, 9).compute(L, R).tobytes()
    if name == "sgbm":
        return stereors.StereoSGBM_create(0, 16, 5).compute(L, R).tobytes()
    if name == "sobel":
        return stereors.sobel_edges(L).tobytes()
    if name == "depth":
        d = L.astype(np.float32) + 1
        return stereors.disparity_to_depth(d, RIG).tobytes()
    if name == "dense":
        return np.nan_to_num(stereors.DenseStereo(16).compute(L, R).disparity).tobytes()
    raise ValueError(name)


NAMES = ["sad", "bm", "sgbm", "sobel", "depth", "dense"]
"""


def _python(code: str, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ),
    )


@pytest.mark.parametrize("parent_used", [True, False], ids=["after-use", "fresh"])
def test_a_fork_pool_gives_the_parents_results(parent_used):
    code = (
        _KERNELS
        + f"""
import multiprocessing
expected = {{n: run(n) for n in NAMES}} if {parent_used} else None
with multiprocessing.get_context("fork").Pool(2) as pool:
    got = dict(zip(NAMES, pool.map_async(run, NAMES).get(timeout=60)))
expected = expected or {{n: run(n) for n in NAMES}}
bad = [n for n in NAMES if got[n] != expected[n]]
print("differ:", bad)
assert not bad
"""
    )
    r = _python(code, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]


def test_a_fork_while_a_kernel_runs_in_another_thread_leaves_the_child_usable():
    code = (
        _KERNELS
        + """
import threading, time
expected = {n: run(n) for n in NAMES}
stop = threading.Event()

def busy():
    big_l = np.tile(L, (4, 4))
    big_r = np.tile(R, (4, 4))
    m = stereors.StereoSGBM_create(0, 64, 5)
    while not stop.is_set():
        m.compute(big_l, big_r)

t = threading.Thread(target=busy)
t.start()
time.sleep(0.3)  # inside a kernel call most of the time
for _ in range(3):
    pid = os.fork()
    if pid == 0:
        ok = all(run(n) == expected[n] for n in NAMES)
        os._exit(0 if ok else 1)
    deadline = time.monotonic() + 60
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            raise SystemExit("the child hung")
        time.sleep(0.05)
    assert os.waitstatus_to_exitcode(status) == 0, "the child's results differ"
    time.sleep(0.1)
stop.set()
t.join()
print("ok")
"""
    )
    r = _python("import os\n" + code, timeout=180)
    assert r.returncode == 0 and "ok" in r.stdout, r.stdout + r.stderr[-2000:]


def _interrupt_after_start(setup: str, call: str) -> tuple[str, float]:
    """Runs `call` in a child after `setup`, sends SIGINT 0.5 s into it, and returns what the
    child reported and the seconds from the signal to the report."""
    code = f"""
import sys, time
{setup}
print("ready", flush=True)
try:
    {call}
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""
    with subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as p:
        try:
            assert p.stdout is not None and p.stderr is not None
            first = p.stdout.readline().strip()
            assert first == "ready", first + p.stderr.read()[-2000:]
            time.sleep(0.5)
            start = time.monotonic()
            p.send_signal(signal.SIGINT)
            # Bounded: a call that ignores the signal fails here instead of running on.
            if not select.select([p.stdout], [], [], 10.0)[0]:
                return "no answer within 10 s", time.monotonic() - start
            report = p.stdout.readline().strip()
            elapsed = time.monotonic() - start
            p.wait(timeout=30)
            return report, elapsed
        finally:
            if p.poll() is None:
                p.kill()


def test_ctrl_c_stops_fit_ground_plane_within_a_second():
    # 500 000 points, 100 000 hypotheses: minutes of work if nothing stopped it.
    setup = """
import math
import numpy as np
import stereors
rig = stereors.StereoRig(focal_px=428.0, baseline=0.07, cx=499.5, cy=499.5, width=1000, height=1000)
v = np.arange(1000, dtype=np.float32)[:, None].repeat(1000, 1)
d = (0.07 / 0.3 * (v - 499.5) + np.random.default_rng(0).normal(0, 2, (1000, 1000))).astype(np.float32)
d[d <= 0] = np.nan
"""
    call = "stereors.fit_ground_plane(d, rig, iterations=100_000, max_points=500_000)"
    report, elapsed = _interrupt_after_start(setup, call)
    assert report == "interrupted" and elapsed < 1.0, (report, elapsed)


def test_ctrl_c_stops_a_large_sgbm_call_within_a_second():
    setup = """
import numpy as np
import stereors
rng = np.random.default_rng(0)
left = rng.integers(0, 256, (1000, 1500), dtype=np.uint8)
right = np.roll(left, -5, axis=1)
m = stereors.StereoSGBM_create(0, 256, 5)
"""
    report, elapsed = _interrupt_after_start(setup, "m.compute(left, right)")
    assert report == "interrupted" and elapsed < 1.0, (report, elapsed)


def test_ransac_iterations_are_capped_with_a_clear_error():
    import numpy as np

    import stereors

    rig = stereors.StereoRig(focal_px=428.0, baseline=0.07, cx=15.5, cy=15.5, width=32, height=32)
    d = np.full((32, 32), 5.0, np.float32)
    for its in (2**31 - 1, 2**63, 100_001, 0):
        with pytest.raises(ValueError, match="iterations must be from 1 to 100000"):
            stereors.fit_ground_plane(d, rig, iterations=its)


# The allocations of the cases, under an 8 GiB address-space cap: the inputs are
# np.zeros (pages never touched), the kernels must refuse before touching theirs.
_MEMORY = {
    "reproject_image_to_3d": "stereors.reproject_image_to_3d(np.zeros((25000, 25000), np.float32), np.eye(4))",
    "wls_filter": "stereors.wls_filter(np.zeros((20000, 20000), np.float32), np.zeros((20000, 20000), np.uint8))",
    "sobel_edges": "stereors.sobel_edges(np.zeros((40000, 40000), np.uint8))",
}


@pytest.mark.parametrize("name", sorted(_MEMORY))
def test_an_allocation_beyond_the_limit_is_refused_with_its_size(name):
    code = f"""
import resource
resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))
import numpy as np
import stereors
try:
    {_MEMORY[name]}
    print("returned")
except (MemoryError, ValueError) as e:
    print(type(e).__name__, e)
"""
    r = _python(code, timeout=120)
    assert r.returncode == 0, f"exit {r.returncode}: {r.stderr[-2000:]}"
    assert "StereoError" in r.stdout and "bytes) requested" in r.stdout, r.stdout
