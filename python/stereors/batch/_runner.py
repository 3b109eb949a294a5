"""``stereors.run``: a pipeline over a whole recording, frame by frame, in order - serially,
in a local process pool or on a Dask cluster - writing each frame's outputs (resumable) and
the accumulated map of a map pipeline."""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..errors import StereoError
from ..rig import StereoRig
from ..sources import StereoSource, open_source
from ..sources._video import SideBySideSource, VideoSource
from ._execute import DaskPool, LocalPool, ordered_results, run_segment, segments
from ._output import RunFolder
from ._pipelines import PIPELINES, build_step
from ._result import FrameResult

__all__ = ["Run", "run"]


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


def _resolve_rig(rig: Any, source: StereoSource) -> Any:
    if rig is None:
        return source.rig
    if isinstance(rig, (str, os.PathLike)):
        from ..calibration.rig_files import load_rig

        return load_rig(os.fspath(rig))
    return rig


def _rig_size(rig: Any) -> tuple[int, int] | None:
    from ..calibration import StereoCalibration

    if isinstance(rig, StereoCalibration):
        rig = rig.rig
    return (rig.width, rig.height) if isinstance(rig, StereoRig) else None


class Run:
    """The iterator :func:`run` returns: the frames' :class:`FrameResult` in frame order.

    Attributes
    ----------
    source : StereoSource
        The recording.
    summary : dict
        Filled when the iteration ends: frames, computed / resumed counts, seconds, frames
        per second, map files, the source's notes.
    notes : list of str
        What the source skipped and which segments were retried.
    """

    def __init__(
        self,
        pipeline: str,
        source: StereoSource,
        output: Path | None,
        rig: Any,
        params: dict[str, Any],
        *,
        workers: int,
        dask: str | None,
        segment: int | None,
        resume: bool,
        progress: bool,
        keep_data: bool,
        retries: int,
        report: Callable[[str], None],
    ) -> None:
        self.pipeline, self.source, self.output = pipeline, source, output
        self.rig, self.params, self.workers, self.dask = rig, params, workers, dask
        self.segment, self.progress, self.keep_data, self.retries = segment, progress, keep_data, retries
        self.report = report
        self.notes: list[str] = []
        self.summary: dict[str, Any] = {}
        self.step = build_step(pipeline, rig, params)
        try:
            self.length: int | None = len(source)
        except TypeError:
            self.length = None
        if self.length == 0:
            raise StereoError(f"source {source.name} has no frames")
        first = next(iter(source.frames(0, 1)), None)
        if first is None:
            raise StereoError(f"source {source.name} has no frames")
        size = _rig_size(rig)
        if size is not None and size != first.size:
            raise StereoError(
                f"the rig is for {size[0]}x{size[1]} images but the frames of {source.name} are "
                f"{first.size[0]}x{first.size[1]}"
            )
        self.folder = None
        if output is not None:
            config = {"pipeline": pipeline, "params": self.step.params, "source": source.describe(), "rig": repr(rig)}
            self.folder = RunFolder(output, config, resume=resume)
        self._iter = self._results()

    def __iter__(self) -> Run:
        return self

    def __next__(self) -> FrameResult:
        return next(self._iter)

    def _computed(self, todo: list[int]) -> Iterator[FrameResult]:
        if not todo:
            return
        parallel = self.workers > 1 or self.dask is not None
        if parallel and self.length is None:
            self.notes.append(f"{self.source.name} is live: its frames are read and processed in this process")
        if not parallel or self.length is None:
            wanted = set(todo) if self.length is not None else None
            for frame in self.source.frames(todo[0], None if self.length is None else todo[-1] + 1, wanted):
                yield self.step.process(frame)
            return
        n_workers = max(1, self.workers)
        if self.segment is not None:
            size = self.segment
        elif isinstance(self.source, (VideoSource, SideBySideSource)):
            size = math.ceil(len(todo) / n_workers)  # a video is read from its start: few, long segments
        else:
            size = max(1, min(32, math.ceil(len(todo) / (4 * n_workers))))
        parts = segments(todo, size)
        keep = None if self.keep_data else list(self.step.CONTRIBUTION)
        tasks = [(self.pipeline, self.params, self.rig, self.source, p, keep) for p in parts]
        labels = [f"{self.source.name} frames {p[0]}-{p[-1]}" for p in parts]
        pool: Any = DaskPool(self.dask, n_workers) if self.dask is not None else LocalPool(n_workers)

        def report(message: str) -> None:
            self.notes.append(message)
            self.report(message)

        try:
            for batch in ordered_results(
                pool, run_segment, tasks, labels=labels, retries=self.retries, window=2 * n_workers, report=report
            ):
                yield from batch
        finally:
            pool.close()

    def _results(self) -> Iterator[FrameResult]:
        from tqdm import tqdm  # type: ignore[import-untyped]

        start = time.perf_counter()
        n = self.length
        done: dict[int, FrameResult] = {}
        if self.folder is not None and n is not None:
            for i in range(n):
                r = self.folder.done(i)
                if r is not None:
                    done[i] = r
        todo = [i for i in range(n) if i not in done] if n is not None else [0]
        acc = self.step.accumulator()
        rows: list[dict[str, Any]] = []
        computed = self._computed(todo)
        bar = tqdm(
            total=n,
            initial=len(done),
            unit="frame",
            desc=self.source.name,
            disable=not self.progress,
            file=sys.stderr,
            smoothing=0.1,
        )
        pending = next(computed, None)
        resumed = sorted(done)
        k = count = 0
        try:
            while k < len(resumed) or pending is not None:
                # Merge the finished frames of an earlier run with the computed ones, by index.
                if k < len(resumed) and (pending is None or resumed[k] < pending.index):
                    r = done.pop(resumed[k])
                    k += 1
                    if self.keep_data or acc is not None:
                        r.data = self.step.load(self.folder.root, r.paths)  # type: ignore[union-attr]
                else:
                    assert pending is not None
                    r = pending
                    if self.folder is not None:
                        self.folder.write(r)
                    r.files = {}
                    count += 1
                    pending = next(computed, None)
                    bar.update(1)
                if acc is not None:
                    acc.add(r.data)
                if not self.keep_data:
                    r.data = {}
                rows.append({"frame": r.index, "timestamp": f"{r.timestamp:.9f}", **r.row})
                yield r
        finally:
            bar.close()
        seconds = time.perf_counter() - start
        self.notes = list(self.source.notes) + self.notes
        maps = acc.finish(self.folder.root) if acc is not None and self.folder is not None else {}
        self.summary = {
            "pipeline": self.pipeline,
            "source": self.source.describe(),
            "frames": len(rows),
            "computed": count,
            "resumed": len(rows) - count,
            "seconds": round(seconds, 3),
            "fps": round(count / seconds, 3) if seconds > 0 else 0.0,
            "workers": self.workers,
            "dask": self.dask,
            "params": self.step.params,
            "notes": self.notes,
            **maps,
        }
        if acc is not None:
            self.accumulated = acc
        if self.folder is not None:
            self.folder.write_summary(rows, self.summary)


