"""The measurement pipelines of ``stereors run``: seed 003's objects and seed 001's gap,
per frame, with a picture of what was measured."""

from __future__ import annotations

import json

import cv2
import numpy as np

from ..measure.gap import GapMeasurement, draw_gap, measure_gap
from ..measure.objects import ObjectMeasurements, draw_objects, measure_objects
from ..sources import Frame
from ._result import FrameResult
from ._steps import Step, finite_or_blank, gray

__all__ = ["GapStep", "ObjectsStep"]


def _png(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"could not encode an image of shape {image.shape}")
    return buf.tobytes()


class ObjectsStep(Step):
    """Distance and size of the bright objects in each frame."""

    name = "objects"
    PARAMS = {"matcher": None, "min_distance": 0.2}

    def compute(self, frame: Frame) -> tuple[np.ndarray, ObjectMeasurements]:
        """The frame's (rectified) left image and the objects measured in it (no files)."""
        left, right = self.images(frame)
        found = measure_objects(
            left,
            right,
            self.rig,  # type: ignore[arg-type]
            matcher=self.params["matcher"],
            min_distance=self.params["min_distance"],
        )
        return left, found

    def process(self, frame: Frame) -> FrameResult:
        left, found = self.compute(frame)
        objs = [
            {
                "distance": round(o.distance, 4),
                "width": round(o.width, 4),
                "height": round(o.height, 4),
                "sigma": round(o.sigma, 4),
                "bbox": list(o.bbox),
            }
            for o in found
        ]
        row = {
            "objects": len(objs),
            "nearest": objs[0]["distance"] if objs else "",
            "measurements": json.dumps(objs),
            "reason": getattr(found, "reason", "") or "",
        }
        files = {f"objects/{frame.index:06d}.png": _png(draw_objects(left, found))}
        return self.result(frame, row, files, {"objects": objs})


class GapStep(Step):
    """The width of the gap ahead in each frame."""

    name = "gap"
    PARAMS = {"matcher": None, "module": 0.11, "min_range": 0.25}

    def compute(self, frame: Frame) -> tuple[np.ndarray, GapMeasurement]:
        """The frame's (rectified) left image and its gap measurement (no files)."""
        left, right = self.images(frame)
        m = measure_gap(
            gray(left),
            gray(right),
            self.rig,  # type: ignore[arg-type]
            matcher=self.params["matcher"],
            module=self.params["module"],
            min_range=self.params["min_range"],
        )
        return left, m

    def process(self, frame: Frame) -> FrameResult:
        left, m = self.compute(frame)
        row = {
            "found": bool(m.found),
            "width": finite_or_blank(m.width) if m.found else "",
            "width_class": finite_or_blank(m.width_class) if m.found and m.width_class is not None else "",
            "reason": m.reason,
        }
        files = {f"gap/{frame.index:06d}.png": _png(draw_gap(left, m))}
        return self.result(frame, row, files, {"gap": row})
