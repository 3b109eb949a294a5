"""A run's output folder: ``run.json`` (what was run), every frame's files and its marker
``frames/NNNNNN.json`` (written last, after the files, each atomically), and the summary.

A frame is complete when its marker exists and names files that all exist: a killed run
leaves at worst files without a marker, which a rerun simply writes again.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .._io import write_bytes_atomic
from ..errors import StereoError
from ._result import FrameResult

__all__ = ["RunFolder"]


def _json(obj: Any) -> bytes:
    return (json.dumps(obj, indent=2, sort_keys=True, default=str) + "\n").encode()


class RunFolder:
    """The output folder of one recording's run."""

    def __init__(self, root: str | Path, config: dict[str, Any], *, resume: bool = True) -> None:
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise StereoError(f"output {self.root} exists and is not a folder")
        self.root.mkdir(parents=True, exist_ok=True)
        # A run killed mid-write leaves its temporary (never a half output file): drop them.
        for tmp in self.root.rglob(".*.tmp"):
            tmp.unlink(missing_ok=True)
        cfg_path = self.root / "run.json"
        clean = json.loads(_json(config))
        if cfg_path.is_file() and resume:
            try:
                old = json.loads(cfg_path.read_text())
            except ValueError:
                old = None
            if old != clean:
                raise StereoError(
                    f"output {self.root} holds a run with other settings (see its run.json); "
                    "choose another output folder, or start afresh with --no-resume (resume=False)"
                )
        elif not resume:
            for marker in (self.root / "frames").glob("*.json"):
                marker.unlink()
        write_bytes_atomic(cfg_path, _json(clean))

    def marker(self, index: int) -> Path:
        return self.root / "frames" / f"{index:06d}.json"

    def done(self, index: int) -> FrameResult | None:
        """The finished frame ``index`` of an earlier run, or None."""
        m = self.marker(index)
        if not m.is_file():
            return None
        try:
            rec = json.loads(m.read_text())
        except ValueError:
            return None
        if not all((self.root / p).is_file() for p in rec["paths"]):
            return None
        return FrameResult(rec["index"], rec["timestamp"], rec["stamp_ns"], rec["row"], {}, rec["paths"], resumed=True)

    def write(self, result: FrameResult) -> None:
        """The frame's files, then its marker."""
        for rel, data in result.files.items():
            write_bytes_atomic(self.root / rel, data)
        result.files = {}
        rec = {
            "index": result.index,
            "timestamp": result.timestamp,
            "stamp_ns": result.stamp_ns,
            "row": result.row,
            "paths": result.paths,
        }
        write_bytes_atomic(self.marker(result.index), _json(rec))

    def write_summary(self, rows: Iterable[dict[str, Any]], info: dict[str, Any]) -> None:
        """``summary.csv`` (one line per frame) and ``summary.json`` (the run)."""
        rows = list(rows)
        fields: list[str] = []
        for r in rows:
            fields += [k for k in r if k not in fields]
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        write_bytes_atomic(self.root / "summary.csv", buf.getvalue().encode())
        write_bytes_atomic(self.root / "summary.json", _json(info))