def run(
    pipeline: str,
    source: Any,
    output: str | os.PathLike[str] | None = None,
    *,
    rig: Any = None,
    workers: int = 1,
    dask: str | None = None,
    segment: int | None = None,
    resume: bool = True,
    progress: bool = False,
    keep_data: bool = True,
    retries: int = 2,
    report: Callable[[str], None] = _stderr,
    **params: Any,
) -> Run:
    """Run ``pipeline`` over every frame of ``source``; an iterator of :class:`FrameResult` in
    frame order.

    Parameters
    ----------
    pipeline : str
        One of ``disparity``, ``depth``, ``cloud``, ``ged``, ``occupancy``, ``objects``,
        ``gap``, ``terrain``.
    source : StereoSource or str
        A :mod:`stereors.sources` source, or a SOURCE argument as ``stereors run`` takes it.
    output : path, optional
        Folder for the per-frame files, ``frames/`` markers, ``summary.csv`` /
        ``summary.json`` and the map of a map pipeline. A rerun into the same folder skips
        the frames that are complete (``resume=False`` computes everything again).
    rig : StereoRig, StereoCalibration or path, optional
        The rectified rig (or a calibration: each pair is rectified first); by default the
        one the source carries (a bag's CameraInfo). Every pipeline but ``disparity`` needs one.
    workers : int
        Processes of a local pool (1: in this process).
    dask : str, optional
        A Dask scheduler address, or ``"local"`` for a LocalCluster of ``workers`` processes.
    segment : int, optional
        Frames per task of a pool or cluster (default: about four tasks per worker, a video
        one task per worker).
    progress : bool
        Show a tqdm progress bar (frames, frames per second, time left) on stderr.
    keep_data : bool
        Keep each frame's arrays in its result (False: rows and paths only, less memory).
    retries : int
        Further tries of a failed task (a dead worker, a lost machine) before the run fails.
    params
        The pipeline's settings, e.g. ``matcher``, ``num_disparities``, ``block_size``.

    Examples
    --------
    >>> from stereors import sources
    >>> results = run("disparity", sources.synthetic(2, width=96, height=64), num_disparities=16)
    >>> [(r.index, r.data["disparity"].shape) for r in results]
    [(0, (64, 96)), (1, (64, 96))]
    """
    if pipeline not in PIPELINES:
        raise StereoError(f"pipeline must be one of {', '.join(PIPELINES)}, got {pipeline!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an int >= 1, got {workers!r}")
    if segment is not None and (isinstance(segment, bool) or not isinstance(segment, int) or segment < 1):
        raise ValueError(f"segment must be None or an int >= 1 frames, got {segment!r}")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be an int >= 0, got {retries!r}")
    src = source if isinstance(source, StereoSource) else open_source(source)
    r = _resolve_rig(rig, src)
    return Run(
        pipeline,
        src,
        None if output is None else Path(output),
        r,
        params,
        workers=workers,
        dask=dask,
        segment=segment,
        resume=resume,
        progress=progress,
        keep_data=keep_data,
        retries=retries,
        report=report,
    )
