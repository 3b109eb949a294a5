"""cv::Algorithm's FileStorage methods for the cv2-shaped matchers: ``write``/``read`` on an
open ``cv2.FileStorage``, ``save`` (atomic) and ``load``, writing exactly what cv2 writes
(``format: 3``, the algorithm's name, then its fields in cv2's order).

A class using :class:`CvFileStorage` sets ``_CV_NAME`` (e.g. ``"StereoMatcher.SGBM"``) and
``_CV_FIELDS``, a tuple of (FileStorage key, attribute name) pairs.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import cv2

from .._io import read_regular, regular_file, write_bytes_atomic
from ..errors import StereoError
from .compat import cv_error

__all__ = ["CvFileStorage"]

_T = TypeVar("_T", bound="CvFileStorage")


class CvFileStorage:
    """Mixin: cv2's write/read/save/load for a matcher whose parameters are plain int attributes."""

    _CV_NAME: ClassVar[str]
    _CV_FIELDS: ClassVar[tuple[tuple[str, str], ...]]

    def getDefaultName(self) -> str:
        return "my_object"

    def empty(self) -> bool:
        return False

    def clear(self) -> None:
        """Nothing to clear (cv2's matchers keep only scratch buffers)."""

    def write(self, fs: cv2.FileStorage, name: str | None = None) -> None:
        """Write the parameters to an open ``cv2.FileStorage`` as cv2 does (under ``name`` when given)."""
        if not isinstance(fs, cv2.FileStorage):
            raise TypeError(f"fs must be a cv2.FileStorage, got {type(fs).__name__}")
        if name is not None:
            if not isinstance(name, str):
                raise TypeError(f"name must be a str, got {type(name).__name__}")
            fs.startWriteStruct(name, cv2.FileNode_MAP)
        fs.write("format", 3)
        fs.write("name", self._CV_NAME)
        for key, attr in self._CV_FIELDS:
            fs.write(key, getattr(self, attr))
        if name is not None:
            fs.endWriteStruct()

    def read(self, fn: cv2.FileNode) -> None:
        """Read the parameters from a ``cv2.FileNode`` written by cv2 or :meth:`write`
        (a missing key reads as 0, as in cv2)."""
        if not isinstance(fn, cv2.FileNode):
            raise TypeError(f"fn must be a cv2.FileNode, got {type(fn).__name__}")
        n = fn.getNode("name") if fn.isMap() else None
        if n is None or not n.isString() or n.string() != self._CV_NAME:
            raise cv_error(-215, "n.isString() && String(n) == name_", "read")
        values: dict[str, Any] = {}
        for key, attr in self._CV_FIELDS:
            node = fn.getNode(key)
            v = node.real() if node.isInt() or node.isReal() else 0.0
            if not (math.isfinite(v) and -(2**31) <= v < 2**31):
                raise StereoError(f"{self._CV_NAME} key {key!r} must be a 32-bit integer, got {v}")
            values[attr] = int(v)
        self.__dict__.update(values)

    def save(self, filename: str | os.PathLike[str]) -> None:
        """Save to a FileStorage file (format by extension: .yml/.yaml, .xml, .json) exactly as
        cv2's ``save`` writes it, atomically (a temporary file renamed into place)."""
        path = Path(os.fspath(filename))
        fs = cv2.FileStorage(path.suffix or ".xml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
        self.write(fs, self.getDefaultName())
        write_bytes_atomic(path, fs.releaseAndGetString().encode("utf-8"))

    @classmethod
    def load(cls: type[_T], filename: str | os.PathLike[str], objname: str = "") -> _T:
        """A matcher read from a file saved by cv2 or :meth:`save` (node ``objname``, default the first)."""
        path = regular_file(filename, "matcher file")
        raw = read_regular(path, "matcher file", limit=1 << 20)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise StereoError(
                f"matcher file {str(path)!r} is not a FileStorage text file (YAML, XML or JSON)"
            ) from None
        if not text.strip():
            raise StereoError(f"matcher file {str(path)!r} is empty")
        if not isinstance(objname, str):
            raise TypeError(f"objname must be a str, got {type(objname).__name__}")
        try:
            fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
        except (cv2.error, SystemError) as exc:
            cause = exc.__cause__ if isinstance(exc, SystemError) and exc.__cause__ is not None else exc
            msg = getattr(cause, "err", None) or str(cause).strip().splitlines()[-1]
            raise StereoError(f"matcher file {str(path)!r} is not a valid FileStorage file: {msg}") from None
        try:
            if not fs.isOpened():
                raise StereoError(f"matcher file {str(path)!r} could not be opened as FileStorage YAML, XML or JSON")
            node = fs.getNode(objname) if objname else fs.getFirstTopLevelNode()
            obj = cls()
            try:
                obj.read(node)
            except StereoError as exc:
                raise StereoError(f"matcher file {str(path)!r}: {exc}") from None
        finally:
            fs.release()
        return obj
