"""A synthetic scene: named objects made of primitives, a light and a background.

An object (a chair, a table, a wall) groups the primitives it is made of, so the ground
truth can say where each object is and how near it comes to the camera. Units: metres and
radians in the world frame of :mod:`stereors.synthetic.camera` (x forward, y left, z up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kernels.validate import real
from .primitives import ROW_LEN, Box, Cylinder, Disc, Plane, Primitive, Rectangle

__all__ = ["SceneObject", "Scene"]

_PRIMITIVES = (Plane, Rectangle, Disc, Box, Cylinder)


@dataclass(frozen=True)
class SceneObject:
    """One named thing in a scene.

    Parameters
    ----------
    name : str
        Unique within the scene, e.g. ``"chair 1"``.
    parts : tuple of primitives
        What it is made of (at least one).
    kind : str
        What it is for the truth: ``"floor"``, ``"wall"``, ``"obstacle"``, ``"blob"``,
        ``"platform"``, ``"board"``...
    """

    name: str
    parts: tuple[Primitive, ...]
    kind: str = "obstacle"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"name must be a non-empty str, got {self.name!r}")
        parts = tuple(self.parts) if isinstance(self.parts, (tuple, list)) else (self.parts,)
        if not parts:
            raise ValueError(f"parts of object {self.name!r} must hold at least one primitive")
        for p in parts:
            if not isinstance(p, _PRIMITIVES):
                raise TypeError(f"parts of object {self.name!r} must be primitives, got {type(p).__name__}")
        object.__setattr__(self, "parts", parts)

    def contains(self, point: np.ndarray) -> bool:
        """True if ``point`` (world, metres) is strictly inside a solid part."""
        return any(p.contains(point) for p in self.parts)

    def nearest_point(self, point: np.ndarray) -> np.ndarray:
        """The point of the object nearest to ``point`` (world, metres)."""
        best = min((p.nearest_point(point) for p in self.parts), key=lambda q: float(np.linalg.norm(q - point)))
        return np.asarray(best)

    def bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Axis-aligned (min, max) corners in the world, metres; None if the object is unbounded."""
        pts = []
        for p in self.parts:
            if isinstance(p, Plane):
                return None
            if isinstance(p, (Box, Rectangle)):
                pts.append(p.corners)
            elif isinstance(p, Cylinder):
                b, r = np.array(p.base), p.radius
                pts.append(
                    np.array([b + (sx * r, sy * r, z) for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, p.height)])
                )
            else:
                f, c, r = p.frame, np.array(p.centre), p.radius
                pts.append(np.array([c + su * r * f[0] + sv * r * f[1] for su in (-1, 1) for sv in (-1, 1)]))
        allp = np.concatenate(pts)
        return allp.min(axis=0), allp.max(axis=0)

    def nearest_depth(self, origin: np.ndarray, rotation: np.ndarray) -> float:
        """Smallest camera-z (metres) of the object for a camera at ``origin`` with
        camera-to-world ``rotation``; -inf for an unbounded object. A linear function is
        smallest at a corner, or for a circle at the rim point along the view axis."""
        axis = rotation[:, 2]
        best = math.inf
        for p in self.parts:
            if isinstance(p, Plane):
                return -math.inf
            if isinstance(p, (Box, Rectangle)):
                best = min(best, float(np.min((p.corners - origin) @ axis)))
                continue
            if isinstance(p, Cylinder):
                circles = [(np.array(p.base), np.eye(3)), (np.array(p.base) + (0, 0, p.height), np.eye(3))]
            else:
                circles = [(np.array(p.centre), p.frame)]
            for centre, f in circles:
                reach = p.radius * math.hypot(float(f[0] @ axis), float(f[1] @ axis))
                best = min(best, float((centre - origin) @ axis) - reach)
        return best


@dataclass(frozen=True)
class Scene:
    """What the renderer draws.

    Parameters
    ----------
    objects : tuple of SceneObject
        At least one; names unique.
    light : (3,) float
        Direction towards the light in the world frame (normalised here).
    ambient : float
        Brightness of a surface lit edge-on, as a fraction of full light, in [0, 1].
    background : float
        Brightness (0..1, all channels) where no surface is hit.
    """

    objects: tuple[SceneObject, ...]
    light: tuple[float, float, float] = (-0.4, 0.3, 0.87)
    ambient: float = 0.55
    background: float = 0.0

    def __post_init__(self) -> None:
        objs = tuple(self.objects) if isinstance(self.objects, (tuple, list)) else None
        if objs is None:
            raise TypeError(f"objects must be a tuple of SceneObject, got {type(self.objects).__name__}")
        if not objs:
            raise ValueError("objects must hold at least one SceneObject: the scene is empty")
        for o in objs:
            if not isinstance(o, SceneObject):
                raise TypeError(f"objects must hold SceneObject values, got {type(o).__name__}")
        names = [o.name for o in objs]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"objects must have unique names, repeated: {dupes}")
        object.__setattr__(self, "objects", objs)
        light = np.asarray([real(v, "light") for v in self.light], dtype=np.float64)
        if light.shape != (3,) or not np.all(np.isfinite(light)) or not np.any(light):
            raise ValueError(f"light must be a finite non-zero 3-vector, got {self.light!r}")
        object.__setattr__(self, "light", tuple(light / np.linalg.norm(light)))
        for name in ("ambient", "background"):
            v = real(getattr(self, name), name)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"{name} must be in [0, 1], got {v}")
            object.__setattr__(self, name, v)

    @classmethod
    def of(cls, *primitives: Primitive, **options: object) -> Scene:
        """A scene whose objects are single primitives named ``"0"``, ``"1"``, ..."""
        return cls(tuple(SceneObject(str(i), (p,)) for i, p in enumerate(primitives)), **options)  # type: ignore[arg-type]

    def __getitem__(self, name: str) -> SceneObject:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 24) float64 primitive rows for the Rust kernels and the (N,) object index of each."""
        rows, owner = [], []
        for i, o in enumerate(self.objects):
            for p in o.parts:
                rows.append(p.row())
                owner.append(i)
        packed = np.asarray(rows, dtype=np.float64).reshape(-1, ROW_LEN)
        return np.ascontiguousarray(packed), np.asarray(owner, dtype=np.int32)

    def textured_primitives(self) -> np.ndarray:
        """(N,) bool: which packed primitive carries a texture."""
        return np.array([p.material.textured for o in self.objects for p in o.parts])

    def check_viewpoint(self, point: np.ndarray, name: str) -> None:
        """Raise ValueError naming ``name`` if ``point`` is inside a solid object."""
        for o in self.objects:
            if o.contains(np.asarray(point, dtype=np.float64)):
                x, y, z = (float(v) for v in point)
                raise ValueError(f"{name} at ({x:.3f}, {y:.3f}, {z:.3f}) m is inside object {o.name!r}")
