"""Changing a running pipeline's matcher: new settings are validated in full first (a bad
value changes nothing), then picked up by the match stage at its next frame; and the
settings saved to, or loaded from, the FileStorage files the drop-ins read."""

from __future__ import annotations

import os
import threading
from typing import Any

from ..rig import StereoRig
from ._matcher import LIVE_MATCHERS, MatcherSettings, load_settings

__all__ = ["MatcherControl"]


class MatcherControl:
    """The current matcher settings and the newest change not yet picked up, under a lock."""

    _rig: StereoRig

    def _init_matcher(self, settings: MatcherSettings) -> None:
        self._matcher_lock = threading.Lock()
        self._settings = settings
        self._pending: MatcherSettings | None = None
        self._version = 0

    def _take_pending(self) -> tuple[MatcherSettings | None, int]:
        """The change to apply now (or None) and its version number (the match stage's)."""
        with self._matcher_lock:
            pending, self._pending = self._pending, None
            if pending is not None:
                self._version += 1
            return pending, self._version

    def set_matcher(self, name: str, params: dict[str, Any] | None = None) -> None:
        """Use matcher ``name`` with ``params`` from the next frame on.

        ``params`` are set over the current ones when ``name`` is the current matcher, over
        its defaults otherwise. Everything is validated first: a TypeError / ValueError
        names the parameter and its allowed range, and nothing changes.
        """
        with self._matcher_lock:
            base = self._pending or self._settings
        new = MatcherSettings.make(name, params, base=base, size=(self._rig.width, self._rig.height))
        with self._matcher_lock:
            self._settings = self._pending = new

    def matcher_settings(self) -> tuple[str, dict[str, Any]]:
        """The matcher's name and all its parameters (the newest set, even if the next frame
        has not reached the matcher yet)."""
        with self._matcher_lock:
            return self._settings.name, dict(self._settings.params)

    @staticmethod
    def matchers() -> tuple[str, ...]:
        """The matcher names :meth:`set_matcher` takes."""
        return tuple(LIVE_MATCHERS)

    @staticmethod
    def matcher_parameters(name: str) -> list[dict[str, Any]]:
        """Descriptions of matcher ``name``'s parameters, one dict each: ``name``, ``type``
        (``"int"`` / ``"bool"``), ``default``, ``min``, ``max``, ``step``, ``odd``, ``help``."""
        return MatcherSettings.parameters(name)

    def load_matcher(self, path: str | os.PathLike[str]) -> None:
        """Use the matcher settings of a FileStorage file (:meth:`save_matcher`'s, or cv2's
        ``save`` of a StereoBM / StereoSGBM) from the next frame on, validated as by
        :meth:`set_matcher`; the parameters the file lacks take their defaults."""
        name, params = load_settings(path)
        new = MatcherSettings.make(name, params, size=(self._rig.width, self._rig.height))
        with self._matcher_lock:
            self._settings = self._pending = new

    def save_matcher(self, path: str | os.PathLike[str]) -> Any:
        """Write the current matcher settings as a FileStorage file (see
        :meth:`stereors.live.MatcherSettings.save`): the drop-ins' ``load`` and cv2's
        ``read`` take a ``"bm"`` / ``"sgbm"`` one. Returns the path."""
        with self._matcher_lock:
            settings = self._settings
        return settings.save(path)
