"""A small bounded hand-over between two threads: ``put`` either drops the oldest item when
full (the capture side: the newest frame wins) or waits for room (a stage behind another),
and every wait is bounded in time so a stopping pipeline never hangs."""

from __future__ import annotations

import threading
import time
from collections import deque
from typing import Generic, TypeVar

__all__ = ["Handover"]

T = TypeVar("T")


class Handover(Generic[T]):
    """A queue of at most ``size`` items."""

    def __init__(self, size: int) -> None:
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"queue size must be an int >= 1, got {size!r}")
        self.size = size
        self._items: deque[T] = deque()
        self._cond = threading.Condition()
        self.dropped = 0
        self.peak = 0  # the most items ever held (tests check the bound)

    def __len__(self) -> int:
        with self._cond:
            return len(self._items)

    def put_newest(self, item: T) -> bool:
        """Add ``item``, dropping the oldest when full; True when one was dropped."""
        with self._cond:
            dropped = len(self._items) >= self.size
            if dropped:
                self._items.popleft()
                self.dropped += 1
            self._items.append(item)
            self.peak = max(self.peak, len(self._items))
            self._cond.notify_all()
            return dropped

    def put_wait(self, item: T, stop: threading.Event, poll: float = 0.05) -> bool:
        """Add ``item`` once there is room; False (not added) when ``stop`` is set first."""
        with self._cond:
            while len(self._items) >= self.size:
                if stop.is_set():
                    return False
                self._cond.wait(poll)
            self._items.append(item)
            self.peak = max(self.peak, len(self._items))
            self._cond.notify_all()
            return True

    def wait_room(self, timeout: float) -> bool:
        """True once there is room for an item; False after ``timeout`` seconds without."""
        end = time.monotonic() + timeout
        with self._cond:
            while len(self._items) >= self.size:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def get(self, timeout: float) -> T | None:
        """The oldest item, or None after ``timeout`` seconds without one."""
        end = time.monotonic() + timeout
        with self._cond:
            while not self._items:
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            item = self._items.popleft()
            self._cond.notify_all()
            return item
