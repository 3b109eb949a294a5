"""Pipelines over whole recordings: :func:`run` (and ``stereors run``) takes a source from
:mod:`stereors.sources`, runs one pipeline on every frame - in this process, a local process
pool or a Dask cluster - and writes per-frame files, a summary and the accumulated map;
:class:`McapResults` turns the results into an MCAP recording Foxglove and ``ros2 bag play`` read.
"""

from ._mcap import McapResults
from ._pipelines import PIPELINES
from ._result import FrameResult
from ._runner import Run, run
from ._steps import read_depth, read_disparity

__all__ = ["FrameResult", "McapResults", "PIPELINES", "Run", "read_depth", "read_disparity", "run"]
