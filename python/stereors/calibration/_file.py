"""The calibration file: OpenCV FileStorage (YAML, JSON or XML by extension).

The matrix keys are those of OpenCV's stereo_calib sample (M1, D1, M2, D2, R, T, E, F, R1,
R2, P1, P2, Q), so a C++ or Python program reads the file with ``cv2.FileStorage``. Doubles
are written with 17 significant digits and float32 corners with 9, which makes a save/load
round trip exact. The file is built in memory and written atomically (temporary file +
rename). Truncation is caught by the view counts written first and an end marker written
last. Only files written here are read back (they carry ``format: stereors-calibration``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from .._io import read_regular, regular_file, write_bytes_atomic
from ..errors import StereoError
from ._views import CalibrationView, RejectedView, RejectionReason

if TYPE_CHECKING:
    from ._result import StereoCalibration

FORMAT_NAME = "stereors-calibration"
FORMAT_VERSION = 1
_END_KEY = "end_of_calibration"
_SUFFIXES = {".yaml": ".yaml", ".yml": ".yml", ".json": ".json", ".xml": ".xml"}
# Our field name -> the stereo_calib sample's key.
_MATRIX_KEYS = {
    "K1": "M1",
    "D1": "D1",
    "K2": "M2",
    "D2": "D2",
    "R": "R",
    "T": "T",
    "E": "E",
    "F": "F",
    "R1": "R1",
    "R2": "R2",
    "P1": "P1",
    "P2": "P2",
    "Q": "Q",
}


# OpenCV's YAML writer leaves these unquoted and its reader then takes them for a bool or
# null; a leading backslash (doubled when a name already starts with one) keeps every name a
# string, and reading removes it again.
_YAML_WORDS = ("true", "false", "null")


def _escape(text: str) -> str:
    return "\\" + text if text in _YAML_WORDS or text.startswith("\\") else text


def _unescape(text: str) -> str:
    return text[1:] if text.startswith("\\") else text


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise ValueError(f"path must end in .yaml, .yml, .json or .xml, got {str(path)!r}")
    return _SUFFIXES[suffix]


def write_calibration(calib: StereoCalibration, path: str | os.PathLike[str]) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    target = Path(path)
    fs = cv2.FileStorage(_suffix(target), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
    fs.write("format", FORMAT_NAME)
    fs.write("format_version", FORMAT_VERSION)
    fs.write("image_width", calib.image_size[0])
    fs.write("image_height", calib.image_size[1])
    fs.write("board_width", calib.pattern[0])
    fs.write("board_height", calib.pattern[1])
    fs.write("square_size", calib.square_size)
    fs.write("alpha", calib.alpha)
    fs.write("rms", calib.rms)
    fs.write("rms_left", calib.rms_left)
    fs.write("rms_right", calib.rms_right)
    fs.write("view_count", len(calib.views))
    fs.write("rejected_count", len(calib.rejected))
    for field, key in _MATRIX_KEYS.items():
        fs.write(key, np.asarray(getattr(calib, field), dtype=np.float64))
    fs.write("validPixROI1", np.array(calib.roi_left, dtype=np.int32).reshape(1, 4))
    fs.write("validPixROI2", np.array(calib.roi_right, dtype=np.int32).reshape(1, 4))
    fs.startWriteStruct("views", cv2.FileNode_SEQ)
    for v in calib.views:
        fs.startWriteStruct("", cv2.FileNode_MAP)
        fs.write("index", v.index)
        fs.write("left", _escape(v.left_name))
        fs.write("right", _escape(v.right_name))
        fs.write("rms_left", v.rms_left)
        fs.write("rms_right", v.rms_right)
        fs.write("left_corners", np.asarray(v.left_corners, dtype=np.float32))
        fs.write("right_corners", np.asarray(v.right_corners, dtype=np.float32))
        fs.endWriteStruct()
    fs.endWriteStruct()
    fs.startWriteStruct("rejected", cv2.FileNode_SEQ)
    for r in calib.rejected:
        fs.startWriteStruct("", cv2.FileNode_MAP)
        fs.write("index", r.index)
        fs.write("left", _escape(r.left_name))
        fs.write("right", _escape(r.right_name))
        fs.write("reason", r.reason.name)
        fs.write("detail", _escape(r.detail))
        fs.endWriteStruct()
    fs.endWriteStruct()
    fs.write(_END_KEY, 1)
    return write_bytes_atomic(target, fs.releaseAndGetString().encode("utf-8"))


class _Reader:
    """Typed access to FileStorage nodes; every failure names the file and the key."""

    def __init__(self, fs: cv2.FileStorage, where: str) -> None:
        self.fs = fs
        self.where = where

    def fail(self, message: str) -> StereoError:
        return StereoError(f"{self.where}: {message}")

    def node(self, key: str, parent: Any = None) -> Any:
        n = (parent if parent is not None else self.fs.root()).getNode(key)
        if n.empty() or n.isNone():
            raise self.fail(f"missing key {key!r} (not a complete stereors calibration file?)")
        return n

    def matrix(self, key: str, parent: Any = None, dtype: type = np.float64) -> np.ndarray:
        n = self.node(key, parent)
        try:
            m = n.mat() if n.isMap() else None
        except cv2.error as exc:  # rows x cols disagreeing with the data, a bad dt
            raise self.fail(f"key {key!r} is not a valid OpenCV matrix ({getattr(exc, 'err', exc)})") from None
        if m is None:
            raise self.fail(f"key {key!r} must be a matrix")
        m = np.asarray(m)
        if m.ndim == 1:
            m = m.reshape(-1, 1)
        if not np.all(np.isfinite(m)):
            raise self.fail(f"key {key!r} holds non-finite values")
        return m.astype(dtype, copy=False)

    def number(self, key: str, parent: Any = None) -> float:
        n = self.node(key, parent)
        if not (n.isReal() or n.isInt()):
            raise self.fail(f"key {key!r} must be a number")
        return float(n.real())

    def int(self, key: str, parent: Any = None) -> int:
        n = self.node(key, parent)
        if not n.isInt():
            raise self.fail(f"key {key!r} must be an integer")
        return int(n.real())

    def string(self, key: str, parent: Any = None) -> str:
        n = self.node(key, parent)
        if not n.isString():
            raise self.fail(f"key {key!r} must be a string")
        return _unescape(str(n.string()))

    def seq(self, key: str) -> list[Any]:
        n = self.fs.getNode(key)
        if n.empty() or n.isNone():
            return []  # XML writes an empty sequence as nothing; the counts catch a lost one
        if not n.isSeq():
            raise self.fail(f"key {key!r} must be a sequence")
        return [n.at(i) for i in range(n.size())]


def read_calibration(path: str | os.PathLike[str], build: type[StereoCalibration]) -> StereoCalibration:
    """The calibration in ``path``, made by ``build(**fields)`` (the StereoCalibration class,
    passed in so that this codec does not import the class that uses it)."""

    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    source = regular_file(path, "calibration file")
    try:
        text = read_regular(source, "calibration file").decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StereoError(f"{source}: not a text calibration file ({exc.reason} at byte {exc.start})") from exc
    where = str(source)
    if not text.strip():
        raise StereoError(f"{where}: the file is empty")
    try:
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except (cv2.error, SystemError) as exc:
        cause = exc.__cause__ if isinstance(exc, SystemError) and exc.__cause__ is not None else exc
        msg = getattr(cause, "err", None) or str(cause).strip().splitlines()[-1]
        raise StereoError(f"{where}: not a valid OpenCV FileStorage file (truncated or corrupted?): {msg}") from exc
    if not fs.isOpened():
        raise StereoError(f"{where}: OpenCV could not open the file as FileStorage YAML, JSON or XML")
    rd = _Reader(fs, where)
    try:
        return _read_fields(fs, rd, build)
    except cv2.error as exc:
        if isinstance(exc, StereoError):
            raise
        raise StereoError(f"{where}: not a stereors calibration file ({getattr(exc, 'err', exc)})") from None
    finally:
        fs.release()


def _read_fields(fs: cv2.FileStorage, rd: _Reader, build: type[StereoCalibration]) -> StereoCalibration:
    fmt = fs.getNode("format")
    if fmt.empty() or not fmt.isString() or fmt.string() != FORMAT_NAME:
        raise rd.fail(
            f"not a stereors calibration file (no 'format: {FORMAT_NAME}' key); "
            "write one with StereoCalibration.save or `stereors calibrate`"
        )
    version = rd.int("format_version")
    if version != FORMAT_VERSION:
        raise rd.fail(f"format_version {version} is not supported (this stereors reads {FORMAT_VERSION})")
    if fs.getNode(_END_KEY).empty():
        raise rd.fail(f"the file is truncated: the end marker {_END_KEY!r} is missing")
    matrices = {field: rd.matrix(key) for field, key in _MATRIX_KEYS.items()}
    for d in ("D1", "D2"):
        matrices[d] = matrices[d].reshape(1, -1)
    views = [
        CalibrationView(
            index=rd.int("index", node),
            left_name=rd.string("left", node),
            right_name=rd.string("right", node),
            left_corners=rd.matrix("left_corners", node, np.float32),
            right_corners=rd.matrix("right_corners", node, np.float32),
            rms_left=rd.number("rms_left", node),
            rms_right=rd.number("rms_right", node),
        )
        for node in rd.seq("views")
    ]
    rejected = []
    for node in rd.seq("rejected"):
        reason = rd.string("reason", node)
        if reason not in RejectionReason.__members__:
            raise rd.fail(f"unknown rejection reason {reason!r}")
        rejected.append(
            RejectedView(
                rd.int("index", node),
                rd.string("left", node),
                rd.string("right", node),
                RejectionReason[reason],
                rd.string("detail", node),
            )
        )
    for key, got in (("view_count", len(views)), ("rejected_count", len(rejected))):
        if rd.int(key) != got:
            raise rd.fail(f"{key} says {rd.int(key)} but the file holds {got} (truncated?)")
    rois = []
    for key in ("validPixROI1", "validPixROI2"):
        roi = rd.matrix(key).ravel()
        if roi.size != 4 or not np.array_equal(roi, np.round(roi)):
            raise rd.fail(f"key {key!r} must hold 4 integers (x, y, width, height)")
        rois.append(tuple(int(v) for v in roi))
    try:
        return build(
            image_size=(rd.int("image_width"), rd.int("image_height")),
            pattern=(rd.int("board_width"), rd.int("board_height")),
            square_size=rd.number("square_size"),
            roi_left=rois[0],  # type: ignore[arg-type]
            roi_right=rois[1],  # type: ignore[arg-type]
            rms_left=rd.number("rms_left"),
            rms_right=rd.number("rms_right"),
            rms=rd.number("rms"),
            alpha=rd.number("alpha"),
            views=tuple(views),
            rejected=tuple(rejected),
            **matrices,
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, StereoError):
            raise
        raise rd.fail(f"inconsistent calibration: {exc}") from exc
