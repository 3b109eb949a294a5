"""No input reaches a Rust panic: every function and method of stereors._core, called with
degenerate arguments (empty and 1x1 arrays, wrong shapes and dtypes, NaN and infinite
floats, zero and negative integers), returns or raises an ordinary exception, never pyo3's
PanicException (a BaseException that ``except Exception`` does not catch). Extreme numbers
(2**31 - 1, 2**63 - 1, -2**31, 1e308, 5e-324, NaN) run in a subprocess with a capped address
space, where an abort, a crash or a hang fails the test instead of the test run.

The functions are enumerated from ``dir(_core)``: a new one without a valid call below
fails the test until one is written."""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from stereors import _core

# What a refusal may be. OverflowError is pyo3's conversion of a negative Python int to an
# unsigned Rust integer (it raises before the kernel runs).
ALLOWED = (TypeError, ValueError, MemoryError, OverflowError)

_U8 = np.arange(20 * 24, dtype=np.uint8).reshape(20, 24) * 7
_F32 = np.linspace(1, 9, 20 * 24, dtype=np.float32).reshape(20, 24)
_ROT = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
_Q = [[1.0, 0, 0, -12], [0, 1.0, 0, -10], [0, 0, 0, 100.0], [0, 0, 10.0, 0]]
_POINTS = np.array([[0.0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1.01], [2, 1, 1]])
_PRIMS = np.zeros((0, 24))  # no primitives: every ray misses
_BM = dict(num_disparities=16, block_size=5, min_disparity=0, prefilter_type=1, prefilter_size=9, prefilter_cap=31,
           texture_threshold=10, uniqueness_ratio=15, speckle_window_size=0, speckle_range=0, disp12_max_diff=-1,
           roi1=(0, 0, 0, 0), roi2=(0, 0, 0, 0))  # fmt: skip
_SGBM = dict(min_disparity=0, num_disparities=16, block_size=3, p1=8, p2=32, disp12_max_diff=1, pre_filter_cap=31,
             uniqueness_ratio=10, speckle_window_size=0, speckle_range=0, mode=0)  # fmt: skip
# The parameter structs, fuzzed through their fields.
_STRUCTS = {"BmParams": _BM, "SgbmParams": _SGBM}


