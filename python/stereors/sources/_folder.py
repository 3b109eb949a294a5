"""Stereo pairs from two sets of image files (``left/*.png`` and ``right/*.png``)."""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..errors import StereoError
from ._frame import Frame, StereoSource

__all__ = ["FolderSource", "folder", "read_image"]

_NUMBER = re.compile(r"(\d+)")


def _natural_key(path: str) -> list[Any]:
    # left2.png before left10.png: digits compare as numbers.
    return [int(t) if t.isdigit() else t for t in _NUMBER.split(os.path.basename(path))]


def _number(path: str) -> int | None:
    found = _NUMBER.findall(Path(path).stem)
    return int(found[-1]) if found else None


def read_image(path: str | os.PathLike[str]) -> np.ndarray:
    """An image file as stored, 8-bit: gray stays (H, W), colour is BGR (H, W, 3).

    Raises ``StereoError`` naming the file when it is missing or not an image cv2 reads.
    """
    img = cv2.imread(str(path), cv2.IMREAD_ANYCOLOR)
    if img is None:
        raise StereoError(f"cannot read image {path}: missing, unreadable or not an image format")
    if img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    return img


def _glob(pattern: str, side: str) -> list[str]:
    if not isinstance(pattern, (str, os.PathLike)):
        raise TypeError(f"{side}_glob must be a str pattern, got {type(pattern).__name__}")
    p = os.fspath(pattern)
    if os.path.isdir(p):
        p = os.path.join(p, "*")
    files = [f for f in glob.glob(p) if os.path.isfile(f)]
    if not files:
        raise StereoError(f"{side}_glob {pattern!r} matches no file")
    return sorted(files, key=_natural_key)


def _pair_files(lefts: list[str], rights: list[str], match: str) -> list[tuple[str, str]]:
    if match not in ("auto", "order", "number"):
        raise ValueError(f"match must be 'auto', 'order' or 'number', got {match!r}")
    ln, rn = [_number(f) for f in lefts], [_number(f) for f in rights]
    numbered = None not in ln and None not in rn and len(set(ln)) == len(ln) and len(set(rn)) == len(rn)
    if match == "number" and not numbered:
        bad = next(f for f, n in zip(lefts + rights, ln + rn, strict=False) if n is None or (ln + rn).count(n) > 1)
        raise StereoError(
            f"match='number' needs one distinct number in every file name; {bad} has none or a repeated one"
        )
    if match == "number" or (match == "auto" and numbered):
        by_right = dict(zip(rn, rights, strict=False))
        by_left = dict(zip(ln, lefts, strict=False))
        for f, n in zip(lefts, ln, strict=False):
            if n not in by_right:
                raise StereoError(f"left file {f} has no right file numbered {n}")
        for f, n in zip(rights, rn, strict=False):
            if n not in by_left:
                raise StereoError(f"right file {f} has no left file numbered {n}")
        return [(f, by_right[n]) for f, n in zip(lefts, ln, strict=False)]
    if len(lefts) != len(rights):
        extra = lefts[len(rights)] if len(lefts) > len(rights) else rights[len(lefts)]
        side = "left" if len(lefts) > len(rights) else "right"
        raise StereoError(
            f"{len(lefts)} left files but {len(rights)} right files; first unmatched {side} file: {extra}"
        )
    return list(zip(lefts, rights, strict=False))


class FolderSource(StereoSource):
    """See :func:`folder`."""

    def __init__(
        self, left_glob: str, right_glob: str, *, match: str = "auto", fps: float = 10.0, poses: Any = None
    ) -> None:
        super().__init__()
        self.left_glob, self.right_glob, self.match = os.fspath(left_glob), os.fspath(right_glob), match
        if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not fps > 0:
            raise ValueError(f"fps must be a number of frames per second > 0, got {fps!r}")
        self.fps = float(fps)
        self.pairs = _pair_files(_glob(left_glob, "left"), _glob(right_glob, "right"), match)
        self.poses = _poses(poses, len(self.pairs))

    @property
    def name(self) -> str:
        # The recording's folder: the parent of a left/ (image_2/, cam0/ ...) folder, else the images' own.
        parent = Path(self.pairs[0][0]).resolve().parent
        if parent.name.lower() in ("left", "image_2", "cam0", "image_0", "l"):
            parent = parent.parent
        return parent.name or "folder"

    def __len__(self) -> int:
        return len(self.pairs)

    def describe(self) -> dict[str, Any]:
        return {"kind": "folder", "left": self.left_glob, "right": self.right_glob, "frames": len(self)}

    def _read(self, start: int, stop: int | None, wanted: Any) -> Iterator[tuple[int, Frame | None]]:
        end = len(self.pairs) if stop is None else min(stop, len(self.pairs))
        for i in range(start, end):
            if wanted is not None and i not in wanted:
                continue
            lf, rf = self.pairs[i]
            pose = None if self.poses is None else self.poses[i]
            yield i, Frame(i, i / self.fps, read_image(lf), read_image(rf), pose)


def _poses(poses: Any, n: int) -> list[tuple[float, float, float]] | None:
    if poses is None:
        return None
    if isinstance(poses, (str, os.PathLike)):
        try:
            arr = np.loadtxt(poses, delimiter=",", ndmin=2, comments="#")
        except (OSError, ValueError) as exc:
            raise StereoError(f"cannot read poses file {poses}: {exc}") from None
    else:
        arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
        raise StereoError(
            f"poses must hold one finite x,y,yaw row (metres, radians) per pair ({n}), got shape {arr.shape}"
        )
    return [(float(x), float(y), float(t)) for x, y, t in arr]


def folder(
    left_glob: str, right_glob: str, *, match: str = "auto", fps: float = 10.0, poses: Any = None
) -> FolderSource:
    """Stereo pairs from image files.

    Parameters
    ----------
    left_glob, right_glob : str
        Glob patterns (or folders) of the left and right images.
    match : {"auto", "order", "number"}
        Pair the files by their natural sorted order, or by the last number in each name
        (``left_0007.png`` with ``right_0007.png``); ``"auto"`` uses the numbers when every
        name has a distinct one.
    fps : float
        Frame rate that gives each frame its timestamp ``index / fps``, seconds.
    poses : str or array_like, optional
        A CSV file (or an (N, 3) array) of x, y, yaw per pair: metres and radians.

    Raises
    ------
    StereoError
        A pattern matches no file, or the two sides do not pair up (the message names the
        first unmatched file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> for i in (1, 2, 10):
    ...     _ = cv2.imwrite(str(d / f"left{i}.png"), np.full((4, 6), i, np.uint8))
    ...     _ = cv2.imwrite(str(d / f"right{i}.png"), np.zeros((4, 6), np.uint8))
    >>> src = folder(str(d / "left*.png"), str(d / "right*.png"))
    >>> [int(f.left[0, 0]) for f in src]
    [1, 2, 10]
    """
    return FolderSource(left_glob, right_glob, match=match, fps=fps, poses=poses)
