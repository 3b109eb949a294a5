"""The live pipeline: grab -> rectify -> match -> maps -> publish, in four threads joined by
bounded hand-overs, so capture, matching (whose kernels release the GIL), the map steps and
the subscribers (recorder, Foxglove) overlap instead of waiting for one another.

Back-pressure: the map stage waits for room in nothing; the match stage takes a frame only
when the (one-place) queue to the map stage has room, so it matches the newest frame while
the map stage works on the one before; capture never waits - when the match stage is
behind, the oldest waiting frame is dropped and counted, so the queue stays bounded and the
result shown is always of a recent frame. A frame's map steps run at once (GED beside the
occupancy grid), each on the frame's one match. Subscribers get results through their own bounded
queue; a slow one loses results (counted), it never slows the pipeline.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from ..errors import StereoError
from ..kernels.gray import gray_u8
from ..maps.occupancy import OccupancyGrid
from ..rig import StereoRig
from ..sources import Frame
from ._frame_disparity import FrameDisparity, match_pairs
from ._health import Health, describe_error, has_length
from ._matcher import MatcherSettings
from ._matcher_control import MatcherControl
from ._queue import Handover
from ._result import LiveResult, LiveStats
from ._rig_choice import check_source_size, rig_and_rectifier, with_source_mounting
from ._steps import STEPS, LiveSteps

__all__ = ["Pipeline"]

_POLL = 0.05  # seconds a waiting thread sleeps before looking at the stop flag again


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


class Pipeline(MatcherControl):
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
        ``"occupancy"`` also any setting of their mapper's config). Without
        ``camera_height`` / ``pitch`` for ``"occupancy"``, a source that knows its camera's
        mounting (:attr:`stereors.sources.StereoSource.mounting`, e.g. synthetic frames)
        gives them, so the floor is known instead of fitted on each frame.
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
        self._rig, self._rectifier = rig_and_rectifier(rig_or_calibration, source)
        settings = MatcherSettings.make(matcher, matcher_params, size=(self._rig.width, self._rig.height))
        if not (isinstance(stall_timeout, int | float) and stall_timeout > 0):
            raise ValueError(f"stall_timeout must be > 0 seconds, got {stall_timeout!r}")
        if reconnect is not None and not (isinstance(reconnect, int | float) and reconnect > 0):
            raise ValueError(f"reconnect must be None or > 0 seconds, got {reconnect!r}")
        self._reconnect = reconnect
        self._step_params = {k: dict(v) for k, v in (step_params or {}).items()}
        unknown = sorted(set(self._step_params) - set(STEPS))
        if unknown:
            raise ValueError(f"step_params names no step {', '.join(unknown)}; the steps are {', '.join(STEPS)}")
        if "occupancy" in self._steps:
            self._step_params = with_source_mounting(self._step_params, source)
        self._lidar, self._terrain_frames = lidar_map, terrain_frames
        self._shared = FrameDisparity()
        # Built now so that a bad step option is an error here, not in a thread.
        self._maps = self._build_maps(settings, None)
        self._init_matcher(settings)
        self._inq: Handover[tuple[Frame, float]] = Handover(queue_size)
        self._midq: Handover[_Item] = Handover(1)
        self._pubq: Handover[LiveResult] = Handover(4)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self._cond = threading.Condition(self._lock)
        self._latest: LiveResult | None = None
        self._subscribers: list[Callable[[LiveResult], None]] = []
        self._health = Health(stall_timeout)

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
        check_source_size(self._source, self._rig, self._rectifier)
        self._health.start()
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

    def _guard(self, body: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            try:
                body()
            except Exception as exc:  # noqa: BLE001 - a bug must not end the pipeline silently: stats() names it
                self._health.fail(f"{threading.current_thread().name} stopped: {type(exc).__name__}: {exc}")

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
                    self._health.frame_arrived()
                    count += 1
                    self._inq.put_newest((frame, time.perf_counter()))
                    if self._stop.is_set():
                        break
                else:
                    self._health.source_ended(count, self._source)
            except Exception as exc:  # noqa: BLE001 - a failing camera or file is reported (and retried), not fatal
                self._health.source_failed(describe_error(exc))
            finally:
                close = getattr(it, "close", None)
                if close is not None:
                    close()
            if self._stop.is_set() or self._health.is_done() or self._reconnect is None or has_length(self._source):
                break
            self._stop.wait(self._reconnect)

    def _match(self) -> None:
        current, version = self._settings, 0
        _, matcher = current.build()
        while not self._stop.is_set():
            # Take a frame only once the map stage can take its match: the frame matched is
            # then the newest, not one that waits behind the map stage (lower latency, same rate).
            if not self._midq.wait_room(_POLL):
                continue
            got = self._inq.get(_POLL)
            if got is None:
                continue
            frame, grab = got
            pending, newest = self._take_pending()
            if pending is not None:
                version = newest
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
                self._health.reject(describe_error(exc))
                continue
            item.timings["rectify"] = (t1 - t0) * 1000.0
            item.timings["match"] = (t2 - t1) * 1000.0
            item.frame = Frame(frame.index, frame.timestamp, left, right, frame.pose, frame.stamp_ns)
            item.disparity, item.known, item.matcher = d, known, matcher
            item.version, item.name = version, current.name
            item.settings = current
            if not self._midq.put_wait(item, self._stop):
                return

    def _map(self) -> None:
        # The map steps of a frame run at once, in this thread and the pool's.
        workers = sum(1 for s in self._steps if s not in ("disparity", "depth")) - 1
        pool = ThreadPoolExecutor(workers, thread_name_prefix="stereors-live-step") if workers > 0 else None
        try:
            self._map_frames(pool)
        finally:
            if pool is not None:
                pool.shutdown(wait=True)

    def _map_frames(self, pool: ThreadPoolExecutor | None) -> None:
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
                maps = self._maps.run(frame, timings, pool)
            except Exception as exc:  # noqa: BLE001 - one bad frame (or a cv2.error) is reported, not fatal
                self._health.reject(f"frame {frame.index}: {describe_error(exc)}")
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
            self._health.result_done(latency, timings)
            with self._cond:
                self._latest = result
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
                self._health.fail(f"subscriber {getattr(fn, '__name__', fn)!r} failed and was removed: {exc}")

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
        return self._health.snapshot(
            running=self.running,
            queued=len(self._inq) + len(self._midq),
            dropped=self._inq.dropped,
            results_dropped=self._pubq.dropped,
        )
