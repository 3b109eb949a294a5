"""cv::Algorithm's FileStorage methods for the cv2-shaped matchers: ``write``/``read`` on an
open ``cv2.FileStorage``, ``save`` (atomic) and ``load``, writing exactly what cv2 writes
(``format: 3``, the algorithm's name, then its fields in cv2's order).

A class using :class:`CvFileStorage` sets ``_CV_NAME`` (e.g. ``"StereoMatcher.SGBM"``) and
``_CV_FIELDS``, a tuple of (FileStorage key, attribute name) pairs.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import cv2

from .._io import write_bytes_atomic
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
            values[attr] = int(node.real()) if node.isInt() or node.isReal() else 0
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
        path = os.fspath(filename)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"filename {path!r} does not exist")
        fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
        try:
            node = fs.getNode(objname) if objname else fs.getFirstTopLevelNode()
            obj = cls()
            obj.read(node)
        finally:
            fs.release()
        return obj
