"""Accuracy of the measurement applications on the synthetic scenes against their ground
truth, the accuracy figures of the measurement applications (the tests assert them; this prints them):

* gap: widths 11-55 cm x near edges 27 / 38 / 50 cm x seeds -> detection rate, width-class
  rate, width error before quantisation (with and without the sub-pixel refinement);
* objects: Arunakumari et al.'s blobs (0.8-2 m) and a near scene (0.3, 0.5 m) -> distance and size errors;
* terrain: a 12-position 360-degree sweep of the room -> distance of the mapped wall and box
  points within 2 m to the true surfaces.

Run: .venv/bin/python bench/accuracy_applications.py [--seeds N]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from stereors import synthetic
from stereors.measure.gap import measure_gap
from stereors.measure.objects import measure_objects
from stereors.measure.terrain import TerrainMapper
from stereors.synthetic import Disc, Material, Plane, Rectangle, Scene, SceneObject, StereoCamera, render_stereo


def gap(seeds: int) -> None:
    for subpixel in (True, False):
        found, correct, errs = [], [], []
        for ne in (0.27, 0.38, 0.5):
            for w in (0.11, 0.22, 0.33, 0.44, 0.55):
                for s in range(seeds):
                    f = synthetic.gap(w, ne, seed=s)
                    m = measure_gap(f.left, f.right, f.rig, subpixel=subpixel)
                    found.append(m.found)
                    correct.append(m.found and math.isclose(m.width_class, w, abs_tol=1e-9))
                    if m.found:
                        errs.append(m.width - w)
        e = np.abs(errs) * 100
        print(
            f"gap (subpixel={subpixel}): {len(found)} frames, edge found {100 * np.mean(found):.1f} %, "
            f"class correct {100 * np.mean(correct):.1f} %, |width error| median {np.median(e):.2f} cm, "
            f"max {e.max():.2f} cm, within 2 cm {100 * np.mean(e <= 2):.1f} %"
        )


def objects(seeds: int) -> None:
    glow, dark = Material((1.0, 1.0, 1.0), None, emissive=True), Material((0.06, 0.06, 0.07), None)
    dz, ds = [], []
    for s in range(seeds):
        f = synthetic.blobs(seed=s, noise=1.5 * s)
        truth = sorted((b["depth"], 2 * b["size"] if b["shape"] == "disc" else b["size"]) for b in f.truth["blobs"])
        near = render_stereo(
            Scene(
                (
                    SceneObject("wall", (Plane((3.0, 0.0, 0.0), (-1.0, 0.0, 0.0), dark),), "wall"),
                    SceneObject("disc", (Disc((0.3, 0.03, 0.3), (-1.0, 0.0, 0.0), 0.02, glow),), "blob"),
                    SceneObject(
                        "square", (Rectangle((0.5, -0.08, 0.25), (-1.0, 0.0, 0.0), 0.05, 0.05, material=glow),), "blob"
                    ),
                ),
                ambient=1.0,
            ),
            StereoCamera(synthetic.seed000_rig(), camera_height=0.3),
            seed=s,
            noise=1.0 * s,
        )
        for frame, t in ((f, truth), (near, [(0.3, 0.04), (0.5, 0.05)])):
            res = measure_objects(frame.left, frame.right, frame.rig)
            assert len(res) == len(t), res.reason
            for o, (z, size) in zip(res, t, strict=False):
                dz.append(abs(o.distance / z - 1) * 100)
                ds += [abs(o.width / size - 1) * 100, abs(o.height / size - 1) * 100]
    print(
        f"objects: {len(dz)} objects 0.3-2 m, |distance error| max {max(dz):.2f} % (median {np.median(dz):.3f} %), "
        f"|size error| max {max(ds):.2f} % (median {np.median(ds):.3f} %)"
    )


def terrain() -> None:
    angles = [k * math.pi / 6 for k in range(12)]
    views = synthetic.turret_sweep(angles, seed=2)
    solid = [o for o in views[0].scene.objects if o.kind != "floor"]
    for subpixel in (True, False):
        m = TerrainMapper(
            views[0].rig, turret_offset=(0.0, 0.0, 0.3), pitch=math.radians(3), min_range=0.5, subpixel=subpixel
        )
        for v in views:
            m.add(v.left_bgr, v.right_bgr, v.truth["yaw"])
        obs = m.obstacle_points()
        near = obs[np.hypot(obs[:, 0], obs[:, 1]) <= 2.0]
        sample = near[np.random.default_rng(0).choice(len(near), 2000, replace=False)]
        d = np.array([min(float(np.linalg.norm(o.nearest_point(p) - p)) for o in solid) for p in sample]) * 100
        print(
            f"terrain (subpixel={subpixel}): {len(near)} wall/box points within 2 m; distance to the true surface "
            f"median {np.median(d):.2f} cm, 90 % {np.percentile(d, 90):.2f} cm, within 3 cm {100 * np.mean(d <= 3):.1f} %"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()
    gap(args.seeds)
    objects(args.seeds + 1)
    terrain()


if __name__ == "__main__":
    main()
