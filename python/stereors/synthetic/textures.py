"""Surface materials of the synthetic scenes: a colour and a procedural texture.

Textures are fixed to the surface, not to the image, so both cameras see the same pattern:
``NoiseTexture`` is solid value noise evaluated at the world point (feature size in metres),
``CheckerTexture`` a chessboard in a rectangle's own coordinates (square size in metres). A
material with ``texture=None`` is textureless (a plain colour: stereo matching cannot lock on).
Colours are BGR in [0, 1] (OpenCV's channel order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..kernels.validate import integer, positive_finite, real

__all__ = ["NoiseTexture", "CheckerTexture", "Material", "Texture"]


def _unit_interval(value: object, name: str) -> float:
    v = real(value, name)
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise ValueError(f"{name} must be in [0, 1], got {v}")
    return v


@dataclass(frozen=True)
class NoiseTexture:
    """Solid value noise with features from ``scale`` down to ``scale / 4`` metres.

    ``contrast`` in [0, 1] sets how far the brightness swings around the colour (0 = plain);
    ``seed`` (integer >= 0) picks the pattern.
    """

    scale: float = 0.04
    contrast: float = 0.8
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "scale", positive_finite(self.scale, "scale"))
        object.__setattr__(self, "contrast", _unit_interval(self.contrast, "contrast"))
        seed = integer(self.seed, "seed")
        if not 0 <= seed < 2**52:
            raise ValueError(f"seed must be an integer in [0, 2**52), got {seed}")
        object.__setattr__(self, "seed", seed)


@dataclass(frozen=True)
class CheckerTexture:
    """A chessboard of ``square``-metre squares starting at a rectangle's lower-left corner;
    dark squares have brightness 1 - ``contrast``."""

    square: float = 0.025
    contrast: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "square", positive_finite(self.square, "square"))
        object.__setattr__(self, "contrast", _unit_interval(self.contrast, "contrast"))


Texture = NoiseTexture | CheckerTexture | None


@dataclass(frozen=True)
class Material:
    """Colour (BGR, each in [0, 1]), texture (``None`` = textureless) and whether the surface
    glows (``emissive``: no shading, for bright blobs)."""

    colour: tuple[float, float, float] = (0.6, 0.6, 0.6)
    texture: Texture = NoiseTexture()
    emissive: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.colour, (tuple, list)) or len(self.colour) != 3:
            raise TypeError(f"colour must be a (blue, green, red) triple, got {self.colour!r}")
        colour = tuple(_unit_interval(c, "colour") for c in self.colour)
        object.__setattr__(self, "colour", colour)
        if self.texture is not None and not isinstance(self.texture, (NoiseTexture, CheckerTexture)):
            raise TypeError(
                f"texture must be a NoiseTexture, a CheckerTexture or None, got {type(self.texture).__name__}"
            )
        if not isinstance(self.emissive, bool):
            raise TypeError(f"emissive must be a bool, got {type(self.emissive).__name__}")

    @property
    def textured(self) -> bool:
        """True when the surface carries a pattern a stereo matcher can lock on."""
        return self.texture is not None and self.texture.contrast > 0

    def packed(self) -> list[float]:
        """The material fields of a packed primitive row (see rust/src/synthetic/raycast.rs)."""
        t = self.texture
        if isinstance(t, NoiseTexture):
            tex = [1.0, t.scale, t.contrast, float(t.seed)]
        elif isinstance(t, CheckerTexture):
            tex = [2.0, t.square, t.contrast, 0.0]
        else:
            tex = [0.0, 0.0, 0.0, 0.0]
        return [*self.colour, *tex, 1.0 if self.emissive else 0.0]