def _valid_calls() -> dict[str, tuple[Callable[..., Any], list[Any]]]:
    """name -> (callable, arguments of a call that succeeds)."""
    bm = _core.StereoBmMatcher()
    ws = _core.SgbmWorkspace()
    rgb = np.repeat(_U8[:, :, None], 3, axis=2)
    costs = _core.dense_costs(_U8, _U8, 16, 0)
    aggregated = _core.dense_aggregate(costs, _U8, 4, 10, 120, 16.0)
    best = _core.dense_winners(aggregated, 0)[0]
    return {
        "sad_disparity": (_core.sad_disparity, [_U8, _U8, 16, 5, 0, True]),
        "disparity_to_depth": (_core.disparity_to_depth, [_F32, 100.0, 0.1, 1.0, 0.0, 0.0]),
        "reproject_image_to_3d": (_core.reproject_image_to_3d, [_F32, _Q, True]),
        "sobel_edges": (_core.sobel_edges, [_U8, None]),
        "edge_depth": (_core.edge_depth, [_F32, _U8, 5.0]),
        "grid_reduce": (_core.grid_reduce, [_F32, 4, 4, "mean"]),
        "fuse_occupancy": (
            _core.fuse_occupancy,
            [(_U8 % 101).astype(np.int8), (_U8 % 101).astype(np.int8), 0.65, 0.25],
        ),
        "render_view": (
            _core.render_view,
            [_PRIMS, _ROT, [0.0, 0.0, 0.0], 20.0, 20.0, 8.0, 6.0, 16, 12, 1, [0.0, 0.0, -1.0], 0.2, 0.5],
        ),
        "cast_rays": (_core.cast_rays, [_PRIMS, np.zeros((3, 3)), np.tile([0.0, 0.0, 1.0], (3, 1))]),
        "wls_filter": (_core.wls_filter, [_F32, _U8, 8000.0, 1.5, 3, 0.25]),
        "fit_plane_ransac": (_core.fit_plane_ransac, [_POINTS, 20, 0.05, 1, 0.0]),
        "fit_plane_lsq": (_core.fit_plane_lsq, [_POINTS]),
        "classify_disparity": (_core.classify_disparity, [_F32, [0.0, 0.0, 1.0], 1.0, 0.05, 0.5]),
        "integrate_scans": (
            _core.integrate_scans,
            [
                np.zeros((8, 8), np.float32),
                (0.0, 0.0),
                0.5,
                np.array([0.0, 0.5]),
                np.ones((1, 2)),
                np.zeros((1, 3)),
                3.0,
                0.85,
                -0.4,
                -2.0,
                3.5,
            ],  # fmt: skip
        ),
        "integrate_observation": (
            _core.integrate_observation,
            [np.zeros((8, 8), np.float32), np.zeros((8, 8), np.int8), 0.85, -0.4, -2.0, 3.5],
        ),
        "log_odds_to_occupancy": (_core.log_odds_to_occupancy, [np.zeros((8, 8), np.float32)]),
        "stereo_grid": (
            _core.stereo_grid,
            [
                _F32,
                np.ones((20, 24), np.uint8),
                (100.0, 0.1, 12.0, 10.0),
                _ROT,
                [0.0, 0.0, 0.0],
                (-1.0, 1.0),
                5.0,
                (0.0, 0.0),
                0.1,
                (10, 10),
                1,
                True,
            ],  # fmt: skip
        ),
        "grid_kth_smallest": (_core.grid_kth_smallest, [_F32, 4, 4, 2]),
        "left_right_check": (_core.left_right_check, [_F32, _F32, 1.0]),
        "shiftable_disparity": (
            _core.shiftable_disparity,
            [_U8, _U8, np.array([10, 0]), np.array([12, 23]), np.array([0, 1]), np.array([6, 4]), 5],
        ),
        "drop_speckles": (_core.drop_speckles, [_F32, 10, 16]),
        "depth_tail_pixels": (
            _core.depth_tail_pixels,
            [
                _U8,
                _F32,
                (100.0, 0.1, 12.0, 10.0),
                [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]],
                [0.0, 0.0],
                0.05,
                0.5,
                2.0,
                0.15,
                20.0,
            ],
        ),
        "underside_runs": (
            _core.underside_runs,
            [_U8, _F32, (100.0, 0.1, 12.0, 10.0), _ROT, [0.0, 0.0, 0.3], [0.0, 0.0], (0.33, 0.05, 2.0), 3.0, 1.0, 1.5],
        ),
        "uniform_bands": (
            _core.uniform_bands,
            [
                _U8,
                _F32,
                _U8,
                (100.0, 0.1, 12.0, 10.0),
                [0.0, -1.0, 0.0],
                0.4,
                0.43,
                0,
                5,
                8.0,
                4,
                6,
                1.0,
                8.0,
                12,
                0.08,
                0.2,
                3,
            ],
        ),
        "StereoBmMatcher": (lambda *a: bm.compute(*a), [_U8, _U8, _core.BmParams(**_BM), True, True]),
        "filter_speckles": (lambda a, *r: _core.filter_speckles(a.copy(), *r), [_U8.astype(np.int16), 0, 10, 16]),
        "validate_disparity": (
            lambda d, *r: _core.validate_disparity(d.copy(), *r),
            [_U8.astype(np.int16), _U8.astype(np.int32), 0, 16, 1],
        ),
        "valid_disparity_roi": (_core.valid_disparity_roi, [(0, 0, 24, 20), (0, 0, 24, 20), 0, 16, 5]),
        "stereo_sgbm": (_core.stereo_sgbm, [rgb, rgb, _core.SgbmParams(**_SGBM), ws]),
        "refine_disparity": (_core.refine_disparity, [_U8, _U8, _F32, 2, 2, 3, 0.5, 2.0]),
        "dense_disparity": (
            _core.dense_disparity,
            [_U8, _U8, 16, 0, 4, 10, 120, 16.0, 1, True, 0.0, _core.DenseWorkspace(), True],
        ),
        "dense_census": (_core.dense_census, [_U8]),
        "dense_costs": (_core.dense_costs, [_U8, _U8, 16, 0]),
        "dense_aggregate": (_core.dense_aggregate, [costs, _U8, 4, 10, 120, 16.0]),
        "dense_winners": (_core.dense_winners, [aggregated, 0]),
        "dense_lr_states": (_core.dense_lr_states, [best, best, 16, 0, 1]),
        "dense_fill": (_core.dense_fill, [_F32, np.zeros((20, 24), np.uint8), 0]),
        "dense_halve": (_core.dense_halve, [_U8]),
        "dense_upsample": (
            _core.dense_upsample,
            [_F32[::2, ::2], _F32[::2, ::2] / 9, np.zeros((10, 12), bool), _U8[::2, ::2], _U8, 16, 0],
        ),
    }


