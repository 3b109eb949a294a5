"""What the live pipeline publishes: one :class:`LiveResult` per processed frame and a
:class:`LiveStats` snapshot of its health."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["LiveResult", "LiveStats"]


@dataclass(frozen=True, eq=False)
class LiveResult:
    """One frame through the live pipeline.

    Attributes
    ----------
    index : int
        The frame's index in its source.
    timestamp : float
        The frame's timestamp, seconds (``stamp_ns`` in nanoseconds).
    left : numpy.ndarray
        The rectified left image, uint8 (H, W) or (H, W, 3) as the source delivers it.
    right : numpy.ndarray
        The rectified right image.
    disparity : numpy.ndarray
        float32 (H, W) left-view disparity, pixels, NaN invalid (always computed).
    depth : numpy.ndarray or None
        float32 (H, W) depth Z = f B / d, metres, NaN invalid (the ``"depth"`` step).
    ged : stereors.GEDMap or None
        The grid-edge-depth map (``"ged"``).
    occupancy : stereors.OccupancyGrid or None
        The map accumulated over the frames so far, fused with the LIDAR map when one was
        given (``"occupancy"``).
    pose : tuple of float or None
        The robot's (x, y, heading) in the map frame, metres and radians, when the source
        knows it.
    objects : stereors.ObjectMeasurements or None
        The objects measured (``"objects"``).
    gap : stereors.GapMeasurement or None
        The gap measurement (``"gap"``).
    terrain : tuple of numpy.ndarray or None
        The terrain cloud of the newest frames: float32 (N, 3) points in the map frame,
        metres, and their uint8 (N, 3) RGB colours (``"terrain"``).
    timings : dict
        Stage name -> milliseconds spent on this frame (``"queue"``: waiting between grab
        and rectification; ``"rectify"``, ``"match"``, then each map step).
    latency_ms : float
        From the frame leaving the source to this result, milliseconds.
    matcher : str
        The matcher that computed the disparity.
    matcher_params : dict
        Its parameters.
    stamp_ns : int
        The timestamp in nanoseconds.
    """

    index: int
    timestamp: float
    left: np.ndarray
    right: np.ndarray
    disparity: np.ndarray
    depth: np.ndarray | None = None
    ged: Any = None
    occupancy: Any = None
    pose: tuple[float, float, float] | None = None
    objects: Any = None
    gap: Any = None
    terrain: tuple[np.ndarray, np.ndarray] | None = None
    timings: dict[str, float] = field(default_factory=dict)
    latency_ms: float = 0.0
    matcher: str = ""
    matcher_params: dict[str, Any] = field(default_factory=dict)
    stamp_ns: int = 0


@dataclass(frozen=True)
class LiveStats:
    """The pipeline's health at one moment.

    Attributes
    ----------
    fps : float
        Results per second over the last few seconds.
    latency_ms_median, latency_ms_p95 : float
        Grab-to-result latency over the recent results, milliseconds (NaN before the first).
    frames_in : int
        Frames the source delivered.
    frames_processed : int
        Frames that became results.
    frames_dropped : int
        Frames dropped because processing was behind (the newest frames are kept).
    stage_ms : dict
        Stage name -> median milliseconds over the recent results.
    last_frame_time : float or None
        Wall-clock time (seconds since the epoch) of the newest frame from the source.
    error : str or None
        What is wrong, in words (a camera that could not be opened, "no frames since
        12:03:04", a rig of the wrong size, a failing step), or None.
    source_alive : bool
        The source is delivering frames.
    running : bool
        The pipeline's threads are running.
    finished : bool
        A finite source delivered all its frames and they were processed.
    frames_rejected : int
        Frames not processed because they did not fit the rig or a step failed on them.
    results_dropped : int
        Results a slow subscriber (recorder, Foxglove) did not get.
    last_rejection : str or None
        Why the newest rejected frame was rejected (kept after the pipeline recovered).
    """

    fps: float
    latency_ms_median: float
    latency_ms_p95: float
    frames_in: int
    frames_processed: int
    frames_dropped: int
    stage_ms: dict[str, float]
    last_frame_time: float | None
    error: str | None
    source_alive: bool
    running: bool = False
    finished: bool = False
    frames_rejected: int = 0
    results_dropped: int = 0
    last_rejection: str | None = None
