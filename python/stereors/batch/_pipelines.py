"""The pipelines ``stereors run`` knows, by name."""

from __future__ import annotations

from typing import Any

from ._map_steps import GedStep, OccupancyStep, TerrainStep
from ._measure_steps import GapStep, ObjectsStep
from ._steps import CloudStep, DepthStep, DisparityStep, Step

__all__ = ["PIPELINES", "build_step"]

PIPELINES: dict[str, type[Step]] = {
    s.name: s for s in (DisparityStep, DepthStep, CloudStep, GedStep, OccupancyStep, ObjectsStep, GapStep, TerrainStep)
}

# Steps already built in this process, so a worker running many segments builds each once.
_BUILT: dict[str, Step] = {}


def build_step(pipeline: str, rig: Any, params: dict[str, Any]) -> Step:
    """The step of ``pipeline`` for ``rig`` with ``params`` (cached per process)."""
    if pipeline not in PIPELINES:
        raise ValueError(f"pipeline must be one of {', '.join(PIPELINES)}, got {pipeline!r}")
    import pickle

    key = pipeline + repr(sorted(params.items())) + pickle.dumps(rig).hex()
    step = _BUILT.get(key)
    if step is None:
        if len(_BUILT) > 8:
            _BUILT.clear()
        step = _BUILT[key] = PIPELINES[pipeline](rig, params)
    return step
