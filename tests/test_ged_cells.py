"""The robust GED cell value and the search's reach, against a plain per-cell numpy version."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stereors.maps.ged_cells import cell_low_percentile, search_reach


def _reference(ed, rows, cols, percentile, min_pixels, far):
    out = np.full((rows, cols), far)
    for i, band in enumerate(np.array_split(ed, rows, axis=0)):
        for j, cell in enumerate(np.array_split(band, cols, axis=1)):
            v = np.sort(cell[np.isfinite(cell) & (cell < far)])
            k = max(min_pixels, math.ceil(percentile / 100 * v.size))
            if v.size >= k:
                out[i, j] = v[k - 1]
    return out


@given(
    st.integers(4, 30),
    st.integers(4, 30),
    st.integers(1, 4),
    st.integers(1, 4),
    st.floats(0, 100),
    st.integers(1, 5),
    st.floats(0, 1),
    st.integers(0, 2**31 - 1),
)
def test_cell_low_percentile_equals_the_sorted_cells(h, w, rows, cols, percentile, min_pixels, edge_share, seed):
    rng = np.random.default_rng(seed)
    ed = np.full((h, w), 5.0, dtype=np.float32)
    edge = rng.random((h, w)) < edge_share
    ed[edge] = rng.uniform(0.2, 6.0, edge.sum()).astype(np.float32)  # some beyond far
    ed[rng.random((h, w)) < 0.05] = np.inf
    got = cell_low_percentile(ed, rows, cols, percentile=percentile, min_pixels=min_pixels, far=5.0)
    np.testing.assert_array_equal(got, _reference(ed, rows, cols, percentile, min_pixels, 5.0))


def test_one_outlier_does_not_decide_the_cell_but_a_surface_does():
    ed = np.full((10, 100), 5.0, dtype=np.float32)
    ed[0, :] = 2.0  # an obstacle edge: 100 pixels
    ed[5, 7] = 0.3  # one mismatched pixel
    assert cell_low_percentile(ed, 1, 1, percentile=1.0, min_pixels=3, far=5.0)[0, 0] == 2.0
    ed[9, :3] = 1.0  # three pixels of a nearer surface: 3 % of 101 edges
    assert cell_low_percentile(ed, 1, 1, percentile=1.0, min_pixels=3, far=5.0)[0, 0] == 1.0


def test_search_reach_mirrors_for_the_right_view():
    left = search_reach(640, 5, num_disparities=64, block_size=5, reference="left")
    right = search_reach(640, 5, num_disparities=64, block_size=5, reference="right")
    np.testing.assert_array_equal(left, right[::-1])
    assert left.tolist() == [False] + [True] * 4  # 66 blind columns of a 128-column cell
    assert search_reach(640, 5, num_disparities=48, block_size=25, reference="left").tolist() == [True] * 5  # 60 blind


@pytest.mark.parametrize(
    ("kwargs", "exc", "name"),
    [
        ({"percentile": 101.0}, ValueError, "percentile"),
        ({"min_pixels": 0}, ValueError, "min_pixels"),
        ({"far": float("nan")}, ValueError, "far"),
        ({"rows": 20}, ValueError, "grid"),
    ],
)
def test_bad_cell_arguments(kwargs, exc, name):
    args = {"rows": 2, "cols": 2, "percentile": 1.0, "min_pixels": 1, "far": 5.0}
    args.update(kwargs)
    rows, cols = args.pop("rows"), args.pop("cols")
    with pytest.raises(exc, match=name):
        cell_low_percentile(np.zeros((10, 10), np.float32), rows, cols, **args)
    with pytest.raises(TypeError, match="edge_depth"):
        cell_low_percentile(np.zeros((10, 10), np.int32))
    with pytest.raises(ValueError, match="reference"):
        search_reach(100, 2, num_disparities=16, block_size=5, reference="up")


def test_ged_mapper_rejects_bad_cell_options():
    from stereors import GEDMapper, StereoRig

    rig = StereoRig(428.0, 0.07, 160.0, 120.0, 320, 240)
    with pytest.raises(ValueError, match="cell_percentile"):
        GEDMapper(rig, cell_percentile=-1.0)
    with pytest.raises(TypeError, match="cell_percentile"):
        GEDMapper(rig, cell_percentile="1")
    with pytest.raises(ValueError, match="speckle_size"):
        GEDMapper(rig, speckle_size=-5)
    with pytest.raises(TypeError, match="speckle_size"):
        GEDMapper(rig, speckle_size=1.5)
    with pytest.raises(ValueError, match="speckle_range"):
        GEDMapper(rig, speckle_range=0.0)
