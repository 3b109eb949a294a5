"""Shared test set-up: hypothesis profiles and the location of the real test data.

HYPOTHESIS_PROFILE picks the profile: ``default`` (quick, for the edit-test loop), ``ci``
(derandomised, more examples; what .ci/run uses) and ``thorough`` (many examples, locally).
Real data is found through STEREORS_TEST_DATA, defaulting to ../shared/data beside the
repository (as OpenCV's tests find opencv_extra).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

_SLOW_OK = [HealthCheck.too_slow, HealthCheck.data_too_large]
settings.register_profile("default", max_examples=25, deadline=None, suppress_health_check=_SLOW_OK)
settings.register_profile(
    "ci", max_examples=60, deadline=None, derandomize=True, print_blob=True, suppress_health_check=_SLOW_OK
)
settings.register_profile("thorough", max_examples=1000, deadline=None, suppress_health_check=_SLOW_OK)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REPO_ROOT = Path(__file__).resolve().parents[1]


def data_root() -> Path:
    return Path(os.environ.get("STEREORS_TEST_DATA", REPO_ROOT.parent / "shared" / "data")).resolve()


@pytest.fixture(scope="session")
def test_data() -> Path:
    """The real public test data folder; tests that need it skip, saying why, when it is absent."""
    root = data_root()
    if not root.is_dir():
        pytest.skip(f"real test data not found at {root} (set STEREORS_TEST_DATA)")
    return root
