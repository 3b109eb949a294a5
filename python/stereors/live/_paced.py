"""A recording replayed as a live source: frames delivered at a fixed rate on the wall clock,
optionally held in memory and looped (tests, benchmarks, demos of the live path without
a camera)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from ..sources import Frame, StereoSource

__all__ = ["PacedSource", "paced"]


class PacedSource(StereoSource):
    """See :func:`paced`."""

    def __init__(
        self, source: Any, fps: float, *, loop: bool = False, preload: bool = False, frames: int | None = None
    ) -> None:
        super().__init__()
        if isinstance(fps, bool) or not isinstance(fps, int | float) or not fps > 0:
            raise ValueError(f"fps must be a number > 0 frames per second, got {fps!r}")
        if frames is not None and (isinstance(frames, bool) or not isinstance(frames, int) or frames < 1):
            raise ValueError(f"frames must be None or an int >= 1, got {frames!r}")
        if loop and not preload:
            raise ValueError("loop needs preload=True (the frames are replayed from memory)")
        self.source, self.fps, self.loop, self.preload, self.limit = source, float(fps), loop, preload, frames
        self._held: list[Frame] | None = None
        for attr in ("width", "height"):
            if isinstance(getattr(source, attr, None), int):
                setattr(self, attr, getattr(source, attr))

    @property
    def name(self) -> str:
        return f"paced_{getattr(self.source, 'name', 'source')}"

    @property
    def rig(self) -> Any:
        return getattr(self.source, "rig", None)

    @property
    def mounting(self) -> Any:
        return getattr(self.source, "mounting", None)

    def __len__(self) -> int:
        if self.limit is not None:
            return self.limit
        if self.loop:
            raise TypeError("a looping paced source without frames= has no length")
        return len(self.source)

    def describe(self) -> dict[str, Any]:
        inner = self.source.describe() if hasattr(self.source, "describe") else {}
        return {"kind": "paced", "fps": self.fps, "loop": self.loop, "source": inner}

    def _originals(self) -> Iterator[Frame]:
        if not self.preload:
            yield from self.source
            return
        if self._held is None:
            self._held = list(self.source)
            if not self._held:
                raise ValueError(f"{self.name}: the source has no frames")
        while True:
            yield from self._held
            if not self.loop:
                return

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        period = 1.0 / self.fps
        due = time.perf_counter()
        for k, f in enumerate(self._originals()):
            if self.limit is not None and k >= self.limit:
                return
            wait = due - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
            # A consumer that kept us waiting does not get a burst of late frames.
            due = max(due + period, time.perf_counter())
            if k < start or (wanted is not None and k not in wanted):
                yield k, None
                continue
            stamp = time.time_ns()
            yield k, Frame(k, stamp / 1e9, f.left, f.right, f.pose, stamp_ns=stamp)


def paced(
    source: Any, fps: float, *, loop: bool = False, preload: bool | None = None, frames: int | None = None
) -> PacedSource:
    """``source``'s frames at ``fps`` frames per second on the wall clock, as a camera
    delivers them: each frame is stamped with the time it is delivered and numbered from 0.

    Parameters
    ----------
    source : iterable of Frame
        Any :mod:`stereors.sources` source.
    fps : float
        Frames per second.
    loop : bool
        Replay the frames again and again (needs ``preload``; bound it with ``frames``).
    preload : bool, optional
        Read every frame of ``source`` into memory first (default: when looping), so the
        rate does not depend on how fast the source decodes or renders.
    frames : int, optional
        Stop after this many frames.

    Examples
    --------
    >>> from stereors import sources
    >>> src = paced(sources.synthetic(2, width=64, height=48), fps=100, loop=True, frames=5)
    >>> [f.index for f in src]
    [0, 1, 2, 3, 4]
    """
    return PacedSource(source, fps, loop=loop, preload=loop if preload is None else preload, frames=frames)
