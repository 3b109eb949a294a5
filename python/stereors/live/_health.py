"""The live pipeline's health: what its threads count (frames in, processed, rejected), the
recent latencies and stage timings, and what went wrong, turned into a :class:`LiveStats`
snapshot on demand. Every method takes the one lock, so any thread may call any of them."""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from ..errors import StereoError
from ._result import LiveStats

__all__ = ["Health", "describe_error", "has_length"]

_WINDOW = 120  # results the latency and stage statistics are taken over
_FPS_SPAN = 3.0  # seconds the frame rate is measured over


def _clock(t: float) -> str:
    return time.strftime("%H:%M:%S", time.localtime(t))


def describe_error(exc: BaseException) -> str:
    """One line for the error a frame met: the message of the library's own checks, the type
    too for anything else (a bug or a cv2.error, whose last line says what OpenCV checked)."""
    if isinstance(exc, (StereoError, ValueError, TypeError, OSError)) and type(exc).__module__ != "cv2":
        return str(exc) or type(exc).__name__
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1] if text else ''}"


def has_length(source: Any) -> bool:
    """The source knows how many frames it holds (a file, not a camera)."""
    try:
        len(source)
    except TypeError:
        return False
    return True


class Health:
    """Counters and recent timings of one pipeline run.

    Parameters
    ----------
    stall_timeout : float
        Seconds without a frame after which the snapshot reports "no frames since ...".
    """

    def __init__(self, stall_timeout: float) -> None:
        self.lock = threading.Lock()
        self.stall = float(stall_timeout)
        self.frames_in = self.processed = self.rejected = 0
        self.done_times: deque[float] = deque(maxlen=2000)
        self.latencies: deque[float] = deque(maxlen=_WINDOW)
        self.stage: deque[dict[str, float]] = deque(maxlen=_WINDOW)
        self.last_frame: float | None = None
        self.started_at: float | None = None
        self.source_error: str | None = None
        self.step_error: str | None = None
        self.last_rejection: str | None = None
        self.source_alive = False
        self.source_done = False

    def start(self) -> None:
        with self.lock:
            self.started_at = time.time()

    def frame_arrived(self) -> None:
        with self.lock:
            self.frames_in += 1
            self.last_frame = time.time()
            self.source_alive = True
            self.source_error = None

    def source_failed(self, message: str) -> None:
        with self.lock:
            self.source_error = message
            self.source_alive = False

    def source_ended(self, count: int, source: Any) -> None:
        """The source's iterator ended after ``count`` frames: a file is done (short of its
        length is an error), a live source stopped (its newest note says why)."""
        with self.lock:
            self.source_alive = False
            if has_length(source):
                n = len(source)
                self.source_done = True
                if count < n:
                    self.source_error = f"the source ended after {count} of its {n} frames"
            else:
                notes = getattr(source, "notes", None) or []
                self.source_error = notes[-1] if notes else f"the source stopped delivering frames after {count}"

    def is_done(self) -> bool:
        with self.lock:
            return self.source_done

    def reject(self, message: str) -> None:
        """A frame was not processed (it did not fit the rig, a step failed on it)."""
        with self.lock:
            self.rejected += 1
            self.step_error = self.last_rejection = message

    def fail(self, message: str) -> None:
        """Something outside one frame went wrong (a thread, a subscriber)."""
        with self.lock:
            self.step_error = message

    def result_done(self, latency_ms: float, timings: dict[str, float]) -> None:
        with self.lock:
            self.processed += 1
            self.step_error = None
            self.done_times.append(time.monotonic())
            self.latencies.append(latency_ms)
            self.stage.append(timings)

    def snapshot(self, *, running: bool, queued: int, dropped: int, results_dropped: int) -> LiveStats:
        """The :class:`LiveStats` now: ``queued`` frames wait between the stages, ``dropped``
        were dropped by capture, ``results_dropped`` by slow subscribers."""
        now_mono, now = time.monotonic(), time.time()
        with self.lock:
            recent = [t for t in self.done_times if t > now_mono - _FPS_SPAN]
            span = min(_FPS_SPAN, now - self.started_at) if self.started_at is not None else 0.0
            fps = len(recent) / span if span > 0.2 else 0.0
            lat = np.asarray(self.latencies, np.float64)
            stages: dict[str, list[float]] = {}
            for t in self.stage:
                for k, v in t.items():
                    stages.setdefault(k, []).append(v)
            error = self.source_error or self.step_error
            finished = self.source_done and queued == 0 and self.processed + self.rejected + dropped >= self.frames_in
            if not finished and self.started_at is not None and running:
                since = self.last_frame if self.last_frame is not None else self.started_at
                if now - since > self.stall and not self.source_done:
                    stall = f"no frames since {_clock(since)}"
                    error = f"{error}; {stall}" if error else stall
            return LiveStats(
                fps=round(fps, 3),
                latency_ms_median=float(np.median(lat)) if lat.size else math.nan,
                latency_ms_p95=float(np.percentile(lat, 95)) if lat.size else math.nan,
                frames_in=self.frames_in,
                frames_processed=self.processed,
                frames_dropped=dropped,
                stage_ms={k: float(np.median(v)) for k, v in stages.items()},
                last_frame_time=self.last_frame,
                error=error,
                source_alive=self.source_alive,
                running=running,
                finished=finished,
                frames_rejected=self.rejected,
                results_dropped=results_dropped,
                last_rejection=self.last_rejection,
            )
