"""The live measurements as plain JSON values, for the recording and the Foxglove stream:
the GED grid, the objects and the gap, every length in metres, NaN (nothing measured) as
``null`` (JSON has no NaN)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["ged_json", "gap_json", "measurement_text", "objects_json"]


def _num(value: Any) -> float | None:
    v = float(value)
    return v if math.isfinite(v) else None


def _grid(values: np.ndarray) -> list[list[Any]]:
    return [[_num(v) if a.dtype.kind == "f" else bool(v) for v in row] for a in [np.asarray(values)] for row in a]


def ged_json(ged: Any) -> dict[str, Any]:
    """A :class:`stereors.GEDMap`'s cells: ``min_depth_m`` (rows x cols, ``far_m`` where no
    edge is nearer), ``occupied`` and ``measured`` (bool grids)."""
    rows, cols = np.asarray(ged.min_depth).shape
    return {
        "rows": int(rows),
        "cols": int(cols),
        "far_m": float(ged.far),
        "min_depth_m": _grid(np.asarray(ged.min_depth, np.float64)),
        "occupied": _grid(np.asarray(ged.occupied, bool)),
        "measured": _grid(np.asarray(ged.measured, bool)),
    }


def objects_json(objects: Any) -> dict[str, Any]:
    """The objects (nearest first) with their distance, size, error and image position, and
    the reason an empty list is empty."""
    return {
        "objects": [
            {
                "distance_m": _num(o.distance),
                "width_m": _num(o.width),
                "height_m": _num(o.height),
                "sigma_m": _num(o.sigma),
                "bbox_px": [int(v) for v in o.bbox],
                "disparity_px": _num(o.disparity),
                "dense_distance_m": _num(o.dense_distance),
                "centroid_left_px": [_num(v) for v in o.centroid_left],
            }
            for o in objects
        ],
        "reason": str(getattr(objects, "reason", "")),
    }


def gap_json(gap: Any) -> dict[str, Any]:
    """A :class:`stereors.GapMeasurement`: found or why not, the width (and its class when
    quantised), the ranges to both sides, the spread and the confidence."""
    return {
        "found": bool(gap.found),
        "reason": str(gap.reason),
        "width_m": _num(gap.width),
        "width_class_m": _num(gap.width_class),
        "modules": int(gap.modules),
        "near_range_m": _num(gap.near_range),
        "far_range_m": _num(gap.far_range),
        "spread_m": _num(gap.spread),
        "confidence": _num(gap.confidence),
    }


def measurement_text(value: dict[str, Any]) -> str:
    """``value`` as strict JSON text (no NaN: :func:`json.loads` of any reader takes it)."""
    return json.dumps(value, allow_nan=False, separators=(",", ":"))
