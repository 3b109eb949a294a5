"""What the fuzz suite calls and with what: every public callable of stereors (from
``stereors.__all__``, the public modules it names and the classes' public methods), every
CLI subcommand with its options, and pools of wrong values (types, dtypes, shapes, extreme
numbers) and corrupted files. A case is a small JSON-able list of indices, so the test can
draw cases with hypothesis and a worker subprocess can rebuild the same values."""

from __future__ import annotations

import fractions
import inspect
import math
import types
from pathlib import Path
from typing import Any

import numpy as np

import stereors

FAMILIES = ("arrays", "scalars", "files", "CLI")
FILE_PARAMS = {"path", "filename", "file", "src", "source", "yaml_path", "calibration", "log"}
H, W = 24, 32


# -- targets ----------------------------------------------------------------------------


def _public_callables() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in stereors.__all__:
        obj = getattr(stereors, name)
        if isinstance(obj, types.ModuleType):
            for sub in getattr(obj, "__all__", ()):
                member = getattr(obj, sub, None)
                if callable(member):
                    out[f"{name}.{sub}"] = member
        elif inspect.isclass(obj) and not issubclass(obj, BaseException):
            out[name] = obj
            for attr in dir(obj):
                raw = inspect.getattr_static(obj, attr)
                owner = getattr(getattr(raw, "__func__", raw), "__module__", "") or ""
                if attr.startswith("_") or not owner.startswith("stereors"):
                    continue
                if isinstance(raw, (classmethod, staticmethod)):
                    out[f"{name}.{attr}"] = getattr(obj, attr)
                elif inspect.isfunction(raw):
                    out[f"{name}#{attr}"] = raw  # an instance method: needs an instance
        elif callable(obj):
            out[name] = obj
    return out


def _params(fn: Any) -> list[inspect.Parameter]:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters.values() if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def targets() -> list[tuple[str, list[str]]]:
    """(target name, parameter names) for every public callable, sorted by name."""
    return sorted((name, [p.name for p in _params(fn)]) for name, fn in _public_callables().items())


def file_targets() -> list[str]:
    return [name for name, params in targets() if any(p in FILE_PARAMS for p in params[:1])]


# -- values -------------------------------------------------------------------------------

SCALARS: list[Any] = [
    None, True, False, "1", "", b"1", 1j, [], (), {}, object(), 0, -1, 1, 2, 3, 7, 255, 256,
    2**31 - 1, 2**31, -(2**31) - 1, 2**63 - 1, 2**63, -(2**63) - 1, 2**64, 2**1024, -(2**1024),
    0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-6, 0.5, 1e300, -1e300, 1.7976931348623157e308,
    math.inf, -math.inf, math.nan, np.float32("nan"), np.float32(3.4e38), np.int64(2**63 - 1),
    np.uint64(2**64 - 1), np.int8(-128), np.float16(65504), np.bool_(True), fractions.Fraction(2**1100, 3),
    (1,), (2**40, 2), (math.nan, math.nan), (1, 2, 3, 4, 5), ("a", "b"), (-1, -1), (0, 0), (9, 6),
    (2**31 - 1, 2**31 - 1), (1e300, 1e300), [[1.0, 2.0], [3.0]], {"a": 1}, slice(1), "{dir}/a/../b",
]  # fmt: skip

DTYPES = ["bool", "int8", "uint8", "int16", "uint16", "int32", "int64", "float16", "float32", "float64",
          "complex64", "object", "<U1", ">f4", ">i2"]  # fmt: skip
SHAPES: list[tuple[int, ...]] = [(), (0,), (5,), (0, 0), (1, 1), (3, 0), (H, W), (H, W, 1), (H, W, 2), (H, W, 3),
                                 (H, W, 4), (2, 2, 2, 2), (1, 4096), (4, 3), (10, 3), (3, 3), (4, 4), (2, 3, 3)]  # fmt: skip
CONTENTS = ["zeros", "ones", "random", "nan", "inf", "-inf", "max", "min", "half-nan"]
LAYOUTS = ["C", "F", "strided", "readonly"]


