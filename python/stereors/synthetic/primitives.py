"""Scene primitives of the synthetic renderer (world frame, metres and radians).

Planes (floor, walls), rectangles and discs (boards, bright blobs), oriented boxes (chairs,
tables, platforms) and vertical capped cylinders (legs). Each knows its packed row for the
Rust ray caster (rust/src/synthetic/raycast.rs: kind, centre, frame rows, half sizes, material), the
point of it nearest to a camera, and whether a point is inside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..kernels.validate import positive_finite, real
from .textures import Material

__all__ = ["Plane", "Rectangle", "Disc", "Box", "Cylinder", "Primitive", "ROW_LEN"]

ROW_LEN = 24


def _vector(value: object, name: str) -> np.ndarray:
    if not isinstance(value, (tuple, list, np.ndarray)):
        raise TypeError(f"{name} must be a 3-vector (x, y, z) in metres, got {type(value).__name__}")
    v = np.asarray([real(c, name) for c in np.asarray(value, dtype=object).ravel()], dtype=np.float64)
    if v.shape != (3,):
        raise ValueError(f"{name} must have 3 components, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {tuple(v)}")
    return v


def _unit(value: object, name: str) -> np.ndarray:
    v = _vector(value, name)
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ValueError(f"{name} must be a non-zero vector")
    return v / n


def _flat_frame(normal: np.ndarray, up: np.ndarray) -> np.ndarray:
    # v is "up" projected into the plane, u = v x n points right when seen from the front.
    v = up - np.dot(up, normal) * normal
    nv = float(np.linalg.norm(v))
    if nv < 1e-9:
        raise ValueError("up must not be parallel to normal")
    v = v / nv
    u = np.cross(v, normal)
    return np.stack([u, v, normal])


def _row(
    kind: float, centre: np.ndarray, frame: np.ndarray, half: tuple[float, float, float], m: Material
) -> list[float]:
    return [kind, *centre, *frame.ravel(), *half, *m.packed()]


def _check_material(m: object) -> Material:
    if not isinstance(m, Material):
        raise TypeError(f"material must be a synthetic.Material, got {type(m).__name__}")
    return m


@dataclass(frozen=True)
class Plane:
    """An infinite plane through ``point`` with normal ``normal`` (a floor, a far wall)."""

    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", tuple(_vector(self.point, "point")))
        object.__setattr__(self, "normal", tuple(_unit(self.normal, "normal")))
        _check_material(self.material)

    def row(self) -> list[float]:
        n = np.array(self.normal)
        up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        return _row(0.0, np.array(self.point), _flat_frame(n, up), (0.0, 0.0, 0.0), self.material)

    def nearest_point(self, p: np.ndarray) -> np.ndarray:
        n = np.array(self.normal)
        return p - np.dot(p - np.array(self.point), n) * n

    def contains(self, p: np.ndarray) -> bool:
        return False


@dataclass(frozen=True)
class Rectangle:
    """A ``width`` x ``height`` metre rectangle centred at ``centre``, facing ``normal``, its
    height axis along ``up`` projected into its plane (a wall, a board, a bright panel)."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    width: float
    height: float
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", tuple(_vector(self.centre, "centre")))
        object.__setattr__(self, "normal", tuple(_unit(self.normal, "normal")))
        object.__setattr__(self, "up", tuple(_unit(self.up, "up")))
        object.__setattr__(self, "width", positive_finite(self.width, "width"))
        object.__setattr__(self, "height", positive_finite(self.height, "height"))
        _check_material(self.material)
        self.frame  # noqa: B018 - rejects up parallel to normal now, not at render time

    @property
    def frame(self) -> np.ndarray:
        """Rows: the width axis, the height axis and the normal, in the world frame."""
        return _flat_frame(np.array(self.normal), np.array(self.up))

    @property
    def corners(self) -> np.ndarray:
        f, c = self.frame, np.array(self.centre)
        hw, hh = self.width / 2, self.height / 2
        return np.array([c + su * hw * f[0] + sv * hh * f[1] for su in (-1, 1) for sv in (-1, 1)])

    def row(self) -> list[float]:
        return _row(1.0, np.array(self.centre), self.frame, (self.width / 2, self.height / 2, 0.0), self.material)

    def nearest_point(self, p: np.ndarray) -> np.ndarray:
        f, c = self.frame, np.array(self.centre)
        local = f @ (p - c)
        local = np.clip(local, [-self.width / 2, -self.height / 2, 0.0], [self.width / 2, self.height / 2, 0.0])
        return c + f.T @ local

    def contains(self, p: np.ndarray) -> bool:
        return False