# Names of dir(_core) that are not calls to fuzz: the exception, the workspace (it has no
# arguments) and the parameter structs (covered through the calls that take them).
_NOT_CALLS = {"StereoError", "SgbmWorkspace", "DenseWorkspace", "SgbmParams", "BmParams"}


def _array_variants(a: np.ndarray) -> Iterator[np.ndarray]:
    shapes = [(0,) * a.ndim, (0, 3) + a.shape[2:], (1,) * a.ndim, (5, 2) + a.shape[2:], (2, 2, 2, 2), (5,)]
    for s in shapes:
        yield np.zeros(s, a.dtype)
    yield a.astype(np.float64) if a.dtype != np.float64 else a.astype(np.float32)  # wrong dtype
    yield a[:, ::-1] if a.ndim >= 2 else a[::-1]  # negative strides
    if a.dtype.kind == "f":
        for v in (math.nan, math.inf, -math.inf):
            b = a.copy()
            b.flat[: max(1, b.size // 2)] = v
            yield b
    if a.dtype.kind in "iu":
        yield np.full_like(a, np.iinfo(a.dtype).max)
        yield np.full_like(a, np.iinfo(a.dtype).min)


def _variants(v: Any) -> Iterator[Any]:
    if isinstance(v, np.ndarray):
        yield from _array_variants(v)
    elif isinstance(v, bool) or v is None:
        yield "not a bool"
    elif isinstance(v, int):
        yield from (0, 1, -1)
    elif isinstance(v, float):
        yield from (0.0, -1.0, math.nan, math.inf, -math.inf, 1e300)
    elif isinstance(v, str):
        yield from ("", "nonsense")
    elif isinstance(v, (tuple, list)):
        yield type(v)()  # empty
        yield type(v)(v[: len(v) - 1])  # one short
        for i, x in enumerate(v):  # each element degenerate in turn
            for y in _variants(x):
                yield type(v)(v[:i]) + type(v)([y]) + type(v)(v[i + 1 :])  # type: ignore[operator]


def _call(f: Callable[..., Any], args: list[Any]) -> None:
    try:
        f(*args)
    except ALLOWED:
        pass
    except BaseException as e:  # noqa: BLE001 - PanicException derives from BaseException only
        raise AssertionError(f"{type(e).__module__}.{type(e).__name__}: {e}") from None


def _names() -> list[str]:
    return sorted(n for n in dir(_core) if not n.startswith("_") and n not in _NOT_CALLS)


def test_every_core_function_has_a_valid_call():
    calls = _valid_calls()
    assert set(_names()) == set(calls), "write a valid call in _valid_calls for the new function"
    for name, (f, args) in calls.items():
        f(*args)  # the template itself is accepted: the variants below start from a real call


@pytest.mark.parametrize("name", _names())
def test_degenerate_arguments_raise_ordinary_errors(name):
    f, args = _valid_calls()[name]
    for i, v in enumerate(args):
        struct = next((k for k in _STRUCTS if isinstance(v, getattr(_core, k))), None)
        if struct is not None:
            fields = _STRUCTS[struct]
            for key, x in fields.items():
                for y in _variants(x):
                    p = _construct(struct, {**fields, key: y})
                    if p is not None:
                        _call(f, args[:i] + [p] + args[i + 1 :])
            continue
        for y in _variants(v):
            _call(f, args[:i] + [y] + args[i + 1 :])
    # left and right images degenerate together (same shape, so the kernel's own checks run)
    if len(args) > 1 and isinstance(args[0], np.ndarray) and isinstance(args[1], np.ndarray):
        for y in _array_variants(args[0]):
            _call(f, [y, y.copy()] + args[2:])


def _construct(struct: str, fields: dict[str, Any]) -> Any:
    """The struct, or None when it refuses a field's type or range (an ordinary error too)."""
    try:
        return getattr(_core, struct)(**fields)
    except ALLOWED:
        return None
    except BaseException as e:  # noqa: BLE001 - any failure is what this reports
        raise AssertionError(f"{struct}: {type(e).__module__}.{type(e).__name__}: {e}") from None


def test_the_rust_stereo_bm_checks_name_the_parameter():
    # The Python layer raises cv2's messages first; the kernel's own checks are reached here.
    left = _U8.copy()
    for key, value, name in [("num_disparities", 24, "numDisparities"), ("block_size", 4, "blockSize"),
                             ("prefilter_cap", 0, "preFilterCap"), ("prefilter_size", 4, "preFilterSize"),
                             ("prefilter_type", 2, "preFilterType"), ("texture_threshold", -1, "textureThreshold"),
                             ("uniqueness_ratio", -1, "uniquenessRatio")]:  # fmt: skip
        with pytest.raises(_core.StereoError, match=name):
            _core.StereoBmMatcher().compute(left, left, _core.BmParams(**{**_BM, key: value}), True, False)


def test_an_unaffordable_cost_volume_names_its_size_not_a_parameter():
    a = np.zeros((8, 300_000, 1), np.uint8)
    p = _core.SgbmParams(**{**_SGBM, "num_disparities": 1024, "mode": 3})
    with pytest.raises(_core.StereoError, match=r"MiB \(\d+ bytes\)") as err:
        _core.stereo_sgbm(a, a, p)
    assert "numDisparities" not in str(err.value)


# Numbers at the ends of what C, Rust and IEEE types hold: they reach size arithmetic and
# allocations that 0 and 1 do not.
_EXTREME_INTS = (2**31 - 1, 2**63 - 1, -(2**31), 2**64)
_EXTREME_FLOATS = (1e308, -1e308, 5e-324, math.nan, 2.0**31)


def _extreme_variants(v: Any) -> Iterator[Any]:
    if isinstance(v, bool) or v is None or isinstance(v, (np.ndarray, str)):
        return
    if isinstance(v, int):
        yield from _EXTREME_INTS
    elif isinstance(v, float):
        yield from _EXTREME_FLOATS
    elif isinstance(v, (tuple, list)):
        for i, x in enumerate(v):
            for y in _extreme_variants(x):
                yield type(v)(v[:i]) + type(v)([y]) + type(v)(v[i + 1 :])  # type: ignore[operator]


def run_extremes() -> None:
    """Every function with each number argument (and struct field) extreme in turn; prints
    each case before running it, so the parent can name the one that crashed."""
    with open("/proc/self/status") as f:
        vm = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmSize"))
    cap = vm + (3 << 30)  # 3 GiB above what the interpreter has mapped
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    for name, (f, args) in _valid_calls().items():
        for i, v in enumerate(args):
            struct = next((k for k in _STRUCTS if isinstance(v, getattr(_core, k))), None)
            if struct is not None:
                fields = _STRUCTS[struct]
                for key, x in fields.items():
                    for y in _extreme_variants(x):
                        print(f"{name} {struct}.{key}={y!r}", flush=True)
                        p = _construct(struct, {**fields, key: y})
                        if p is not None:
                            _call(f, args[:i] + [p] + args[i + 1 :])
                continue
            for y in _extreme_variants(v):
                print(f"{name} argument {i}={y!r}", flush=True)
                _call(f, args[:i] + [y] + args[i + 1 :])
    print("done", flush=True)


def test_extreme_numbers_neither_crash_nor_hang():
    code = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_core_degenerate as t; t.run_extremes()"
    try:
        r = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=240, env=dict(os.environ)
        )
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        raise AssertionError(f"hung at: {out.strip().splitlines()[-1:]}") from None
    last = r.stdout.strip().splitlines()[-1:]
    assert r.returncode == 0 and last == ["done"], f"exit {r.returncode} at {last}: {r.stderr[-2000:]}"
