"""The fuzz suite: every public function, class, method and CLI subcommand called with wrong
types, dtypes, shapes, extreme numbers and corrupted files, in worker subprocesses (a batch
of cases each; a crashing or hanging case is found by the worker's "case started" lines and
confirmed alone). A case passes when the call returns or raises TypeError / ValueError
(StereoError) / MemoryError; the CLI when it returns an exit code. Any other exception, an
abort, a segfault, a Rust panic or a case running past the time limit fails.

Case counts scale with HYPOTHESIS_PROFILE (``ci``: 2,210 cases, about two minutes on an idle
2-core machine; ``thorough``: 124,000 cases). Per-family counts are printed at the end of the module and written to
the JSON file named by FUZZ_COUNTS_FILE when it is set.
"""

from __future__ import annotations

import json
import os
import random
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import fuzz_targets as ft

WORKER = Path(__file__).with_name("fuzz_worker.py")
CASE_TIMEOUT = float(os.environ.get("FUZZ_CASE_TIMEOUT", "30"))
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "default")
# (batches, cases per batch) per family and profile
PLAN = {
    "default": {"arrays": (2, 150), "scalars": (2, 150), "files": (2, 80), "CLI": (1, 20)},
    "ci": {"arrays": (3, 300), "scalars": (3, 300), "files": (3, 120), "CLI": (2, 25)},
    "thorough": {"arrays": (150, 400), "scalars": (120, 400), "files": (60, 250), "CLI": (40, 25)},
}[PROFILE]
COUNTS: dict[str, Counter[str]] = {f: Counter() for f in ft.FAMILIES}

TARGETS = ft.targets()
CALLABLE = [name for name, params in TARGETS]
FILE_TARGETS = ft.file_targets()
COMMANDS = ft.cli_commands()


def draw_cases(family: str, seed: int, size: int) -> list[list[Any]]:
    """``size`` cases of ``family`` drawn from ``seed`` (indices into the pools of fuzz_targets)."""
    rnd = random.Random(seed)
    big = 1 << 16
    if family == "arrays":
        return [["arrays", rnd.choice(CALLABLE), *(rnd.randrange(big) for _ in range(5))] for _ in range(size)]
    if family == "scalars":
        return [
            ["scalars", rnd.choice(CALLABLE), rnd.randrange(big), rnd.randrange(len(ft.SCALARS))] for _ in range(size)
        ]
    if family == "files":
        return [["files", rnd.choice(FILE_TARGETS), rnd.randrange(big), rnd.randrange(20), rnd.randrange(big)]
                for _ in range(size)]  # fmt: skip
    commands = sorted(COMMANDS)
    return [
        ["CLI", rnd.choice(commands), [[rnd.randrange(big), rnd.randrange(big)] for _ in range(rnd.randrange(1, 5))]]
        for _ in range(size)
    ]


def _spawn(cases: list[Any], folder: Path) -> tuple[subprocess.Popen[bytes], Path]:
    path = folder / f"cases{time.monotonic_ns()}.json"
    path.write_text(json.dumps(cases))
    err = open(folder / "stderr.txt", "wb")
    env = {**os.environ, "PYTHONFAULTHANDLER": "1", "RUST_BACKTRACE": "0"}
    proc = subprocess.Popen(
        [sys.executable, str(WORKER), str(path)], stdout=subprocess.PIPE, stderr=err, env=env, start_new_session=True
    )
    err.close()
    return proc, folder / "stderr.txt"


def _run(cases: list[Any], folder: Path) -> dict[int, dict[str, Any]]:
    """Outcomes of ``cases`` (index -> outcome) from one worker; stops at a crash or a hang,
    whose case gets kind "crash" / "hang"."""
    proc, err = _spawn(cases, folder)
    assert proc.stdout is not None
    results: dict[int, dict[str, Any]] = {}
    current, buf, last = -1, b"", time.monotonic()
    limit = CASE_TIMEOUT + 30  # the first case also waits for the imports
    try:
        while True:
            ready, _, _ = select.select([proc.stdout], [], [], 1.0)
            if ready:
                chunk = os.read(proc.stdout.fileno(), 1 << 16)
                if not chunk:
                    break
                buf += chunk
                *lines, buf = buf.split(b"\n")
                for line in lines:
                    tag, i, *rest = line.decode().split(" ", 2)
                    if tag == "S":
                        current, last, limit = int(i), time.monotonic(), CASE_TIMEOUT
                    else:
                        results[int(i)] = json.loads(rest[0])
                        current = -1
            elif time.monotonic() - last > limit:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                results[max(current, 0)] = {"kind": "hang", "t": round(time.monotonic() - last, 1)}
                return results
        code = proc.wait()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stdout.close()
    if current >= 0:
        tail = err.read_text(errors="replace")[-1500:]
        results[current] = {"kind": "crash", "code": code, "stderr": tail}
    elif len(results) < len(cases):
        results[len(results)] = {"kind": "crash", "code": code, "stderr": err.read_text(errors="replace")[-1500:]}
    return results


