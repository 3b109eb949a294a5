"""Live stereo: :class:`Pipeline` runs a source (cameras, a replay) through rectification,
matching and the chosen maps in concurrent threads, publishing each frame's
:class:`LiveResult` with per-stage timings, latency, frame rate and dropped frames
(:class:`LiveStats`), with a matcher that can be changed while it runs; ``stereors live``
is the same on the command line. :func:`paced` replays a recording at a frame rate;
:class:`LiveRecording` records a run to MCAP and :class:`FoxgloveBridge` streams it to Foxglove.
"""

from ._foxglove import FoxgloveBridge
from ._matcher import LIVE_MATCHERS, MatcherSettings, Parameter
from ._paced import PacedSource, paced
from ._pipeline import Pipeline
from ._record import LEFT_TOPIC, RIGHT_TOPIC, LiveRecording
from ._result import LiveResult, LiveStats
from ._steps import STEPS

__all__ = [
    "FoxgloveBridge",
    "LEFT_TOPIC",
    "LIVE_MATCHERS",
    "LiveRecording",
    "LiveResult",
    "LiveStats",
    "MatcherSettings",
    "PacedSource",
    "Parameter",
    "Pipeline",
    "RIGHT_TOPIC",
    "STEPS",
    "paced",
]
