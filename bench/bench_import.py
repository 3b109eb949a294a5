"""What `import stereors` costs on top of `import cv2` (and with the first drop-in used),
in fresh interpreters: median of several runs, milliseconds.

    .venv/bin/python bench/bench_import.py [--runs 9]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

PROBE = (
    "import time; t0 = time.perf_counter(); import cv2; t1 = time.perf_counter(); import stereors; "
    "t2 = time.perf_counter(); stereors.StereoBM_create; t3 = time.perf_counter(); "
    "print(t1 - t0, t2 - t1, t3 - t2)"
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9)
    runs = ap.parse_args().runs
    rows = []
    for _ in range(runs):
        out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True).stdout
        rows.append([float(v) * 1000 for v in out.split()])
    cv2_ms, ours_ms, first_ms = (statistics.median(col) for col in zip(*rows, strict=False))
    print(
        f"import cv2: {cv2_ms:.1f} ms; import stereors after it: +{ours_ms:.1f} ms; "
        f"first use of stereors.StereoBM_create: +{first_ms:.1f} ms (median of {runs} fresh interpreters)"
    )


if __name__ == "__main__":
    main()
