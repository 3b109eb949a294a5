"""The live pipeline: grab -> rectify -> match -> maps -> publish, in four threads joined by
bounded hand-overs, so capture, matching (whose kernels release the GIL), the map steps and
the subscribers (recorder, Foxglove) overlap instead of waiting for one another.

Back-pressure: the map stage waits for room in nothing; the match stage waits for room in
the (small) queue to the map stage; capture never waits - when the match stage is behind,
the oldest waiting frame is dropped and counted, so the queue stays bounded and the result
shown is always of a recent frame. Subscribers get results through their own bounded
queue; a slow one loses results (counted), it never slows the pipeline.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from ..errors import StereoError
from ..kernels.gray import gray_u8
from ..maps.occupancy import OccupancyGrid
from ..rig import StereoRig
from ..sources import Frame
from ._matcher import LIVE_MATCHERS, MatcherSettings, load_settings
from ._queue import Handover
from ._result import LiveResult, LiveStats
from ._steps import STEPS, FrameDisparity, LiveSteps, match_pairs

__all__ = ["Pipeline"]

_POLL = 0.05  # seconds a waiting thread sleeps before looking at the stop flag again
_WINDOW = 120  # results the latency and stage statistics are taken over
_FPS_SPAN = 3.0  # seconds the frame rate is measured over


def _clock(t: float) -> str:
    return time.strftime("%H:%M:%S", time.localtime(t))


def _rig_of(value: Any, source: Any) -> tuple[StereoRig, Any]:
    """The rectified rig and the Rectifier (None when the frames are rectified already)."""
    from ..calibration import Rectifier, StereoCalibration

    if value is None:
        value = getattr(source, "rig", None)
        if value is None:
            raise ValueError("a rig is needed: the source carries none (give --rig FILE, or rig_or_calibration)")
    if isinstance(value, str | os.PathLike):
        from ..calibration.rig_files import load_rig

        value = load_rig(os.fspath(value))
    if isinstance(value, StereoCalibration):
        return value.rig, Rectifier(value)
    if isinstance(value, StereoRig):
        return value, None
    raise TypeError(
        f"rig_or_calibration must be a StereoRig, a StereoCalibration or a file path, got {type(value).__name__}"
    )


class _Item:
    """A frame on its way from the match stage to the map stage."""

    __slots__ = ("frame", "grab", "timings", "disparity", "known", "matcher", "version", "name", "settings")

    def __init__(self, frame: Frame, grab: float) -> None:
        self.frame, self.grab = frame, grab
        self.timings: dict[str, float] = {}
        self.disparity: np.ndarray | None = None
        self.known: list[Any] = []
        self.matcher: Any = None
        self.version = 0
        self.name = ""
        self.settings: MatcherSettings | None = None


class Pipeline:
    """Frames from ``source`` to maps, live.

    Parameters
    ----------
    source : iterable of stereors.sources.Frame
        Any source of :mod:`stereors.sources` (a camera, a video, a bag, synthetic frames,
        :func:`stereors.live.paced` for a replay at a frame rate).
    rig_or_calibration : StereoRig, StereoCalibration, path or None
        A rig (the frames are rectified already), a calibration (each frame is rectified
        with it) or a file :func:`stereors.calibration.rig_files.load_rig` reads; None takes
        the source's own rig (bags with CameraInfo, synthetic frames).
    steps : sequence of str
        From :data:`stereors.live.STEPS`: ``"disparity"`` (always computed), ``"depth"``,
        ``"ged"``, ``"occupancy"``, ``"objects"``, ``"gap"``, ``"terrain"``.
    matcher : str
        ``"bm"``, ``"sgbm"`` (the cv2 drop-ins), ``"dense"``, ``"dense_fast"`` or ``"sad"``.
    matcher_params : dict, optional
        The matcher's parameters (cv2's names for the drop-ins; see
        :meth:`matcher_parameters`), over its defaults.
    step_params : dict, optional
        Step name -> its options (those of ``stereors run``'s step; for ``"ged"`` and
        ``"occupancy"`` also any setting of their mapper's config).
    lidar_map : OccupancyGrid, optional
        A LIDAR map (e.g. :func:`stereors.read_hokuyo_log`'s, or a map_server file read with
        :meth:`stereors.OccupancyGrid.load`) that the stereo map is made over and fused into
        (Vyroubalová's rule: the camera adds obstacles, never frees a cell the LIDAR did not see).
    queue_size : int
        Frames waiting between capture and matching, at most (the oldest is dropped).
    stall_timeout : float
        Seconds without a frame after which :meth:`stats` reports "no frames since ...".
    reconnect : float or None
        Seconds between attempts to open a live source (no known length, e.g. a camera)
        again after it failed or stopped; None gives up.
    terrain_frames : int
        Frames of terrain points kept in the published cloud (the newest).

    Examples
    --------
    >>> from stereors import sources
    >>> with Pipeline(sources.synthetic(3, width=96, height=72), steps=["depth"],
    ...               matcher_params={"numDisparities": 32, "blockSize": 9}) as p:
    ...     r = p.wait_next(1, timeout=30)
    >>> r.index, r.disparity.dtype.name, r.depth.shape
    (2, 'float32', (72, 96))
    """

    def __init__(
        self,
        source: Any,
        rig_or_calibration: Any = None,
        steps: Sequence[str] = ("disparity",),
        matcher: str = "bm",
        matcher_params: dict[str, Any] | None = None,
        *,
        step_params: dict[str, dict[str, Any]] | None = None,
        lidar_map: OccupancyGrid | None = None,
        queue_size: int = 1,
        stall_timeout: float = 2.0,
        reconnect: float | None = 2.0,
        terrain_frames: int = 72,
    ) -> None:
        if isinstance(steps, str):
            steps = [steps]
        bad = [s for s in steps if s not in STEPS]
        if bad:
            raise ValueError(f"steps must be from {', '.join(STEPS)}, got {', '.join(map(repr, bad))}")
        self._steps = tuple(s for s in STEPS if s in steps or s == "disparity")
        self._source = source
        self._rig, self._rectifier = _rig_of(rig_or_calibration, source)
        self._settings = MatcherSettings.make(matcher, matcher_params, size=(self._rig.width, self._rig.height))
        if not (isinstance(stall_timeout, int | float) and stall_timeout > 0):
            raise ValueError(f"stall_timeout must be > 0 seconds, got {stall_timeout!r}")
        if reconnect is not None and not (isinstance(reconnect, int | float) and reconnect > 0):
            raise ValueError(f"reconnect must be None or > 0 seconds, got {reconnect!r}")
        self._stall, self._reconnect = float(stall_timeout), reconnect
        self._step_params = {k: dict(v) for k, v in (step_params or {}).items()}
        unknown = sorted(set(self._step_params) - set(STEPS))
        if unknown:
            raise ValueError(f"step_params names no step {', '.join(unknown)}; the steps are {', '.join(STEPS)}")
        self._lidar, self._terrain_frames = lidar_map, terrain_frames
        self._shared = FrameDisparity()
        # Built now so that a bad step option is an error here, not in a thread.
        self._maps = self._build_maps(self._settings, None)
        self._inq: Handover[tuple[Frame, float]] = Handover(queue_size)
        self._midq: Handover[_Item] = Handover(1)
        self._pubq: Handover[LiveResult] = Handover(4)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self._cond = threading.Condition(self._lock)
        self._latest: LiveResult | None = None
        self._pending: MatcherSettings | None = None
        self._version = 0
        self._subscribers: list[Callable[[LiveResult], None]] = []
        self._reset_counters()

    def _reset_counters(self) -> None:
        self._frames_in = self._processed = self._rejected = 0
        self._done_times: deque[float] = deque(maxlen=2000)
        self._latencies: deque[float] = deque(maxlen=_WINDOW)
        self._stage: deque[dict[str, float]] = deque(maxlen=_WINDOW)
        self._last_frame: float | None = None
        self._started_at: float | None = None
        self._source_error: str | None = None
        self._step_error: str | None = None
        self._last_rejection: str | None = None
        self._source_alive = False
        self._source_done = False

    def _build_maps(self, settings: MatcherSettings, previous: LiveSteps | None) -> LiveSteps:
        maps = LiveSteps(
            self._rig,
            self._steps,
            self._shared,
            settings.num_disparities,
            settings.block_size,
            self._step_params,
            lidar_map=self._lidar,
            terrain_frames=self._terrain_frames,
        )
        if previous is not None:  # the maps so far survive a change of matcher
            maps.accumulated, maps.terrain_points = previous.accumulated, previous.terrain_points
        return maps

    # -- properties -------------------------------------------------------------------

    @property
    def rig(self) -> StereoRig:
        """The rectified rig the frames are matched with."""
        return self._rig

    @property
    def steps(self) -> tuple[str, ...]:
        """The steps run on every frame, in order."""
        return self._steps

    @property
    def source(self) -> Any:
        """The source the frames come from."""
        return self._source

    @property
    def running(self) -> bool:
        """The threads are running (between :meth:`start` and :meth:`stop`)."""
        return any(t.is_alive() for t in self._threads) and not self._stop.is_set()

    # -- life cycle -------------------------------------------------------------------

    def start(self) -> Pipeline:
        """Start the threads (a no-op when running). A source whose frame size is known and
        differs from the rig's is a ValueError here."""
        if self.running:
            return self
        if self._threads:
            raise RuntimeError("a stopped Pipeline cannot be started again; make a new one")
        self._check_size()
        self._started_at = time.time()
        self._threads = [
            threading.Thread(target=self._guard(self._capture), name="stereors-live-capture", daemon=True),
            threading.Thread(target=self._guard(self._match), name="stereors-live-match", daemon=True),
            threading.Thread(target=self._guard(self._map), name="stereors-live-maps", daemon=True),
            threading.Thread(target=self._guard(self._publish), name="stereors-live-publish", daemon=True),
        ]
        for t in self._threads:
            t.start()
        return self

    def stop(self, timeout: float = 5.0) -> bool:
        """Stop and join the threads, waiting at most ``timeout`` seconds in all; True when
        every thread ended (a source blocked inside a driver call may outlive it, as a
        daemon thread)."""
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        end = time.monotonic() + timeout
        for t in self._threads:
            t.join(max(0.0, end - time.monotonic()))
        return not any(t.is_alive() for t in self._threads)

    def threads(self) -> list[threading.Thread]:
        """The pipeline's threads (for tests and diagnostics)."""
        return list(self._threads)

    def __enter__(self) -> Pipeline:
        return self.start()

    def __exit__(self, *_: Any) -> None:
        self.stop()

    def _check_size(self) -> None:
        w, h = getattr(self._source, "width", None), getattr(self._source, "height", None)
        if not (isinstance(w, int) and isinstance(h, int)):
            return
        want = (
            self._rectifier.calibration.image_size
            if self._rectifier is not None
            else (self._rig.width, self._rig.height)
        )
        if (w, h) != tuple(want):
            raise ValueError(f"the rig is for {want[0]}x{want[1]} images but the source delivers {w}x{h} frames")

    def _guard(self, body: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            try:
                body()
            except Exception as exc:  # noqa: BLE001 - a bug must not end the pipeline silently: stats() names it
                with self._lock:
                    self._step_error = f"{threading.current_thread().name} stopped: {type(exc).__name__}: {exc}"

        return run

    # -- the stages ---------------------------------------------------------------------

    def _frames(self) -> Iterator[Frame]:
        return iter(self._source)

    def _capture(self) -> None:
        count = 0
        while not self._stop.is_set():
            it = self._frames()
            try:
                for frame in it:
                    now = time.time()
                    with self._lock:
                        self._frames_in += 1
                        self._last_frame = now
                        self._source_alive = True
                        self._source_error = None
                    count += 1
                    self._inq.put_newest((frame, time.perf_counter()))
                    if self._stop.is_set():
                        break
                else:
                    self._source_ended(count)
            except Exception as exc:  # noqa: BLE001 - a failing camera or file is reported (and retried), not fatal
                with self._lock:
                    self._source_error = _describe(exc)
                    self._source_alive = False
            finally:
                close = getattr(it, "close", None)
                if close is not None:
                    close()
            if self._stop.is_set() or self._source_done or self._reconnect is None or _has_length(self._source):
                break
            self._stop.wait(self._reconnect)

    def _source_ended(self, count: int) -> None:
        with self._lock:
            self._source_alive = False
            if _has_length(self._source):
                n = len(self._source)
                self._source_done = True
                if count < n:
                    self._source_error = f"the source ended after {count} of its {n} frames"
            else:
                notes = getattr(self._source, "notes", None) or []
                self._source_error = notes[-1] if notes else f"the source stopped delivering frames after {count}"

    def _match(self) -> None:
        current, version = self._settings, 0
        _, matcher = current.build()
        while not self._stop.is_set():
            got = self._inq.get(_POLL)
            if got is None:
                continue
            frame, grab = got
            with self._lock:
                pending, self._pending = self._pending, None
                if pending is not None:
                    self._version += 1
                    version = self._version
            if pending is not None:
                current = pending
                _, matcher = current.build()
            item = _Item(frame, grab)
            t0 = time.perf_counter()
            item.timings["queue"] = (t0 - grab) * 1000.0
            try:
                left, right = frame.left, frame.right
                if self._rectifier is not None:
                    left, right = self._rectifier.rectify(left, right)
                if left.shape[:2] != (self._rig.height, self._rig.width):
                    raise StereoError(
                        f"the rig is for {self._rig.width}x{self._rig.height} images but the source delivers "
                        f"{left.shape[1]}x{left.shape[0]} frames"
                    )
                t1 = time.perf_counter()
                lg, rg = gray_u8(left, "left"), gray_u8(right, "right")
                d, known = match_pairs(matcher, lg, rg, self._maps.mirrored)
                t2 = time.perf_counter()
            except Exception as exc:  # noqa: BLE001 - one bad frame (or a cv2.error) is reported, not fatal
                self._reject(_describe(exc))
                continue
            item.timings["rectify"] = (t1 - t0) * 1000.0
            item.timings["match"] = (t2 - t1) * 1000.0
            item.frame = Frame(frame.index, frame.timestamp, left, right, frame.pose, frame.stamp_ns)
            item.disparity, item.known, item.matcher = d, known, matcher
            item.version, item.name = version, current.name
            item.settings = current
            if not self._midq.put_wait(item, self._stop):
                return

    def _reject(self, message: str) -> None:
        with self._lock:
            self._rejected += 1
            self._step_error = self._last_rejection = message

    def _map(self) -> None:
        version = 0
        while not self._stop.is_set():
            item = self._midq.get(_POLL)
            if item is None:
                continue
            if item.version != version:
                version = item.version
                assert item.settings is not None
                self._maps = self._build_maps(item.settings, self._maps)
            self._shared.bind(item.matcher, item.known)
            timings = item.timings
            frame = item.frame
            d = item.disparity
            assert d is not None
            depth = None
            try:
                if "depth" in self._steps:
                    t0 = time.perf_counter()
                    fb = np.float32(self._rig.focal_px * self._rig.baseline)
                    with np.errstate(divide="ignore", invalid="ignore"):
                        depth = np.where(d > 0, fb / d, np.float32(np.nan)).astype(np.float32)
                    timings["depth"] = (time.perf_counter() - t0) * 1000.0
                maps = self._maps.run(frame, timings)
            except Exception as exc:  # noqa: BLE001 - one bad frame (or a cv2.error) is reported, not fatal
                self._reject(f"frame {frame.index}: {_describe(exc)}")
                continue
            latency = (time.perf_counter() - item.grab) * 1000.0
            timings["total"] = latency
            result = LiveResult(
                index=frame.index,
                timestamp=frame.timestamp,
                left=frame.left,
                right=frame.right,
                disparity=d,
                depth=depth,
                ged=maps.get("ged"),
                occupancy=maps.get("occupancy"),
                pose=frame.pose,
                objects=maps.get("objects"),
                gap=maps.get("gap"),
                terrain=maps.get("terrain"),
                timings=dict(timings),
                latency_ms=latency,
                matcher=item.name,
                matcher_params=dict(item.settings.params) if item.settings is not None else {},
                stamp_ns=frame.nanoseconds,
            )
            with self._cond:
                self._latest = result
                self._processed += 1
                self._step_error = None
                self._done_times.append(time.monotonic())
                self._latencies.append(latency)
                self._stage.append(timings)
                self._cond.notify_all()
            if self._subscribers:
                self._pubq.put_newest(result)

    def _publish(self) -> None:
        while not self._stop.is_set():
            result = self._pubq.get(_POLL)
            if result is not None:
                self._deliver(result)
        # Stopping: the subscribers (a recording) still get what the map stage finished.
        maps = next((t for t in self._threads if t.name == "stereors-live-maps"), None)
        if maps is not None:
            maps.join(2.0)
        while (result := self._pubq.get(0.0)) is not None:
            self._deliver(result)

    def _deliver(self, result: LiveResult) -> None:
        for fn in list(self._subscribers):
            try:
                fn(result)
            except Exception as exc:  # noqa: BLE001 - a failing subscriber is removed and named, the pipeline goes on
                self._subscribers.remove(fn)
                with self._lock:
                    self._step_error = f"subscriber {getattr(fn, '__name__', fn)!r} failed and was removed: {exc}"

    # -- results ------------------------------------------------------------------------

    def subscribe(self, callback: Callable[[LiveResult], None]) -> None:
        """Call ``callback(result)`` for every result, from the publishing thread; a slow
        callback misses results (counted in :attr:`LiveStats.results_dropped`), one that
        raises is removed (and named in :attr:`LiveStats.error`)."""
        if not callable(callback):
            raise TypeError(f"callback must be callable, got {type(callback).__name__}")
        self._subscribers.append(callback)

    def latest(self) -> LiveResult | None:
        """The newest result, or None before the first."""
        with self._lock:
            return self._latest

    def wait_next(self, after_index: int = -1, timeout: float = 1.0) -> LiveResult | None:
        """The newest result once its index is above ``after_index``; None after
        ``timeout`` seconds without one (or once the pipeline stops)."""
        end = time.monotonic() + float(timeout)
        with self._cond:
            while self._latest is None or self._latest.index <= after_index:
                left = end - time.monotonic()
                if left <= 0 or self._stop.is_set():
                    return None
                self._cond.wait(min(left, _POLL * 4))
            return self._latest

    def stats(self) -> LiveStats:
        """The current :class:`LiveStats`."""
        now_mono, now = time.monotonic(), time.time()
        with self._lock:
            recent = [t for t in self._done_times if t > now_mono - _FPS_SPAN]
            span = min(_FPS_SPAN, now - self._started_at) if self._started_at is not None else 0.0
            fps = len(recent) / span if span > 0.2 else 0.0
            lat = np.asarray(self._latencies, np.float64)
            stages: dict[str, list[float]] = {}
            for t in self._stage:
                for k, v in t.items():
                    stages.setdefault(k, []).append(v)
            error = self._source_error or self._step_error
            finished = (
                self._source_done
                and self._inq_empty()
                and self._processed + self._rejected + self._inq.dropped >= self._frames_in
            )
            if not finished and self._started_at is not None and self.running:
                since = self._last_frame if self._last_frame is not None else self._started_at
                if now - since > self._stall and not self._source_done:
                    stall = f"no frames since {_clock(since)}"
                    error = f"{error}; {stall}" if error else stall
            return LiveStats(
                fps=round(fps, 3),
                latency_ms_median=float(np.median(lat)) if lat.size else math.nan,
                latency_ms_p95=float(np.percentile(lat, 95)) if lat.size else math.nan,
                frames_in=self._frames_in,
                frames_processed=self._processed,
                frames_dropped=self._inq.dropped,
                stage_ms={k: float(np.median(v)) for k, v in stages.items()},
                last_frame_time=self._last_frame,
                error=error,
                source_alive=self._source_alive,
                running=self.running,
                finished=finished,
                frames_rejected=self._rejected,
                results_dropped=self._pubq.dropped,
                last_rejection=self._last_rejection,
            )

    def _inq_empty(self) -> bool:
        return len(self._inq) == 0 and len(self._midq) == 0

    # -- the matcher ----------------------------------------------------------------------

    def set_matcher(self, name: str, params: dict[str, Any] | None = None) -> None:
        """Use matcher ``name`` with ``params`` from the next frame on.

        ``params`` are set over the current ones when ``name`` is the current matcher, over
        its defaults otherwise. Everything is validated first: a TypeError / ValueError
        names the parameter and its allowed range, and nothing changes.
        """
        with self._lock:
            base = self._pending or self._settings
        new = MatcherSettings.make(name, params, base=base, size=(self._rig.width, self._rig.height))
        with self._lock:
            self._settings = new
            self._pending = new

    def matcher_settings(self) -> tuple[str, dict[str, Any]]:
        """The matcher's name and all its parameters (the newest set, even if the next frame
        has not reached the matcher yet)."""
        with self._lock:
            return self._settings.name, dict(self._settings.params)

    @staticmethod
    def matchers() -> tuple[str, ...]:
        """The matcher names :meth:`set_matcher` takes."""
        return tuple(LIVE_MATCHERS)

    @staticmethod
    def matcher_parameters(name: str) -> list[dict[str, Any]]:
        """Descriptions of matcher ``name``'s parameters, one dict each: ``name``, ``type``
        (``"int"`` / ``"bool"``), ``default``, ``min``, ``max``, ``step``, ``odd``, ``help``."""
        return MatcherSettings.parameters(name)

    def load_matcher(self, path: str | os.PathLike[str]) -> None:
        """Use the matcher settings of a FileStorage file (:meth:`save_matcher`'s, or cv2's
        ``save`` of a StereoBM / StereoSGBM) from the next frame on, validated as by
        :meth:`set_matcher`; the parameters the file lacks take their defaults."""
        name, params = load_settings(path)
        new = MatcherSettings.make(name, params, size=(self._rig.width, self._rig.height))
        with self._lock:
            self._settings = self._pending = new

    def save_matcher(self, path: str | os.PathLike[str]) -> Any:
        """Write the current matcher settings as a FileStorage file (see
        :meth:`stereors.live.MatcherSettings.save`): the drop-ins' ``load`` and cv2's
        ``read`` take a ``"bm"`` / ``"sgbm"`` one. Returns the path."""
        with self._lock:
            settings = self._settings
        return settings.save(path)


def _describe(exc: BaseException) -> str:
    """One line for the error a frame met: the message of the library's own checks, the type
    too for anything else (a bug or a cv2.error, whose last line says what OpenCV checked)."""
    if isinstance(exc, (StereoError, ValueError, TypeError, OSError)) and type(exc).__module__ != "cv2":
        return str(exc) or type(exc).__name__
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1] if text else ''}"


def _has_length(source: Any) -> bool:
    try:
        len(source)
    except TypeError:
        return False
    return True
