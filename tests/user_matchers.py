"""A user's own matcher, as a user would write it in their package: a module-level factory
that the registry can name by an importable path (used by test_matching.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConstantMatcher:
    """Says every pixel has disparity ``num_disparities / 4`` (a matcher whose output a test
    can predict without running a real one)."""

    num_disparities: int
    block_size: int

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return np.full(left.shape[:2], self.num_disparities / 4, np.float32)
