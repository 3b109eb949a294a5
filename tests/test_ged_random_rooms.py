"""GED accuracy on random rooms (synthetic.random_room) drawn from held-out seeds (>= 1000:
never looked at while the settings were chosen on seeds below 1000).

Five fixed seeds by default and in ``ci``, fifty with HYPOTHESIS_PROFILE=thorough; the
distributions over the held-out seeds are printed by examples/ged_accuracy.py. The bounds are
what GEDMapper.for_robot reaches on these seeds with a margin; they fail when a change makes
the map worse on scenes drawn at random. The acceptance bars themselves are asserted too, as
a strict xfail while they are not met (it fails once they are, so the mark must go).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from stereors import GEDMapper, synthetic
from stereors.cli.demo import true_cell_depths

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
ROOM_SEEDS = range(1000, 1050) if THOROUGH else (1000, 1001, 1002, 1003, 1004)
SETTINGS = ("for_robot", "paper")


def _cells(seed: int) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    frame = synthetic.random_room(seed)
    t = frame.truth
    robot = GEDMapper.for_robot(
        frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], reference="left"
    )
    mappers = {
        "for_robot": robot,
        "paper": GEDMapper.as_published(frame.rig, reference="left"),
    }
    truth = true_cell_depths(frame)
    near = truth < 2.0
    near[:, 0] = False  # the right camera does not see the first cell column
    out = {}
    for name, mapper in mappers.items():
        ged = mapper.compute(frame.left, frame.right)
        empty = np.isinf(truth) & ged.measured
        out[name] = (ged.min_depth[near], truth[near], ged.min_depth[empty] == ged.far)
    return out


@pytest.fixture(scope="module")
def ged_cells() -> dict[str, tuple[np.ndarray, ...]]:
    rooms = [_cells(s) for s in ROOM_SEEDS]
    return {name: tuple(np.concatenate([r[name][k] for r in rooms]) for k in range(3)) for name in SETTINGS}


def test_ged_for_robot_holds_on_held_out_random_rooms(ged_cells) -> None:
    found, truth, empty_far = ged_cells["for_robot"]
    err = np.abs(found - truth)
    rel = err / truth
    print(
        f"for_robot on {len(ROOM_SEEDS)} held-out rooms: {truth.size} cells, mean error {100 * err.mean():.2f} cm, "
        f"p95 {100 * np.percentile(err, 95):.1f} cm, {100 * np.mean(rel <= 0.05):.1f} % within 5 %, "
        f"{int(np.sum(rel > 0.2))} off by > 20 %, {100 * empty_far.mean():.1f} % of empty cells far"
    )
    assert truth.size >= (200 if THOROUGH else 20)
    # Measured on seeds 1000-1049: mean 3.2 cm, 94.4 % within 5 %, 2 of 216 cells > 20 %, 98.2 % far;
    # on seeds 1000-1004: mean 2.3 cm, 94.4 % within 5 %, none > 20 %, all empty cells far.
    assert err.mean() < 0.04
    assert np.mean(rel <= 0.05) >= (0.92 if THOROUGH else 0.9)
    assert np.mean(rel > 0.2) <= 0.015
    assert empty_far.mean() >= 0.95


@pytest.mark.xfail(
    strict=True,
    reason="not met yet: SGBM misreads obstacle faces with almost no texture (contrast < 0.05) by 5-47 %, "
    "which the map of the true disparity gets right (examples/ged_accuracy.py --worst)",
)
def test_ged_for_robot_meets_the_acceptance_bars_on_held_out_random_rooms(ged_cells) -> None:
    # The acceptance: mean <= 2 cm over obstacle cells within 2 m, >= 98 % of them within 5 %,
    # none off by more than 20 %, every empty cell far.
    found, truth, empty_far = ged_cells["for_robot"]
    err = np.abs(found - truth)
    rel = err / truth
    assert err.mean() <= 0.02
    assert np.mean(rel <= 0.05) >= 0.98
    assert not np.any(rel > 0.2)
    assert empty_far.all()


@pytest.mark.parametrize(("seed", "cell"), [(12, (4, 3)), (14, (4, 2)), (15, (4, 1))])
def test_a_cell_holding_only_an_obstacles_base_reads_the_obstacle(seed, cell) -> None:
    # Tuning rooms where an obstacle reaches into the bottom cell row only with the few rows
    # of its base, at the floor's disparity: the floor test alone (no feet, no windowed
    # support) removes them (far).
    frame = synthetic.random_room(seed)
    t = frame.truth
    robot = GEDMapper.for_robot(
        frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], reference="left"
    )
    truth = true_cell_depths(frame)[cell]
    with_feet = robot.compute(frame.left, frame.right).min_depth[cell]
    without = (
        GEDMapper(frame.rig, config=robot.config, foot_rows=0, support_radius=0)
        .compute(frame.left, frame.right)
        .min_depth[cell]
    )
    assert without == robot.far
    assert abs(with_feet - truth) / truth < 0.05, (with_feet, truth)


def test_ged_for_robot_beats_the_papers_settings_on_held_out_rooms(ged_cells) -> None:
    robot, paper = ged_cells["for_robot"], ged_cells["paper"]
    err = [np.abs(f - t) for f, t, _ in (robot, paper)]
    assert err[0].mean() < 0.25 * err[1].mean()
    assert robot[2].mean() > paper[2].mean()
