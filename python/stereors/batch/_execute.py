"""Segments of a recording run in a process pool or on a Dask cluster, their results handed
back in frame order; a failed segment is retried (and reported), and after its last try it
fails the run - never dropped silently."""

from __future__ import annotations

import collections
import concurrent.futures as cf
import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ..errors import StereoError
from ._pipelines import build_step
from ._result import FrameResult

__all__ = ["LocalPool", "DaskPool", "ordered_results", "run_segment", "segments"]

# Errors of the input itself: another try would fail the same way.
_INPUT_ERRORS = (StereoError, ValueError, TypeError, FileNotFoundError)


def run_segment(
    pipeline: str, params: dict[str, Any], rig: Any, source: Any, indices: Sequence[int], keep: Sequence[str] | None
) -> list[FrameResult]:
    """Run ``pipeline`` over the frames ``indices`` of ``source`` (in a worker): the step is
    built here from its name and parameters. ``keep`` limits the arrays sent back."""
    import cv2

    # One core per worker: the pool (or cluster) is the parallelism; OpenCV's own threads in
    # every worker would only contend for the same cores.
    cv2.setNumThreads(1)
    step = build_step(pipeline, rig, params)
    out = []
    for frame in source.frames(min(indices), max(indices) + 1, set(indices)):
        r = step.process(frame)
        if keep is not None:
            r.data = {k: v for k, v in r.data.items() if k in keep}
        out.append(r)
    return out


def segments(indices: Sequence[int], size: int) -> list[list[int]]:
    """``indices`` cut into runs of at most ``size`` consecutive ones."""
    out: list[list[int]] = []
    for i in indices:
        if out and len(out[-1]) < size and out[-1][-1] == i - 1:
            out[-1].append(i)
        else:
            out.append([i])
    return out


def _context() -> multiprocessing.context.BaseContext:
    # Not plain fork: the parent may hold threads (rayon's, a progress bar's), which fork
    # would copy mid-state. The fork server is a fresh single-threaded process that imports
    # stereors once and forks each worker from there (and lives on for the next pool).
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["stereors.batch._execute"])
        return ctx
    return multiprocessing.get_context("spawn")


class LocalPool:
    """A process pool of ``workers``; ``restart`` replaces a pool a dead worker broke."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=_context())

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self.pool.submit(fn, *args)

    def broken(self, exc: BaseException) -> bool:
        return isinstance(exc, cf.process.BrokenProcessPool)

    def restart(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)
        self.pool = self._new()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskPool:
    """Tasks on a Dask distributed cluster: ``address`` of its scheduler, or ``"local"`` for a
    LocalCluster of ``workers`` processes with one thread each."""

    def __init__(self, address: str, workers: int) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise StereoError("--dask needs the dask extra: pip install 'stereors[dask]'") from None
        self.cluster = None
        if address == "local":
            self.cluster = LocalCluster(
                n_workers=max(1, workers),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise StereoError(f"cannot reach the Dask scheduler at {address}: {exc}") from None

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        # pure=False: a retried segment is a new task, not the cached failure.
        return self.client.submit(fn, *args, pure=False, retries=0)

    def broken(self, exc: BaseException) -> bool:
        return False

    def restart(self) -> None:
        pass

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def ordered_results(
    pool: Any,
    fn: Callable[..., Any],
    tasks: Sequence[tuple[Any, ...]],
    *,
    labels: Sequence[str],
    retries: int = 2,
    window: int = 4,
    report: Callable[[str], None] = print,
) -> Iterator[Any]:
    """``fn(*task)`` of every task on ``pool``, yielded in task order, at most ``window`` in
    flight. A task that raises is resubmitted up to ``retries`` times, each failure
    reported; input errors (StereoError, ValueError, TypeError, FileNotFoundError) and a
    task out of tries raise ``StereoError`` naming the task's label."""
    pending: collections.deque[list[Any]] = collections.deque()
    nxt = 0

    def fill() -> None:
        nonlocal nxt
        while nxt < len(tasks) and len(pending) < window:
            pending.append([nxt, pool.submit(fn, *tasks[nxt]), 0])
            nxt += 1

    fill()
    while pending:
        k, fut, tries = pending[0]
        try:
            value = fut.result()
        except _INPUT_ERRORS as exc:
            raise StereoError(f"{labels[k]}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - anything else (a worker died, a flaky machine) gets another try
            if tries >= retries:
                raise StereoError(
                    f"{labels[k]} failed {tries + 1} times, last with {type(exc).__name__}: {exc}"
                ) from None
            report(f"{labels[k]} failed ({type(exc).__name__}: {exc}); retrying ({tries + 1} of {retries})")
            if pool.broken(exc):
                pool.restart()
                for item in list(pending)[1:]:
                    item[1] = pool.submit(fn, *tasks[item[0]])
            pending[0][1] = pool.submit(fn, *tasks[k])
            pending[0][2] = tries + 1
            continue
        pending.popleft()
        fill()
        yield value
