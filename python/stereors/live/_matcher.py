"""The live pipeline's matcher: a name, its parameters with their allowed ranges (so a user
interface can build one slider per parameter), validation before anything changes, the
matcher object built from them, and the FileStorage file the drop-ins read.

``"bm"`` and ``"sgbm"`` are the drop-ins :class:`stereors.StereoBM` / :class:`stereors.StereoSGBM`
with cv2's parameter names and the defaults of the registry's ``"bm"`` / ``"sgbm"`` (uniqueness,
speckle filter, 8-path mode); ``"dense"`` / ``"dense_fast"`` are :class:`stereors.DenseStereo`'s
presets; ``"sad"`` is stereors' SAD block matcher.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import cv2

from .._io import write_bytes_atomic
from ..matching.registry import Matcher, resolve_matcher

__all__ = ["LIVE_MATCHERS", "MatcherSettings", "Parameter", "load_settings"]


@dataclass(frozen=True)
class Parameter:
    """One matcher parameter: ``kind`` is ``"int"`` or ``"bool"``; an int lies in
    ``minimum..maximum`` on the grid ``minimum + k * step`` (``odd``: odd values only)."""

    name: str
    kind: str
    default: Any
    minimum: int | None = None
    maximum: int | None = None
    step: int | None = None
    odd: bool = False
    help: str = ""

    def describe(self) -> dict[str, Any]:
        """The description a user interface builds a control from (plain JSON values)."""
        return {
            "name": self.name,
            "type": self.kind,
            "default": self.default,
            "min": self.minimum,
            "max": self.maximum,
            "step": self.step,
            "odd": self.odd,
            "help": self.help,
        }

    def check(self, value: Any) -> Any:
        """``value`` as this parameter's type, or TypeError / ValueError naming the parameter
        and what it accepts."""
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise TypeError(f"{self.name} must be true or false, got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TypeError(f"{self.name} must be an integer, got {type(value).__name__} {value!r}")
        if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
            raise ValueError(f"{self.name} must be a whole number, got {value!r}")
        v = int(value)
        assert self.minimum is not None and self.maximum is not None and self.step is not None
        if not self.minimum <= v <= self.maximum:
            raise ValueError(f"{self.name} must be from {self.minimum} to {self.maximum}, got {v}")
        if self.odd and v % 2 == 0:
            raise ValueError(f"{self.name} must be odd (from {self.minimum} to {self.maximum}), got {v}")
        if (v - self.minimum) % self.step:
            raise ValueError(
                f"{self.name} must be {self.minimum} plus a multiple of {self.step} (up to {self.maximum}), got {v}"
            )
        return v


def _int(name: str, default: int, lo: int, hi: int, step: int = 1, odd: bool = False, help: str = "") -> Parameter:
    return Parameter(name, "int", default, lo, hi, step, odd, help)


_CV_COMMON = (
    _int("minDisparity", 0, -128, 128, help="smallest disparity searched, pixels"),
    _int("numDisparities", 64, 16, 256, 16, help="disparities searched, pixels (a multiple of 16)"),
)
_SPECKLE = (
    _int("speckleWindowSize", 50, 0, 1000, help="largest speckle blob removed, pixels (0: off)"),
    _int("speckleRange", 2, 0, 64, help="largest disparity step inside a speckle blob, 1/16 px units as cv2"),
)

#: Matcher name -> its parameters, in the order a panel shows them.
LIVE_MATCHERS: dict[str, tuple[Parameter, ...]] = {
    "bm": (
        *_CV_COMMON,
        _int("blockSize", 15, 5, 255, 2, odd=True, help="SAD window side, pixels"),
        _int("preFilterType", 1, 0, 1, help="0: normalized response, 1: x-Sobel"),
        _int("preFilterSize", 9, 5, 255, 2, odd=True, help="pre-filter window, pixels"),
        _int("preFilterCap", 31, 1, 63, help="pre-filter clip"),
        _int("textureThreshold", 10, 0, 1000, help="smallest texture sum of a matched window"),
        _int("uniquenessRatio", 10, 0, 100, help="margin of the best match over the others, percent"),
        *_SPECKLE,
        _int("disp12MaxDiff", -1, -1, 256, help="left-right check tolerance, pixels (-1: off)"),
    ),
    "sgbm": (
        *_CV_COMMON,
        _int("blockSize", 5, 1, 31, 2, odd=True, help="matching window side, pixels"),
        _int("P1", 200, 0, 100000, help="penalty of a disparity change of 1 (typical 8 * blockSize^2)"),
        _int("P2", 800, 0, 400000, help="penalty of a larger change, >= P1 (typical 32 * blockSize^2)"),
        _int("disp12MaxDiff", 1, -1, 256, help="left-right check tolerance, pixels"),
        _int("preFilterCap", 0, 0, 63, help="x-derivative clip (raised to 15 by the matcher)"),
        _int("uniquenessRatio", 5, 0, 100, help="margin of the best match over the others, percent"),
        *_SPECKLE,
        _int("mode", cv2.STEREO_SGBM_MODE_HH, 0, 3, help="0: 5 paths, 1: 8 paths, 2: 3-way, 3: 4 paths"),
    ),
    "dense": (
        _int("num_disparities", 64, 16, 256, 16, help="disparities searched, pixels"),
        _int("min_disparity", 0, -128, 128, help="smallest disparity searched, pixels"),
        _int("lr_tolerance", 1, 0, 16, help="left-right check tolerance, pixels"),
        Parameter("fill", "bool", True, help="fill occlusions and mismatches"),
    ),
    "sad": (
        _int("num_disparities", 64, 16, 256, 16, help="disparities searched, pixels"),
        _int("block_size", 11, 3, 51, 2, odd=True, help="SAD window side, pixels"),
        Parameter("subpixel", "bool", True, help="parabola sub-pixel fit"),
    ),
}
LIVE_MATCHERS["dense_fast"] = LIVE_MATCHERS["dense"]

# FileStorage object names of the matchers the drop-ins do not read (cv2.FileStorage does).
_FS_NAMES = {"dense": "stereors.DenseStereo", "dense_fast": "stereors.DenseStereo", "sad": "stereors.SadMatcher"}


def _name(name: Any) -> str:
    if not isinstance(name, str):
        raise TypeError(f"matcher must be a str, one of {', '.join(LIVE_MATCHERS)}, got {type(name).__name__}")
    key = name.strip().casefold()
    if key not in LIVE_MATCHERS:
        raise ValueError(f"matcher must be one of {', '.join(LIVE_MATCHERS)}, got {name!r}")
    return key


@dataclass(frozen=True)
class MatcherSettings:
    """A validated matcher choice: ``name`` and every one of its parameters."""

    name: str
    params: dict[str, Any]

    @staticmethod
    def parameters(name: str) -> list[dict[str, Any]]:
        """Descriptions of ``name``'s parameters (see :meth:`Parameter.describe`)."""
        return [p.describe() for p in LIVE_MATCHERS[_name(name)]]

    @classmethod
    def make(
        cls,
        name: str,
        params: dict[str, Any] | None = None,
        *,
        base: MatcherSettings | None = None,
        size: tuple[int, int] | None = None,
    ) -> MatcherSettings:
        """Validated settings: ``params`` over ``base``'s (when it is the same matcher) or the
        defaults; ``size`` (width, height) of the images checks that the search and the
        window fit. Raises TypeError / ValueError naming the parameter; nothing is built."""
        key = _name(name)
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise TypeError(f"params must be a dict of parameter name to value, got {type(params).__name__}")
        specs = {p.name: p for p in LIVE_MATCHERS[key]}
        unknown = sorted(set(params) - set(specs))
        if unknown:
            raise TypeError(
                f"matcher {key!r} has no parameter {', '.join(map(str, unknown))}; it has {', '.join(specs)}"
            )
        start = dict(base.params) if base is not None and base.name == key else {n: p.default for n, p in specs.items()}
        merged = {**start, **{n: specs[n].check(v) for n, v in params.items()}}
        if key == "sgbm" and merged["P2"] < merged["P1"]:
            raise ValueError(f"P2 must be >= P1 = {merged['P1']}, got {merged['P2']}")
        if size is not None:
            _check_fits(key, merged, size)
        return cls(key, merged)

    def build(self) -> tuple[Any, Matcher]:
        """The matcher object (a drop-in, DenseStereo or None for SAD) and the
        ``(left, right) -> float32 disparity`` (pixels, NaN invalid) calling it."""
        p = self.params
        if self.name in ("bm", "sgbm"):
            from ..cv.stereo_bm import StereoBM
            from ..cv.stereo_sgbm import StereoSGBM

            obj: Any = StereoBM() if self.name == "bm" else StereoSGBM()
            for k, v in p.items():
                getattr(obj, "set" + k[0].upper() + k[1:])(v)
            return obj, resolve_matcher(obj)
        if self.name in ("dense", "dense_fast"):
            from ..matching.dense import DenseStereo

            preset: Literal["quality", "fast"] = "quality" if self.name == "dense" else "fast"
            stereo = DenseStereo(
                p["num_disparities"], p["min_disparity"], preset, fill=p["fill"], lr_tolerance=p["lr_tolerance"]
            )
            return stereo, resolve_matcher(lambda left, right: stereo.compute(left, right).disparity)
        from ..matching.builtin import SadMatcher

        sad = SadMatcher(p["num_disparities"], p["block_size"], p["subpixel"])
        return sad, resolve_matcher(sad)

    @property
    def num_disparities(self) -> int:
        """The search range, pixels (what a map's reach is computed from)."""
        return int(self.params.get("numDisparities", self.params.get("num_disparities", 64)))

    @property
    def block_size(self) -> int:
        """The window side, pixels (5 for the census matchers, whose window is fixed)."""
        return int(self.params.get("blockSize", self.params.get("block_size", 5)))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the settings as a FileStorage file (format by extension: .yml/.yaml, .xml,
        .json): for ``"bm"`` / ``"sgbm"`` exactly what cv2's ``save`` writes, so
        ``cv2.StereoBM.create().read(...)``, ``stereors.StereoBM.load`` and their SGBM twins
        read it; for the others a FileStorage map of the parameters. Atomic."""
        target = Path(os.fspath(path))
        if target.suffix.lower() not in (".yml", ".yaml", ".xml", ".json"):
            raise ValueError(f"path must end in .yml, .yaml, .xml or .json, got {target.name!r}")
        obj, _ = self.build()
        if self.name in ("bm", "sgbm"):
            obj.save(target)
            return target
        fs = cv2.FileStorage(target.suffix, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        fs.startWriteStruct("my_object", cv2.FileNode_MAP)
        fs.write("name", _FS_NAMES[self.name])
        fs.write("matcher", self.name)
        for k, v in self.params.items():
            fs.write(k, int(v))
        fs.endWriteStruct()
        write_bytes_atomic(target, fs.releaseAndGetString().encode("utf-8"))
        return target


def load_settings(path: str | os.PathLike[str]) -> tuple[str, dict[str, Any]]:
    """The matcher name and parameters of a FileStorage file :meth:`MatcherSettings.save`
    (or cv2's ``save`` of a StereoBM / StereoSGBM) wrote; a key the file lacks keeps its
    default. Raises ValueError for a file that holds no matcher settings."""
    p = Path(os.fspath(path))
    if not p.is_file():
        raise FileNotFoundError(f"matcher file {str(p)!r} does not exist")
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    try:
        node = fs.getFirstTopLevelNode()
        kind = node.getNode("name").string() if node.isMap() else ""
        name = {"StereoMatcher.BM": "bm", "StereoMatcher.SGBM": "sgbm"}.get(kind)
        if name is None and kind in _FS_NAMES.values():
            name = node.getNode("matcher").string()
        if name not in LIVE_MATCHERS:
            raise ValueError(f"{p} holds no matcher settings (its object is {kind or 'unnamed'!r})")
        params: dict[str, Any] = {}
        for spec in LIVE_MATCHERS[name]:
            v = node.getNode(spec.name)
            if v.isInt() or v.isReal():
                params[spec.name] = bool(v.real()) if spec.kind == "bool" else int(v.real())
    finally:
        fs.release()
    return name, params


def _check_fits(name: str, p: dict[str, Any], size: tuple[int, int]) -> None:
    w, h = size
    n = p.get("numDisparities", p.get("num_disparities"))
    lo = p.get("minDisparity", p.get("min_disparity", 0))
    b = p.get("blockSize", p.get("block_size", 1))
    if lo + n >= w:
        which = "numDisparities" if "numDisparities" in p else "num_disparities"
        raise ValueError(f"{which} + min disparity must be below the image width {w} px, got {lo + n}")
    if b >= min(w, h):
        which = "blockSize" if "blockSize" in p else "block_size"
        raise ValueError(f"{which} must be smaller than the image ({w}x{h} px), got {b}")