def run_batch(cases: list[Any]) -> list[dict[str, Any]]:
    """Every case's outcome; after a crash or a hang the case is re-run alone to confirm it,
    and the rest of the batch goes on in a new worker."""
    out: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rest = list(cases)
        while rest:
            res = _run(rest, folder)
            n = len(res)
            for i in range(n):
                outcome = res[i]
                if outcome["kind"] in ("crash", "hang") and len(rest) > 1:
                    alone = _run([rest[i]], folder).get(0, outcome)
                    outcome = alone if alone["kind"] in ("crash", "hang") else {**alone, "flaky": outcome["kind"]}
                out.append(outcome)
            rest = rest[n:]
    return out


def _check(family: str, cases: list[Any]) -> None:
    outcomes = run_batch([list(c) for c in cases])
    bad = []
    for case, o in zip(cases, outcomes, strict=True):
        COUNTS[family]["cases"] += 1
        COUNTS[family][o["kind"]] += 1
        if o["kind"] in ("bad", "crash", "hang") or "flaky" in o:
            bad.append((case, o))
    if bad and os.environ.get("FUZZ_FAIL_FILE"):
        with open(os.environ["FUZZ_FAIL_FILE"], "a") as fh:
            fh.writelines(json.dumps([c, o]) + "\n" for c, o in bad)
    assert not bad, "\n".join(f"{c!r}: {json.dumps(o)[:900]}" for c, o in bad[:10]) + f"\n({len(bad)} failing cases)"


def _fuzz(family: str) -> Any:
    batches, size = PLAN[family]

    @settings(
        max_examples=batches,
        deadline=None,
        phases=[Phase.explicit, Phase.reuse, Phase.generate],  # a failing case is named exactly: no shrinking
        suppress_health_check=list(HealthCheck),
        database=None,
    )
    @given(st.integers(0, 2**32 - 1))
    def test(seed: int) -> None:
        _check(family, draw_cases(family, seed, size))

    return test


test_fuzz_arrays = _fuzz("arrays")
test_fuzz_scalars = _fuzz("scalars")
test_fuzz_files = _fuzz("files")
test_fuzz_cli = _fuzz("CLI")


def test_every_public_name_is_a_fuzz_target() -> None:
    import stereors

    named = {t.split(".")[0].split("#")[0] for t in CALLABLE}
    constants = {n for n in stereors.__all__ if isinstance(getattr(stereors, n), int)}
    assert set(stereors.__all__) - constants - {"StereoError"} <= named
    assert {"OccupancyGrid.load", "StereoBM.load", "StereoSGBM.load", "load_ply", "read_hokuyo_log"} <= set(
        FILE_TARGETS
    )
    from stereors.cli import SUBCOMMANDS

    assert set(SUBCOMMANDS) - {"demo"} <= set(COMMANDS)  # demo: every option valid, runs the demo (test_cli_demo)


@pytest.fixture(scope="module", autouse=True)
def _report_counts(request: pytest.FixtureRequest) -> Any:
    yield
    total = {f: dict(c) for f, c in COUNTS.items() if c}
    line = "fuzz cases per family: " + "; ".join(
        f"{f} {c.get('cases', 0)} ({', '.join(f'{k} {v}' for k, v in sorted(c.items()) if k != 'cases')})"
        for f, c in total.items()
    )
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:  # shown whatever the capture mode
        reporter.write_line("\n" + line)
    if os.environ.get("FUZZ_COUNTS_FILE"):
        Path(os.environ["FUZZ_COUNTS_FILE"]).write_text(json.dumps({"profile": PROFILE, "counts": total}, indent=1))
