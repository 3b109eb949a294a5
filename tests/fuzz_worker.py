"""Runs a batch of fuzz cases (a JSON file named on the command line) in this process and
reports on stdout, one line each: ``S i`` before case i starts and ``R i <json>`` after it
ends, so the parent knows which case was running when the process crashed or hung."""

from __future__ import annotations

import contextlib
import inspect
import io
import json
import os
import re
import resource
import sys
import tempfile
import time
import traceback
import types
import warnings
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzz_targets as ft
import stereors

ALLOWED = (TypeError, ValueError, MemoryError)


def _call_args(fn: Any, target: str, fuzz_i: int | None, value: Any) -> tuple[list[Any], dict[str, Any]]:
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    for i, p in enumerate(ft._params(fn)):
        if i == fuzz_i:
            v = value
        elif p.default is not inspect.Parameter.empty:
            continue
        else:
            v = ft.good_value(p, target)
        if p.kind == p.POSITIONAL_ONLY:
            args.append(v)
        else:
            kwargs[p.name] = v
    return args, kwargs


_INSTANCES: dict[str, Any] = {}


def _instance(cls_name: str) -> Any:
    if cls_name not in _INSTANCES:
        cls = getattr(stereors, cls_name)
        try:
            args, kwargs = _call_args(cls, cls_name, None, None)
            _INSTANCES[cls_name] = cls(*args, **kwargs)
        except Exception:  # noqa: BLE001 - a class the plain values cannot build: its methods are not called
            _INSTANCES[cls_name] = None
    return _INSTANCES[cls_name]


def _callable(target: str) -> Any:
    if "#" in target:
        cls_name, method = target.split("#")
        obj = _instance(cls_name)
        return None if obj is None else getattr(obj, method)
    return ft._public_callables()[target]


# -- files ------------------------------------------------------------------------------


def _base_files(folder: Path) -> list[Path]:
    from types import SimpleNamespace

    from stereors.calibration._file import write_calibration

    rng = np.random.default_rng(0)
    files = [stereors.OccupancyGrid(rng.integers(-1, 101, (6, 5)).astype(np.int8), 0.05).save(folder / "map.yaml")]
    stereors.StereoBM_create(16, 9).save(str(folder / "bm.yml"))
    stereors.StereoSGBM_create(0, 16, 5).save(str(folder / "sgbm.xml"))
    files += [folder / "bm.yml", folder / "sgbm.xml"]
    calib = SimpleNamespace(
        image_size=(64, 48), pattern=(9, 6), square_size=0.025, alpha=0.0, rms=0.1, rms_left=0.1, rms_right=0.1,
        views=(), rejected=(), K1=np.eye(3), D1=np.zeros((1, 5)), K2=np.eye(3), D2=np.zeros((1, 5)), R=np.eye(3),
        T=np.array([[-0.1], [0], [0]]), E=np.eye(3), F=np.eye(3), R1=np.eye(3), R2=np.eye(3),
        P1=np.eye(3, 4), P2=np.eye(3, 4), Q=np.eye(4), roi_left=(0, 0, 64, 48), roi_right=(0, 0, 64, 48),
    )  # fmt: skip
    files.append(write_calibration(calib, folder / "calib.yaml"))  # type: ignore[arg-type]
    files.append(stereors.save_ply(folder / "cloud.ply", rng.random((20, 3)).astype(np.float32)))
    dat = folder / "log.dat"
    dat.write_text("".join(" ".join(["1000", "0", "5", "6"] + ["0"] * 20 + ["1500"] * 682) + "\n" for _ in range(2)))
    csv = folder / "scan.csv"
    csv.write_text("0.0,1.5\n0.1,2.0\n")
    txt = folder / "calib.txt"
    txt.write_text("cam0=[500 0 32; 0 500 24; 0 0 1]\ncam1=[500 0 32; 0 500 24; 0 0 1]\ndoffs=0\n"
                   "baseline=100\nwidth=64\nheight=48\nndisp=16\n")  # fmt: skip
    rig = folder / "rig.yaml"
    rig.write_text("focal_px: 500\nbaseline: 0.1\ncx: 32\ncy: 24\nwidth: 64\nheight: 48\n")
    return [*files, dat, csv, txt, rig]


