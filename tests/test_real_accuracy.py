"""Accuracy on the real scenes of the shared data folder (Middlebury 2001-2014, ETH3D, KITTI)
against their ground truth, with the default settings: the figures of bench/accuracy_real.py.

The full set of 12 pairs at full size (about a minute on 2 cores, the paper-settings comparison
included): no subset, no downsampling.
Where the acceptance bar is not met, the test that states it is a strict xfail naming the
measured gap, so it starts failing (and must be turned into a plain test) the day it is met.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import accuracy_real as bench
from real_scenes import load_real_scenes
from stereors import GEDMapper
from stereors.kernels.gray import gray_u8 as _gray
from stereors.matching import MATCHERS

RECOMMENDED_MATCHER = "stereors_sgbm_filled"


@pytest.fixture(scope="module")
def scenes(test_data):
    found = load_real_scenes(test_data)
    if not found:
        pytest.skip(f"no real stereo scenes with ground truth under {test_data}")
    return found


@pytest.fixture(scope="module")
def ged_scores(scenes):
    return {s.name: bench.ged_metrics(s, bench.mapper_for(s, None, {}))[0] for s in scenes}


@pytest.fixture(scope="module")
def depth_scores(scenes):
    out = {}
    for s in scenes:
        match = MATCHERS[RECOMMENDED_MATCHER](s.num_disparities, bench.block_for(RECOMMENDED_MATCHER))
        d = match(_gray(s.left, "left"), _gray(s.right, "right"))
        out[s.name] = bench.depth_metrics(s, np.where(np.isfinite(d) & (d > 0), d, np.nan).astype(np.float32))
    return out


def test_every_real_scene_loads_with_its_calibration(scenes):
    names = {s.name for s in scenes}
    assert {"motorcycle", "terrace", "playground", "kitti_000046"} <= names
    for s in scenes:
        assert np.isfinite(s.truth).mean() > 0.05, s.name
        if s.name == "motorcycle":
            assert s.rig.doffs == pytest.approx(32.778)
        # The truth warps the right image onto the left one best at the loader's scale, not
        # at half or twice it: the data set's scale factor was read right.
        ys, xs = np.nonzero(np.isfinite(s.truth))
        left, right = _gray(s.left, "l").astype(float), _gray(s.right, "r").astype(float)

        def warp_error(scale):
            xr = np.rint(xs - scale * s.truth[ys, xs]).astype(int)
            keep = xr >= 0
            return np.abs(left[ys[keep], xs[keep]] - right[ys[keep], xr[keep]]).mean()

        assert warp_error(1.0) < min(warp_error(0.5), warp_error(2.0)), s.name


def test_ged_unmeasured_cells_are_only_those_the_search_cannot_reach(ged_scores):
    for name, score in ged_scores.items():
        assert set(score.unmeasured) == set(score.unreachable), name


def test_ged_defaults_beat_the_published_settings(scenes, ged_scores):
    published = {s.name: bench.ged_metrics(s, bench.mapper_for(s, None, {"preset": "published"}))[0] for s in scenes}
    ours = sum(s.passed for s in ged_scores.values()) / sum(s.cells for s in ged_scores.values())
    paper = sum(s.passed for s in published.values()) / sum(s.cells for s in published.values())
    assert ours > paper + 0.05, (ours, paper)
    assert max(max(s.errors) for s in ged_scores.values()) < max(max(s.errors) for s in published.values())


def test_ged_acceptance_on_real_scenes(ged_scores):
    # >= 90 % of all measured cells (pooled) and >= 80 % on every scene within 5 % of the
    # truth or one disparity pixel's depth step, whichever is larger.
    cells = sum(s.cells for s in ged_scores.values())
    passed = sum(s.passed for s in ged_scores.values())
    assert cells >= 200
    assert passed / cells >= 0.90, passed / cells
    for name, s in ged_scores.items():
        assert s.share >= 0.80, (name, s.share)


@pytest.mark.xfail(
    strict=True,
    reason="measured gap: three cells are more than 25 % off: playground (1, 1) 67.5 % (a near "
    "object on under 1 % of the cell's edges with truth, so the truth's 1st percentile is the "
    "background; the map reads the roof underside at the cell's top, which the laser truth holds just above the cell), tsukuba (1, 4) 48.8 % (a lamp arm's truth reaching the cell's first column, the map's outline stopping 1 px short) and tsukuba (4, 0) "
    "40.4 % (a near object's outline 2 px over the cell border); every other scene at most 21 %; "
    "bar 25 %. With the cell borders moved by up to 2 px all three are within 25 % (the next test). "
    "See README, accuracy on real scenes",
)
def test_ged_no_measured_cell_off_by_more_than_25_percent(ged_scores):
    for name, s in ged_scores.items():
        assert max(s.errors) <= 0.25, (name, max(s.errors))


def test_ged_cells_beyond_25_percent_sit_on_a_cell_border(ged_scores):
    # What the three cells above have in common: the surface that decides them has its
    # outline within 2 px of the cell's border (Tsukuba: the map's outline 1-2 px from the
    # truth's; playground: the near object and the roof just across the top border). Against
    # the truth of the cell with its borders moved by up to 2 px (bench.border_truth) no
    # cell is off by more than 25 %; a map that misreads a whole surface fails this.
    for name, s in ged_scores.items():
        assert len(s.border_errors) == s.cells, name
        assert max(s.border_errors) <= 0.25, (name, max(s.border_errors))


def test_depth_acceptance_on_real_scenes(depth_scores):
    # >= 90 % of the scored truth pixels (pooled) within 1 px of disparity; a pixel without
    # a disparity counts as a miss.
    pixels = sum(m["pixels"] for m in depth_scores.values())
    within = sum(m["1px"] * m["pixels"] for m in depth_scores.values())
    assert within / pixels >= 0.90, within / pixels


def test_depth_fill_beats_the_plain_matcher_on_every_scene(scenes, depth_scores):
    # The holes filled with the background are scored too: the filled matcher must not lose
    # against the unfilled one on any scene (a fill that guesses badly would).
    for s in scenes:
        match = MATCHERS["stereors_sgbm"](s.num_disparities, bench.block_for("stereors_sgbm"))
        d = match(_gray(s.left, "left"), _gray(s.right, "right"))
        plain = bench.depth_metrics(s, np.where(np.isfinite(d) & (d > 0), d, np.nan).astype(np.float32))
        assert depth_scores[s.name]["1px"] >= plain["1px"], (s.name, depth_scores[s.name]["1px"], plain["1px"])


def test_depth_every_scene_within_one_pixel(depth_scores):
    for name, m in depth_scores.items():
        assert m["1px"] >= 0.75, (name, m["1px"])


def test_ged_default_mapper_is_the_one_measured(scenes):
    # The bench measures GEDMapper's own defaults: only the range, reference and far are set.
    s = scenes[0]
    mapper = bench.mapper_for(s, None, {})
    plain = GEDMapper(s.rig)
    for name in ("matcher", "block_size", "lr_check", "cell_percentile", "min_edge_pixels", "speckle_size"):
        assert getattr(mapper, name) == getattr(plain, name), name
