"""File input and output every loader and writer shares.

Reading: only regular files are read (a directory, a FIFO, ``/dev/zero`` or a socket is
refused at once, never waited on or read until memory runs out), and never more than a
stated number of bytes. A missing file raises an error that is both ``FileNotFoundError``
and :class:`~stereors.StereoError` (so ``except FileNotFoundError`` and ``except
ValueError`` both catch it); a directory one that is both ``IsADirectoryError`` and
``StereoError``; anything else that is not a regular file a ``StereoError``.

Writing: beside the target, then renamed, so a crash or a kill never leaves a half-written
file where a good one was. A target that is a symbolic link is written through (the file
the link names is replaced, the link stays). Temporary files of a writer that was killed are
removed by the next write into the same folder: each writer holds an advisory lock on its
temporary file, so a file nobody locks belongs to a dead writer.
"""

from __future__ import annotations

import os
import stat
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from .errors import StereoError

try:  # advisory locks tell a dead writer's temporary file from a live one (POSIX only)
    import fcntl
except ImportError:  # pragma: no cover - Windows keeps stale temporary files
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "MissingFileError",
    "DirectoryGivenError",
    "regular_file",
    "read_regular",
    "resolve_target",
    "remove_stale_temps",
    "write_bytes_atomic",
    "write_image",
    "TEMP_SUFFIX",
]

TEMP_SUFFIX = ".tmp"
# Text files a loader reads whole (calibrations, rig YAMLs, matcher files, logs) stay far below this.
DEFAULT_LIMIT = 1 << 30


class MissingFileError(FileNotFoundError, StereoError):
    """A file a loader was given does not exist."""


class DirectoryGivenError(IsADirectoryError, StereoError):
    """A loader was given a directory where it needs a file."""


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _as_path(path: object, what: str) -> Path:
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{what} must be a path (str or os.PathLike), got {type(path).__name__}")
    p = Path(os.fspath(path))
    if "\x00" in str(p):
        raise ValueError(f"{what} must not contain a NUL character, got {str(p)!r}")
    return p


def regular_file(path: object, what: str = "file") -> Path:
    """``path`` as a Path after checking that it names an existing regular file (symbolic
    links followed); ``what`` names the file in the messages (e.g. ``"map image"``)."""
    p = _as_path(path, what)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise MissingFileError(f"{what} {str(p)!r} does not exist") from None
    except NotADirectoryError:
        raise MissingFileError(f"{what} {str(p)!r} does not exist (a part of the path is not a folder)") from None
    except OSError as exc:
        raise StereoError(f"{what} {str(p)!r} cannot be read: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise DirectoryGivenError(f"{what} {str(p)!r} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise StereoError(f"{what} {str(p)!r} is {_kind(st.st_mode)}, not a regular file")
    return p


def read_regular(path: object, what: str = "file", *, limit: int = DEFAULT_LIMIT, head: bool = False) -> bytes:
    """The bytes of a regular file: at most ``limit`` of them (a longer file raises
    ``StereoError``, or with ``head`` its first ``limit`` bytes are returned). Opened without
    blocking and checked again once open, so a FIFO swapped in after the check cannot hang
    the reader."""
    p = regular_file(path, what)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(p, flags)
    except FileNotFoundError:  # removed since the check (e.g. an older map image)
        raise MissingFileError(f"{what} {str(p)!r} does not exist") from None
    except OSError as exc:
        raise StereoError(f"{what} {str(p)!r} cannot be opened: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise StereoError(f"{what} {str(p)!r} is {_kind(st.st_mode)}, not a regular file")
        if st.st_size > limit and not head:
            raise StereoError(f"{what} {str(p)!r} is {st.st_size} bytes; at most {limit} are expected for this file")
        chunks = []
        left = limit if head else limit + 1  # one byte more tells a file that grew while being read
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise StereoError(f"{what} {str(p)!r} cannot be read: {exc.strerror}") from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit and not head:
        raise StereoError(f"{what} {str(p)!r} holds more than the {limit} bytes expected")
    return data


def read_text(path: object, what: str = "file", *, limit: int = DEFAULT_LIMIT) -> str:
    """A regular text file (UTF-8) as str; undecodable bytes raise ``StereoError``."""
    data = read_regular(path, what, limit=limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StereoError(f"{what} {str(path)!r} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def resolve_target(path: object, what: str = "path") -> Path:
    """Where a write to ``path`` lands: a symbolic link is followed to the file it names
    (so the link survives the write); an existing directory is refused."""
    p = _as_path(path, what)
    if p.is_symlink():
        p = Path(os.path.realpath(p))
    try:
        st = p.stat()
    except OSError:
        return p  # a new file (or one that cannot be stat'ed: the write reports it)
    if stat.S_ISDIR(st.st_mode):
        raise DirectoryGivenError(f"{what} {str(p)!r} is a directory; give a file name")
    if not stat.S_ISREG(st.st_mode):
        raise StereoError(f"{what} {str(p)!r} is {_kind(st.st_mode)}; only a regular file is replaced")
    return p


# folder -> (when it was listed, the temporary-looking names in it): a folder is listed at
# most once a second, so writing many files into one big folder stays linear.
_TEMP_LISTING: dict[str, tuple[float, set[str]]] = {}


def _temp_names(folder: Path, fresh: bool = False) -> set[str]:
    key = os.fspath(folder)
    now = time.monotonic()
    cached = _TEMP_LISTING.get(key)
    if cached is not None and now - cached[0] < 1.0 and not fresh:
        return cached[1]
    try:
        names = {n for n in os.listdir(folder) if n.startswith(".") and n.endswith(TEMP_SUFFIX)}
    except OSError:
        names = set()
    if len(_TEMP_LISTING) > 256:
        _TEMP_LISTING.clear()
    _TEMP_LISTING[key] = (now, names)
    return names


def remove_stale_temps(folder: Path, name: str, *, fresh: bool = False) -> None:
    """Delete temporary files of ``name`` (and of names starting ``name.``) in ``folder``
    that no live writer holds locked; ``fresh`` lists the folder even if it was just listed."""
    if fcntl is None:  # pragma: no cover
        return
    prefix = f".{name}."
    names = _temp_names(folder, fresh)
    for entry in [n for n in names if n.startswith(prefix)]:
        names.discard(entry)
        path = os.path.join(folder, entry)
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0))
        except OSError:
            continue
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                continue
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # a live writer holds it
        else:
            Path(path).unlink(missing_ok=True)
        finally:
            os.close(fd)


def _sync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows cannot open folders
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename); returns the path
    written, which is the link's target when ``path`` is a symbolic link."""
    target = resolve_target(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(target.parent, target.name)
    for attempt in range(3):
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=TEMP_SUFFIX, dir=target.parent)
        try:
            if fcntl is not None:
                fcntl.flock(fd, fcntl.LOCK_EX)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
                os.replace(tmp, target)  # still locked: a cleaner never takes a file being renamed
            break
        except FileNotFoundError:
            # another writer's cleaner took the file in the instant before it was locked
            if attempt == 2 or not target.parent.is_dir():
                raise
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    _sync_folder(target.parent)
    return target


def write_image(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Encode ``image`` by the file's extension (PNG, JPEG, ...) and write it atomically."""
    ext = Path(path).suffix or ".png"
    try:
        ok, buf = cv2.imencode(ext, image)
    except cv2.error as exc:
        raise StereoError(f"could not encode an image of shape {image.shape} as {ext}: {exc.err}") from None
    if not ok:
        raise ValueError(f"could not encode an image of shape {image.shape} as {ext}")
    return write_bytes_atomic(path, buf.tobytes())
