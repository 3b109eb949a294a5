"""GED accuracy over random rooms (``synthetic.random_room``): distributions, not one scene.

For each seed, ``GEDMapper.for_robot`` (left reference, the true camera height, pitch and
roll) maps the room; over the cells whose true nearest obstacle or wall is within 2 m (all
but the first cell column, which the right camera cannot see for 48 disparities and a
25 px block) it collects each cell's absolute and relative error. It prints, over all those
cells: the mean, 95th percentile and worst absolute error (cm), the share within 5 % and the
share off by more than 20 %; the same over the cells whose nearest object is an obstacle
with a nearly uniform face; the share of empty measured cells that read ``far``; and over the
rooms: the mean, 95th percentile and worst of each room's mean error and worst cell. The
paper's plain settings are printed beside for comparison.

    .venv/bin/python examples/ged_accuracy.py                      # held-out seeds 1000-1049
    .venv/bin/python examples/ged_accuracy.py --seeds 0 50          # the tuning seeds
    .venv/bin/python examples/ged_accuracy.py --matcher sad --block 25  # for_robot with SAD
    .venv/bin/python examples/ged_accuracy.py --settings for_robot --foot-rows 0  # floor test alone
"""

from __future__ import annotations

import argparse

import numpy as np

from stereors import GEDMapper, synthetic
from stereors.cli.demo import true_cell_depths


def room_errors(
    seed: int, settings: str, matcher: str | None, block: int | None, foot_rows: int | None = None
) -> dict[str, np.ndarray]:
    frame = synthetic.random_room(seed)
    t = frame.truth
    if settings == "paper":
        mapper = GEDMapper.as_published(frame.rig, reference="left", matcher=matcher or "sad", block_size=block or 25)
    else:
        chosen = {
            k: v for k, v in (("matcher", matcher), ("block_size", block), ("foot_rows", foot_rows)) if v is not None
        }
        mapper = GEDMapper.for_robot(
            frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], reference="left", **chosen
        )
    ged = mapper.compute(frame.left, frame.right)
    truth = true_cell_depths(frame)
    near = truth < 2.0
    near[:, 0] = False
    weak_ids = [i for i, o in enumerate(frame.scene.objects) if o.name in t["weak_texture"]]
    weak_cell = np.zeros_like(near)
    if weak_ids:
        # Cells whose nearest true surface belongs to a nearly uniform obstacle.
        z = np.where(np.isnan(frame.depth), np.inf, frame.depth)
        rows = np.array_split(np.arange(z.shape[0]), truth.shape[0])
        cols = np.array_split(np.arange(z.shape[1]), truth.shape[1])
        for i, rr in enumerate(rows):
            for j, cc in enumerate(cols):
                ids = frame.object_ids[np.ix_(rr, cc)]
                zz = np.where(np.isin(ids, weak_ids), z[np.ix_(rr, cc)], np.inf)
                weak_cell[i, j] = np.isfinite(zz.min()) and zz.min() <= truth[i, j] + 1e-6
    with np.errstate(invalid="ignore"):  # inf - inf on empty cells, which are counted apart
        err = np.abs(ged.min_depth - truth)
        rel = err / truth
    empty = np.isinf(truth) & ged.measured
    return {
        "err": err[near],
        "rel": rel[near],
        "weak_err": err[near & weak_cell],
        "weak_rel": rel[near & weak_cell],
        "empty_far": ged.min_depth[empty] == ged.far,
    }


def _dist(values: np.ndarray, scale: float = 1.0) -> str:
    if values.size == 0:
        return "(none)"
    v = values * scale
    return f"mean {v.mean():6.2f}  p95 {np.percentile(v, 95):6.2f}  worst {v.max():6.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=(1000, 1050), metavar=("FIRST", "STOP"))
    ap.add_argument("--matcher", default=None, help="a registered matcher (default: the settings' own)")
    ap.add_argument("--block", type=int, default=None)
    ap.add_argument("--foot-rows", type=int, default=None, help="for_robot's foot_rows (0: the floor test alone)")
    ap.add_argument("--settings", choices=("for_robot", "paper", "both"), default="both")
    args = ap.parse_args()
    seeds = range(*args.seeds)
    for settings in ("for_robot", "paper") if args.settings == "both" else (args.settings,):
        rooms = [room_errors(s, settings, args.matcher, args.block, args.foot_rows) for s in seeds]
        cat = {k: np.concatenate([r[k] for r in rooms]) for k in rooms[0]}
        used = f"matcher {args.matcher or 'default'} block {args.block or 'default'}"
        print(
            f"GED {settings}, {used}, {len(rooms)} rooms "
            f"(seeds {seeds.start}-{seeds.stop - 1}), {cat['err'].size} cells within 2 m"
        )
        print(f"  cell error cm           {_dist(cat['err'], 100)}")
        print(f"  cell error %            {_dist(cat['rel'], 100)}")
        print(
            f"  cells within 5 %        {100 * np.mean(cat['rel'] <= 0.05):6.2f} %   off by > 20 %: "
            f"{int(np.sum(cat['rel'] > 0.2))}"
        )
        print(
            f"  weak-texture cells ({cat['weak_err'].size:3d})  cm {_dist(cat['weak_err'], 100)}   "
            f"% {_dist(cat['weak_rel'], 100)}"
        )
        print(f"  empty cells far         {100 * np.mean(cat['empty_far']):6.2f} % of {cat['empty_far'].size}")
        means = np.array([r["err"].mean() for r in rooms if r["err"].size])
        worst = np.array([r["rel"].max() for r in rooms if r["rel"].size])
        print(f"  per room: mean error cm {_dist(means, 100)}")
        print(f"  per room: worst cell %  {_dist(worst, 100)}")
        bad = [s for s, r in zip(seeds, rooms, strict=False) if r["rel"].size and r["rel"].max() > 0.05]
        print(f"  rooms with a cell off by > 5 %: {bad}")


if __name__ == "__main__":
    main()
