"""Measurements from a stereo pair: gap width (Hough edges of the depth map), object distance
and size (blobs matched between the views), and the 360-degree terrain map of a turret sweep.

Distances and sizes in metres.
"""

from .gap import GapFrame, GapMeasurement, measure_gap
from .objects import ObjectMeasurement, ObjectMeasurements, measure_objects
from .terrain import DistanceBin, TerrainMapper

__all__ = [
    "DistanceBin",
    "GapFrame",
    "GapMeasurement",
    "ObjectMeasurement",
    "ObjectMeasurements",
    "TerrainMapper",
    "measure_gap",
    "measure_objects",
]
