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
    .venv/bin/python examples/ged_accuracy.py --settings for_robot --seeds 0 200 --worst 30  # and why
    .venv/bin/python examples/ged_accuracy.py --settings for_robot --option shiftable_jump=6.0  # any GEDConfig setting

``--worst N`` lists the N worst cells off by more than 5 % with their cause: "matcher" when
the same mapper fed the true disparity gets the cell within 5 %, "floor removal" when it
does so only with the floor kept, else "cell value / truth" (e.g. a cell that holds a sliver
of an obstacle too thin for any edge pixel of it to survive).
"""

from __future__ import annotations

import argparse
import ast

import numpy as np

from stereors import GEDConfig, GEDMapper, synthetic
from stereors.cli.demo import true_cell_depths


def room_errors(
    seed: int,
    settings: str,
    matcher: str | None,
    block: int | None,
    foot_rows: int | None = None,
    worst: list | None = None,
    options: dict | None = None,
) -> dict[str, np.ndarray]:
    frame = synthetic.random_room(seed)
    t = frame.truth
    if settings == "paper":
        mapper = GEDMapper.as_published(frame.rig, reference="left", matcher=matcher or "sad", block_size=block or 25)
    else:
        chosen = {
            k: v for k, v in (("matcher", matcher), ("block_size", block), ("foot_rows", foot_rows)) if v is not None
        }
        chosen.update(options or {})
        mapper = GEDMapper.for_robot(
            frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], reference="left", **chosen
        )
    ged = mapper.compute(frame.left, frame.right)
    truth = true_cell_depths(frame)
    if worst is not None:
        _causes(frame, mapper, ged, truth, worst)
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


class _TrueDisparity(GEDMapper):
    """The same mapper fed the true disparity: what is left is the pipeline's own error."""

    def __init__(self, mapper: GEDMapper, disparity: np.ndarray, **options: object) -> None:
        super().__init__(mapper.rig, config=mapper.config, **options)
        self._truth = disparity

    def _disparity(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return self._truth.copy()


def _causes(frame, mapper: GEDMapper, ged, truth: np.ndarray, worst: list) -> None:
    # Each cell off by more than 5 %, with the map made from the true disparity (with and
    # without the floor removed) to tell the matcher's error from the pipeline's.
    with np.errstate(invalid="ignore"):
        rel = np.abs(ged.min_depth - truth) / truth
    bad = (truth < 2.0) & (rel > 0.05)
    bad[:, 0] = False
    if not bad.any():
        return
    exact = _TrueDisparity(mapper, frame.disparity).compute(frame.left, frame.right).min_depth
    kept = _TrueDisparity(mapper, frame.disparity, ground="keep").compute(frame.left, frame.right).min_depth
    rows = np.array_split(np.arange(frame.depth.shape[0]), truth.shape[0])
    cols = np.array_split(np.arange(frame.depth.shape[1]), truth.shape[1])
    kinds = [i for i, o in enumerate(frame.scene.objects) if o.kind in ("obstacle", "wall")]
    for i, j in zip(*np.nonzero(bad), strict=True):
        ids = frame.object_ids[np.ix_(rows[i], cols[j])]
        z = np.where(
            np.isin(ids, kinds) & np.isfinite(frame.depth[np.ix_(rows[i], cols[j])]),
            frame.depth[np.ix_(rows[i], cols[j])],
            np.inf,
        )
        nearest = frame.scene.objects[int(ids.flat[np.argmin(z)])]
        pixels = int(np.sum(ids == ids.flat[np.argmin(z)]))
        if abs(exact[i, j] - truth[i, j]) <= 0.05 * truth[i, j]:
            cause = "matcher"
        elif abs(kept[i, j] - truth[i, j]) <= 0.05 * truth[i, j]:
            cause = "floor removal"
        else:
            cause = "cell value / truth"
        contrast = frame.truth["contrast"].get(nearest.name, float("nan"))
        worst.append(
            (
                float(rel[i, j]),
                f"seed {frame.truth['seed']:4d} cell ({i},{j}) truth {truth[i, j]:.3f} m  map {ged.min_depth[i, j]:.3f}"
                f"  true-disparity map {exact[i, j]:.3f}  nearest: {nearest.name} ({pixels} px, contrast "
                f"{contrast:.3f})  -> {cause}",
            )
        )


def _dist(values: np.ndarray, scale: float = 1.0) -> str:
    if values.size == 0:
        return "(none)"
    v = values * scale
    return f"mean {v.mean():6.2f}  p95 {np.percentile(v, 95):6.2f}  worst {v.max():6.2f}"


def _parse_options(ap: argparse.ArgumentParser, given: list[str]) -> dict:
    """--option NAME=VALUE pairs as GEDConfig settings; a bad one stops with one line."""
    options = {}
    for o in given:
        name, sep, value = o.partition("=")
        try:
            if not sep:
                raise ValueError(o)
            options[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            ap.error(f"--option must be NAME=VALUE with a Python literal value (e.g. shiftable_jump=6.0), got {o!r}")
    try:
        GEDConfig(**options)
    except (TypeError, ValueError) as e:
        ap.error(f"--option: {e}")
    return options


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=(1000, 1050), metavar=("FIRST", "STOP"))
    ap.add_argument("--matcher", default=None, help="a registered matcher (default: the settings' own)")
    ap.add_argument("--block", type=int, default=None)
    ap.add_argument("--foot-rows", type=int, default=None, help="for_robot's foot_rows (0: the floor test alone)")
    ap.add_argument("--settings", choices=("for_robot", "paper", "both"), default="both")
    ap.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a GEDConfig setting for for_robot (a Python literal), repeatable",
    )
    ap.add_argument("--worst", type=int, default=0, help="print this many worst cells with their cause")
    args = ap.parse_args()
    seeds = range(*args.seeds)
    options = _parse_options(ap, args.option)
    for settings in ("for_robot", "paper") if args.settings == "both" else (args.settings,):
        listed: list = []
        rooms = [
            room_errors(s, settings, args.matcher, args.block, args.foot_rows, listed if args.worst else None, options)
            for s in seeds
        ]
        cat = {k: np.concatenate([r[k] for r in rooms]) for k in rooms[0]}
        used = f"matcher {args.matcher or 'default'} block {args.block or 'default'}"
        if options:
            used += " " + " ".join(f"{k}={v!r}" for k, v in options.items())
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
        for r, line in sorted(listed, key=lambda w: -w[0])[: args.worst]:
            print(f"  {100 * r:6.1f} %  {line}")


if __name__ == "__main__":
    main()
