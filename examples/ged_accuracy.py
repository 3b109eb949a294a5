"""GED accuracy of each matcher on the synthetic living room (the bar tests/test_mapping_pipelines.py asserts).

For seeds 0-2 and each camera pitch, over the cells whose true nearest wall or obstacle is
within 2 m (all but the first cell column, whose 60 image columns no disparity can be
searched for with 48 disparities and a 25 px block), prints the mean error of the GED cell
value, the worst relative error, the share of empty cells that report ``far``, and how many
cells whose truth is beyond 2 m read more than 5 % nearer (a near object's depth dragged over
the cell border by the matching window): once with
the paper's plain settings, once with ``GEDMapper.for_robot`` (left-right check, floor
removed by the known camera pose, Sobel threshold 0.02, 3rd-smallest edge depth).

    .venv/bin/python examples/ged_accuracy.py
"""

from __future__ import annotations

import math

import numpy as np

from stereors import GEDMapper, synthetic
from stereors.cli.demo import true_cell_depths

MATCHERS = [("sad", 25), ("sad_integer", 25), ("stereors_bm", 25), ("cv2_bm", 25), ("cv2_sgbm", 7)]


def main() -> None:
    print(f"{'pitch':>6}  {'settings':<10}{'matcher':<13}{'block':>6}{'cells':>7}{'mean err cm':>13}{'worst %':>9}"
          f"{'empty far %':>13}{'too near':>10}")
    for pitch_deg in (-2.0, 0.0, 3.0, 4.0, 5.0, 6.0):
        frames = []
        for seed in (0, 1, 2):
            base = synthetic.room_with_obstacles(seed=seed)
            cam = synthetic.StereoCamera(base.rig, camera_height=0.3, pitch=math.radians(pitch_deg))
            frames.append((synthetic.render_stereo(base.scene, cam, seed=seed), math.radians(pitch_deg)))
        report(pitch_deg, frames)


def report(pitch_deg: float, frames: list) -> None:
    for settings in ("paper", "for_robot"):
        for name, block in MATCHERS:
            errs, rels, empty_far, cells, too_near, beyond = [], [], [], 0, 0, 0
            for frame, pitch in frames:
                if settings == "paper":
                    mapper = GEDMapper.as_published(frame.rig, reference="left", matcher=name, block_size=block)
                else:
                    mapper = GEDMapper.for_robot(frame.rig, camera_height=0.3, pitch=pitch, reference="left",
                                                 matcher=name, block_size=block)
                ged = mapper.compute(frame.left, frame.right)
                truth = true_cell_depths(frame)
                near = truth < 2.0
                near[:, 0] = False
                err = np.abs(ged.min_depth[near] - truth[near])
                errs += err.tolist()
                rels += (err / truth[near]).tolist()
                cells += int(near.sum())
                empty = np.isinf(truth) & ged.measured
                empty_far += (ged.min_depth[empty] == ged.far).tolist()
                far_cells = (truth >= 2.0) & np.isfinite(truth)
                far_cells[:, 0] = False
                too_near += int((ged.min_depth[far_cells] < 0.95 * truth[far_cells]).sum())
                beyond += int(far_cells.sum())
            far_share = f"{100 * np.mean(empty_far):>13.1f}" if empty_far else f"{'(none)':>13}"
            print(f"{pitch_deg:>6.1f}  {settings:<10}{name:<13}{block:>6}{cells:>7}{100 * np.mean(errs):>13.2f}"
                  f"{100 * max(rels):>9.1f}{far_share}{f'{too_near}/{beyond}':>10}")


if __name__ == "__main__":
    main()
