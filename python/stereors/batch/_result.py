"""What one frame of a run produced."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["FrameResult"]


@dataclass(eq=False)
class FrameResult:
    """One frame's results.

    Attributes
    ----------
    index : int
        The frame's index in its source.
    timestamp : float
        The frame's timestamp, seconds (``stamp_ns`` in nanoseconds).
    row : dict
        The frame's line of the run's summary (plain numbers and strings).
    data : dict
        The arrays behind the files (``"disparity"``, ``"depth"``, ``"points"``, ``"colors"``,
        ``"grid"``, ...); for a frame a resumed run skipped, what could be read back from them.
    paths : list of str
        Files written for the frame, relative to the run's output folder.
    resumed : bool
        The frame was complete from an earlier run and was not computed again.
    """

    index: int
    timestamp: float
    stamp_ns: int
    row: dict[str, Any]
    data: dict[str, Any] = field(default_factory=dict)
    paths: list[str] = field(default_factory=list)
    resumed: bool = False
    # Encoded files (relative path -> bytes) on their way from a worker to the writer.
    files: dict[str, bytes] = field(default_factory=dict, repr=False)
