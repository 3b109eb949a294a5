"""Wall-time measurement shared by the benchmarks in bench/.

Times are medians of several calls after one warm-up call (page in buffers, start thread pools).
A comparison interleaves the peer (cv2 or a numpy reference) and stereors call by call, swapping
which goes first each round, so that load from other processes on a shared machine hits both
alike; it reports both medians, their ratio, and the median over rounds of each round's own
ratio (the two calls of a round ran back to back: the steadier figure under changing load).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


def _once_s(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def median_s(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` calls, after one warm-up call."""
    fn()
    return statistics.median(_once_s(fn) for _ in range(max(1, repeats)))


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """:func:`median_s` in milliseconds."""
    return median_s(fn, repeats) * 1e3


@dataclass(frozen=True)
class Comparison:
    """Medians of the peer's and our calls (seconds) and the median per-round ratio peer/ours."""

    peer_s: float
    ours_s: float
    paired_ratio: float

    @property
    def ratio(self) -> float:
        """Ratio of the medians, peer / ours: above 1 means stereors is faster."""
        return self.peer_s / self.ours_s


def compare(peer: Callable[[], object], ours: Callable[[], object], repeats: int) -> Comparison:
    """Time ``peer()`` and ``ours()`` interleaved, ``repeats`` rounds after one warm-up each."""
    peer()
    ours()
    t_peer: list[float] = []
    t_ours: list[float] = []
    for i in range(max(1, repeats)):
        if i % 2 == 0:
            t_peer.append(_once_s(peer))
            t_ours.append(_once_s(ours))
        else:
            t_ours.append(_once_s(ours))
            t_peer.append(_once_s(peer))
    return Comparison(
        peer_s=statistics.median(t_peer),
        ours_s=statistics.median(t_ours),
        paired_ratio=statistics.median(p / o for p, o in zip(t_peer, t_ours, strict=True)),
    )


def ratio_line(label: str, result: Comparison, peer_name: str, width: int = 44) -> str:
    """One printed row: label, stereors ms, peer ms, ratio peer/ours, the peer's name."""
    return (
        f"{label:<{width}}{result.ours_s * 1e3:>12.3f}{result.peer_s * 1e3:>11.3f}{result.ratio:>10.1f}x  {peer_name}"
    )


def print_ratio(label: str, result: Comparison, peer_name: str, width: int = 44) -> None:
    """Print :func:`ratio_line`."""
    print(ratio_line(label, result, peer_name, width))


def ratio_header(width: int = 44) -> str:
    """The column titles matching :func:`ratio_line`."""
    return f"{'':<{width}}{'stereors ms':>12}{'peer ms':>11}{'peer/ours':>11}  peer"
