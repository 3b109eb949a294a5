"""The station's reading of :class:`stereors.live.Pipeline`: plain, JSON-ready dicts and tuples
out of the pipeline's results, statistics and matcher descriptions (dataclasses or mappings),
so the web layer depends on the field names of the live API only."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["as_dict", "jsonable", "matcher_choices", "occupancy_of", "parameter_dicts", "stats_dict"]

# The fields of a matcher parameter description the page uses.
PARAMETER_FIELDS = ("name", "type", "default", "min", "max", "step")


def as_dict(obj: Any) -> dict[str, Any]:
    """The fields of a dataclass, mapping, named tuple or plain object as a dict."""
    if obj is None:
        return {}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return dict(obj)
    if hasattr(obj, "_asdict"):
        return dict(obj._asdict())
    return {k: v for k, v in vars(obj).items() if not k.startswith("_")}


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays turned into Python numbers and lists, and
    NaN / infinities into None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def parameter_dicts(descriptions: Any) -> list[dict[str, Any]]:
    """``matcher_parameters(name)``'s descriptions as dicts with at least
    :data:`PARAMETER_FIELDS` (None where a description has no such field)."""
    out = []
    for d in descriptions:
        fields = as_dict(d)
        row = {k: fields.get(k) for k in PARAMETER_FIELDS}
        row.update({k: v for k, v in fields.items() if k not in row})
        if isinstance(row["type"], type):
            row["type"] = row["type"].__name__
        out.append(jsonable(row))
    return out


def matcher_choices(pipeline: Any) -> list[str]:
    """The matcher names the pipeline can tune (:data:`stereors.live.LIVE_MATCHERS`, those
    whose ``matcher_parameters`` answers), the current one first."""
    from ..live import LIVE_MATCHERS

    current, _ = pipeline.matcher_settings()
    usable = []
    for n in [current, *(n for n in LIVE_MATCHERS if n != current)]:
        try:
            pipeline.matcher_parameters(n)
        except (ValueError, TypeError, KeyError):
            continue
        usable.append(n)
    return usable


def occupancy_of(result: Any) -> tuple[Any, tuple[float, float, float] | None] | None:
    """(grid, robot pose (x, y, heading) in the grid's frame, metres and radians, or None) of a
    result's occupancy step, or None when the step does not run."""
    from ..maps.occupancy import OccupancyGrid

    grid = getattr(result, "occupancy", None)
    if not isinstance(grid, OccupancyGrid):
        return None
    pose = getattr(result, "pose", None)
    if pose is None:
        return grid, None
    x, y, heading = (float(v) for v in tuple(pose)[:3])
    return grid, (x, y, heading)


def stats_dict(stats: Any) -> dict[str, Any]:
    """``Pipeline.stats()`` as JSON-ready data."""
    return jsonable(as_dict(stats))