@dataclass(frozen=True)
class Disc:
    """A disc of ``radius`` metres centred at ``centre`` facing ``normal`` (a bright blob)."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", tuple(_vector(self.centre, "centre")))
        object.__setattr__(self, "normal", tuple(_unit(self.normal, "normal")))
        object.__setattr__(self, "radius", positive_finite(self.radius, "radius"))
        _check_material(self.material)

    @property
    def frame(self) -> np.ndarray:
        n = np.array(self.normal)
        up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        return _flat_frame(n, up)

    def row(self) -> list[float]:
        return _row(2.0, np.array(self.centre), self.frame, (self.radius, 0.0, 0.0), self.material)

    def nearest_point(self, p: np.ndarray) -> np.ndarray:
        f, c = self.frame, np.array(self.centre)
        local = f @ (p - c)
        r = math.hypot(local[0], local[1])
        scale = min(1.0, self.radius / r) if r > 0 else 0.0
        return c + f.T @ np.array([local[0] * scale, local[1] * scale, 0.0])

    def contains(self, p: np.ndarray) -> bool:
        return False


@dataclass(frozen=True)
class Box:
    """A box of ``size`` = (length along x, width along y, height along z) metres centred at
    ``centre``, turned by ``yaw`` radians about the vertical axis."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", tuple(_vector(self.centre, "centre")))
        if not isinstance(self.size, (tuple, list, np.ndarray)) or len(self.size) != 3:
            raise TypeError(f"size must be a (length, width, height) triple in metres, got {self.size!r}")
        object.__setattr__(self, "size", tuple(positive_finite(s, "size") for s in self.size))
        yaw = real(self.yaw, "yaw")
        if not math.isfinite(yaw):
            raise ValueError(f"yaw must be finite, got {yaw}")
        object.__setattr__(self, "yaw", yaw)
        _check_material(self.material)

    @classmethod
    def on_floor(
        cls,
        x: float,
        y: float,
        size: tuple[float, float, float],
        *,
        yaw: float = 0.0,
        material: Material | None = None,
        floor_z: float = 0.0,
    ) -> Box:
        """A box standing on the floor (z = ``floor_z``) with its footprint centred at (x, y)."""
        box = cls((x, y, 0.0), size, yaw, material or Material())  # checks size and yaw
        return cls((x, y, floor_z + box.size[2] / 2), box.size, box.yaw, box.material)

    @property
    def frame(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def corners(self) -> np.ndarray:
        f, c, h = self.frame, np.array(self.centre), np.array(self.size) / 2
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return c + (signs * h) @ f

    def row(self) -> list[float]:
        half = tuple(s / 2 for s in self.size)
        return _row(3.0, np.array(self.centre), self.frame, half, self.material)  # type: ignore[arg-type]

    def nearest_point(self, p: np.ndarray) -> np.ndarray:
        f, c, h = self.frame, np.array(self.centre), np.array(self.size) / 2
        return c + f.T @ np.clip(f @ (p - c), -h, h)

    def contains(self, p: np.ndarray) -> bool:
        f, c, h = self.frame, np.array(self.centre), np.array(self.size) / 2
        return bool(np.all(np.abs(f @ (p - c)) < h))


@dataclass(frozen=True)
class Cylinder:
    """A vertical capped cylinder (a table or chair leg): ``radius`` and ``height`` metres,
    standing on ``base`` (the centre of its bottom cap)."""

    base: tuple[float, float, float]
    radius: float
    height: float
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", tuple(_vector(self.base, "base")))
        object.__setattr__(self, "radius", positive_finite(self.radius, "radius"))
        object.__setattr__(self, "height", positive_finite(self.height, "height"))
        _check_material(self.material)

    @property
    def centre(self) -> tuple[float, float, float]:
        b = self.base
        return (b[0], b[1], b[2] + self.height / 2)

    def row(self) -> list[float]:
        half = (self.radius, self.radius, self.height / 2)
        return _row(4.0, np.array(self.centre), np.eye(3), half, self.material)

    def nearest_point(self, p: np.ndarray) -> np.ndarray:
        c = np.array(self.centre)
        d = p - c
        r = math.hypot(d[0], d[1])
        scale = min(1.0, self.radius / r) if r > 0 else 0.0
        z = float(np.clip(d[2], -self.height / 2, self.height / 2))
        return c + np.array([d[0] * scale, d[1] * scale, z])

    def contains(self, p: np.ndarray) -> bool:
        c = np.array(self.centre)
        d = p - c
        return bool(math.hypot(d[0], d[1]) < self.radius and abs(d[2]) < self.height / 2)


Primitive = Plane | Rectangle | Disc | Box | Cylinder
