"""The one renderer between the live pipeline and the page's clients: a thread that waits for
each new result, encodes its views once (however many browsers watch) at most ``max_fps``
times a second, and keeps only the latest bundle - a slow client skips frames instead of
queueing them."""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import cv2

from ._views import TerrainCanvas, ViewBundle, render_views, terrain_parts

__all__ = ["ViewHub"]

_WAIT_S = 0.5  # longest single wait for a result, so stop() is noticed quickly


class ViewHub:
    """Renders the pipeline's results for the page.

    Parameters
    ----------
    pipeline : stereors.live.Pipeline
        A started pipeline (``wait_next``, ``latest``, ``matcher_settings``).
    max_fps : float
        Most bundles rendered per second (frames per second); the pipeline may run faster.
    max_depth : float
        Far end of the depth colour bar, metres.
    max_clients : int
        Most browsers streaming at once.
    """

    def __init__(
        self,
        pipeline: Any,
        *,
        max_fps: float = 12.0,
        max_depth: float = 5.0,
        max_clients: int = 8,
        jpeg_quality: int = 80,
    ) -> None:
        if not max_fps > 0:
            raise ValueError(f"max_fps must be > 0 frames per second, got {max_fps}")
        if not max_depth > 0:
            raise ValueError(f"max_depth must be > 0 metres, got {max_depth}")
        self.pipeline = pipeline
        self.max_fps, self.max_depth, self.max_clients = float(max_fps), float(max_depth), int(max_clients)
        self.jpeg_quality = int(jpeg_quality)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._bundle: ViewBundle | None = None
        self._seq = 0
        self._clients = 0
        self.error: str | None = None
        self.terrain = TerrainCanvas(half_extent=self.max_depth)
        # A pipeline that calls subscribers with every result feeds the terrain map every
        # frame's points, not only those of the frames this thread wakes for.
        self._cache: dict[str, Any] = {}
        self._subscribed = False
        if callable(getattr(pipeline, "subscribe", None)):
            pipeline.subscribe(self._add_terrain)
            self._subscribed = True
        self._thread: threading.Thread | None = None

    # --- clients ---------------------------------------------------------------------------

    def enter(self) -> bool:
        """Count one more streaming client; False (and not counted) when there are
        ``max_clients`` already."""
        with self._lock:
            if self._clients >= self.max_clients:
                return False
            self._clients += 1
            return True

    def leave(self) -> None:
        with self._lock:
            self._clients = max(0, self._clients - 1)

    @property
    def clients(self) -> int:
        return self._clients

    def latest(self) -> tuple[int, ViewBundle | None]:
        """(sequence number, bundle): the number grows by one per rendered bundle."""
        with self._lock:
            return self._seq, self._bundle

    # --- rendering -------------------------------------------------------------------------

    def render(self, result: Any) -> ViewBundle:
        params = getattr(result, "matcher_params", None) or self.pipeline.matcher_settings()[1]
        return render_views(
            result,
            matcher_params=dict(params),
            max_depth=self.max_depth,
            jpeg_quality=self.jpeg_quality,
            canvas=self.terrain,
            cache=self._cache,
        )

    def _add_terrain(self, result: Any) -> None:
        parts = terrain_parts(getattr(result, "terrain", None))
        if parts is not None:
            with self._lock:
                self.terrain.add(parts[0], parts[1], getattr(result, "pose", None))

    def current(self) -> ViewBundle | None:
        """The bundle of the pipeline's latest result (rendered now if the thread has not)."""
        result = self.pipeline.latest()
        if result is None:
            return None
        _, bundle = self.latest()
        if bundle is not None and bundle.index == result.index:
            return bundle
        return self.render(result)

    def _loop(self) -> None:
        last = -1
        period = 1.0 / self.max_fps
        while not self._stop.is_set():
            result = self.pipeline.wait_next(last, _WAIT_S)
            if result is None:
                continue
            last = int(result.index)
            if not self._subscribed:
                self._add_terrain(result)  # the map fills in whether or not anyone watches
            if self._clients == 0:
                continue  # nobody watches: downloads render on demand (current())
            started = time.monotonic()
            try:
                bundle = self.render(result)
            except (ValueError, TypeError, cv2.error) as exc:
                message = f"cannot draw frame {last}: {exc}"
                if message != self.error:
                    print(f"stereors serve: warning: {message}", file=sys.stderr)
                self.error = message
                continue
            with self._lock:
                self._bundle = bundle
                self._seq += 1
                self.error = None
            self._stop.wait(max(0.0, period - (time.monotonic() - started)))

    def start(self) -> None:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._loop, name="stereors-station-views", daemon=True)
            self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()