_NUMBER = re.compile(rb"(?<![\w.])-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
_TOKENS = [b".inf", b".nan", b"1e30", b"-1", b"99999999999999999999999", b"0", b"1e-320", b"nan", b"2147483648"]


def _mutate(base: Path, mutation: int, seed: int, folder: Path) -> Any:
    """A path to a corrupted copy of ``base`` (or a path that is not a file at all)."""
    data = base.read_bytes()
    out = folder / f"m{seed}_{base.name}"
    kind = mutation % 20
    if kind == 11:
        out.mkdir(exist_ok=True)
        return out
    if kind == 12:
        return folder / "fifo"
    if kind == 13:
        return "/dev/zero"
    if kind == 14:
        return folder / "does-not-exist.yaml"
    if kind == 15:
        loop = folder / f"loop{seed}"
        with contextlib.suppress(FileExistsError):
            loop.symlink_to(loop)
        return loop
    rng = np.random.default_rng(seed)
    if kind == 1:
        data = b""
    elif kind == 2:
        data = data[: len(data) // 2]
    elif kind == 3:
        data = data[:-1]
    elif kind == 4 and data:
        b = bytearray(data)
        b[int(rng.integers(len(b)))] ^= 1 << int(rng.integers(8))
        data = bytes(b)
    elif 5 <= kind <= 9 or kind == 19:
        token = _TOKENS[(kind + seed) % len(_TOKENS)]
        hits = list(_NUMBER.finditer(data))
        if hits:
            if kind == 19:
                data = _NUMBER.sub(token, data)
            else:
                m = hits[int(rng.integers(len(hits)))]
                data = data[: m.start()] + token + data[m.end() :]
    elif kind == 10:
        data = rng.integers(0, 256, int(rng.integers(1, 400)), dtype=np.uint8).tobytes()
    elif kind == 16:
        data = b"%YAML:1.0\n---\n- 1\n- 2\n" if base.suffix in (".yml", ".yaml") else b"[1, 2]"
    elif kind == 17:
        data = re.sub(rb'image: "[^"]*"', rng.choice([b"image: /dev/zero", b"image: fifo", b"image: ../../x"]), data)
        out = folder / f"m{seed}.yaml"
    elif kind == 18:
        data = data * 50
    if base.name == "map.yaml" and kind not in (17,):
        for img in base.parent.glob("map.*.pgm"):  # keep the image beside the mutated YAML
            with contextlib.suppress(FileExistsError):
                (folder / img.name).symlink_to(img)
    out.write_bytes(data)
    return out


# -- one case -----------------------------------------------------------------------------


def _run_cli(case: list[Any], folder: Path) -> None:
    from stereors.cli import main

    _, command, picks = case
    options = ft.cli_commands()[command]
    argv = [command]
    for opt_i, val_i in picks:
        flag, takes = options[opt_i % len(options)]
        value = ft.as_path(ft.CLI_VALUES[val_i % len(ft.CLI_VALUES)], folder)
        argv += ([flag] if flag else []) + ([value] if takes or not flag else [])
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # --help / --version
            code = exc.code
    if not isinstance(code, int):
        raise AssertionError(f"exit code {code!r}")


def run_case(case: list[Any], folder: Path, bases: list[Path]) -> None:
    family = case[0]
    if family == "CLI":
        _run_cli(case, folder)
        return
    target = case[1]
    fn = _callable(target)
    if fn is None:
        raise LookupError("no instance")
    if family == "files":
        _, _, base_i, mutation, seed = case
        value = _mutate(bases[base_i % len(bases)], mutation, seed, folder)
        fuzz_i = 0
    elif family == "arrays":
        _, _, fuzz_i, d, s, c, lay = case
        value = ft.make_array(d, s, c, lay)
    else:
        _, _, fuzz_i, v = case
        value = ft.SCALARS[v % len(ft.SCALARS)]
        value = ft.as_path(value, folder) if isinstance(value, str) else value
    params = ft._params(fn)
    if params:
        fuzz_i %= len(params)
    args, kwargs = _call_args(fn, target, fuzz_i if params else None, value)
    result = fn(*args, **kwargs)
    if isinstance(result, types.GeneratorType) or (hasattr(result, "__iter__") and hasattr(result, "__next__")):
        for _ in zip(range(3), result, strict=False):  # a lazy result: take a few items
            pass


def main() -> None:
    cases = json.loads(Path(sys.argv[1]).read_text())
    limit = int(os.environ.get("FUZZ_MEMORY_LIMIT", str(6 << 30)))
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        os.mkfifo(folder / "fifo")
        (folder / "garbage.bin").write_bytes(bytes(range(256)) * 4)
        base_dir = folder / "base"
        base_dir.mkdir()
        bases = _base_files(base_dir)
        os.chdir(folder)
        out = sys.stdout
        for i, case in enumerate(cases):
            out.write(f"S {i}\n")
            out.flush()
            start = time.monotonic()
            try:
                run_case(case, folder, bases)
                outcome = {"kind": "ok"}
            except ALLOWED as exc:
                outcome = {"kind": "allowed", "type": type(exc).__name__}
            except LookupError as exc:
                if str(exc) != "'no instance'" and "no instance" not in str(exc):
                    outcome = {"kind": "bad", "type": type(exc).__name__, "msg": str(exc)[:300],
                               "where": traceback.format_exc(limit=-3)[-600:]}  # fmt: skip
                else:
                    outcome = {"kind": "skipped"}
            except BaseException as exc:  # noqa: BLE001 - the point: anything else is a finding
                outcome = {"kind": "bad", "type": type(exc).__name__, "msg": str(exc)[:300],
                           "where": traceback.format_exc(limit=-3)[-600:]}  # fmt: skip
            outcome["t"] = round(time.monotonic() - start, 3)
            out.write(f"R {i} {json.dumps(outcome)}\n")
            out.flush()


if __name__ == "__main__":
    main()