def make_array(dtype_i: int, shape_i: int, content_i: int, layout_i: int, seed: int = 0) -> np.ndarray:
    dt = np.dtype(DTYPES[dtype_i % len(DTYPES)])
    shape = SHAPES[shape_i % len(SHAPES)]
    content = CONTENTS[content_i % len(CONTENTS)]
    layout = LAYOUTS[layout_i % len(LAYOUTS)]
    rng = np.random.default_rng(seed)
    base = rng.random(shape) * 255
    if content == "zeros":
        base = np.zeros(shape)
    elif content == "ones":
        base = np.ones(shape)
    elif content in ("nan", "inf", "-inf"):
        base = np.full(shape, float(content))
    elif content == "half-nan":
        base = np.where(rng.random(shape) < 0.5, np.nan, base)
    if dt.kind in "iu":
        info = np.iinfo(dt)
        base = np.nan_to_num(base, nan=0, posinf=info.max, neginf=info.min)
        if content in ("max", "min"):
            base = np.full(shape, info.max if content == "max" else info.min)
        arr = np.clip(base, info.min, info.max).astype(dt)
    elif dt.kind == "f":
        if content in ("max", "min"):
            base = np.full(shape, np.finfo(dt).max if content == "max" else np.finfo(dt).min)
        with np.errstate(over="ignore"):
            arr = base.astype(dt)
    elif dt.kind == "b":
        arr = np.nan_to_num(base) > 100
    elif dt.kind == "O":
        arr = np.empty(shape, dtype=object)
        arr[...] = None if content == "zeros" else 1.5
    elif dt.kind == "U":
        arr = np.full(shape, "a")
    else:
        arr = base.astype(dt)
    if layout == "F":
        arr = np.asfortranarray(arr)
    elif layout == "strided" and arr.ndim >= 1:
        arr = np.repeat(arr, 2, axis=-1)[..., ::2]
    elif layout == "readonly":
        arr.setflags(write=False)
    return arr


def good_value(param: inspect.Parameter, target: str) -> Any:
    """A plausible value for a parameter with no default, by its name."""
    n = param.name.lower()
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (H, W), dtype=np.uint8)
    if n in ("left", "right", "image", "img", "gray", "guide", "reference", "frame", "left_image", "right_image"):
        return img.copy()
    if "disp" in n:
        return np.full((H, W), 4.0, np.float32)
    if "depth" in n:
        return np.full((H, W), 2.0, np.float32)
    if n in ("labels", "obstacle_pixels", "mask"):
        return np.zeros((H, W), np.uint8)
    if n in ("lidar", "camera", "data", "grid"):
        return np.zeros((H, W), np.int8)
    if n in ("points", "xyz"):
        return rng.random((10, 3)).astype(np.float32)
    if n == "q":
        return np.eye(4)
    if n in ("shape", "size", "image_size"):
        return (H, W)
    if n in ("pattern",):
        return (9, 6)
    if n in ("origin",):
        return (0.0, 0.0)
    if n == "rig":
        return stereors.StereoRig(focal_px=40.0, baseline=0.1, cx=W / 2, cy=H / 2, width=W, height=H)
    if n in ("pose",):
        return (0.0, 0.0, 0.0)
    if n in FILE_PARAMS or n.endswith("path"):
        return "fuzz_output.bin"  # relative: the worker runs in its own temporary folder
    if n in ("name", "frame_id", "kind", "method", "mode", "matcher"):
        return "x"
    return 1.0 if any(k in n for k in ("focal", "baseline", "resolution", "scale", "height", "range")) else 1


# -- CLI ----------------------------------------------------------------------------------

CLI_VALUES = ["", "0", "-1", "1", "3", "16", "1e309", "nan", "inf", "-inf", "2147483648", "99999999999999999999",
              "5e-324", "abc", "/dev/zero", "{dir}/nonexistent/x", "{dir}", "{fifo}", "{garbage}", "{dir}/out", "{dir}/a/..",
              "synthetic:1", "synthetic:0", "synthetic:99999999999", "a,b", "1,2,3", "0.05", "{dir}/afile/rig.yaml",
              "--help", "-", "\x7f", "9,6"]  # fmt: skip


def cli_commands() -> dict[str, list[tuple[str, bool]]]:
    """Subcommand -> its options as (flag or positional marker, takes a value)."""
    import argparse

    from stereors.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = {}
    for name, p in sorted(sub.choices.items()):
        if name == "demo":  # every demo option is valid on its own and runs the whole demo
            continue
        opts: list[tuple[str, bool]] = []
        for a in p._actions:
            # --synthetic alone is a valid full run of a built-in scene: long, not a hang
            if isinstance(a, argparse._HelpAction) or "--synthetic" in a.option_strings:
                continue
            if a.option_strings:
                opts.append((a.option_strings[-1], a.nargs != 0))
            else:
                opts.append(("", True))
        out[name] = opts
    return out


def as_path(value: Any, folder: Path) -> Any:
    if isinstance(value, str):
        return value.format(dir=folder, fifo=folder / "fifo", garbage=folder / "garbage.bin")
    return value
