"""stereors.measure.objects on Arunakumari et al.'s bright blobs: distance within 1 % and size within 3 % from
0.3 to 2 m, honest results for no blob and unmatched blobs, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from stereors import synthetic
from stereors.measure.objects import ObjectMeasurements, detect_blobs, draw_objects, measure_objects
from stereors.synthetic import Disc, Material, Plane, Rectangle, Scene, SceneObject, StereoCamera, render_stereo

GLOW = Material((1.0, 1.0, 1.0), None, emissive=True)
DARK = Material((0.06, 0.06, 0.07), None)


def _near_scene(seed: int):
    """Blobs at 0.3 and 0.5 m, nearer than the ready-made scene's."""
    rig = synthetic.seed000_rig()
    objs = [
        SceneObject("wall", (Plane((3.0, 0.0, 0.0), (-1.0, 0.0, 0.0), DARK),), "wall"),
        SceneObject("disc", (Disc((0.3, 0.03, 0.3), (-1.0, 0.0, 0.0), 0.02, GLOW),), "blob"),
        SceneObject("square", (Rectangle((0.5, -0.08, 0.25), (-1.0, 0.0, 0.0), 0.05, 0.05, material=GLOW),), "blob"),
    ]
    frame = render_stereo(
        Scene(tuple(objs), ambient=1.0), StereoCamera(rig, camera_height=0.3), seed=seed, noise=1.0 * seed
    )
    return frame, [(0.3, 0.04), (0.5, 0.05)]


def _blob_truth(frame):
    return sorted((b["depth"], 2 * b["size"] if b["shape"] == "disc" else b["size"]) for b in frame.truth["blobs"])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_distance_within_1_percent_and_size_within_3_percent(seed):
    cases = []
    f = synthetic.blobs(seed=seed, noise=1.5 * seed)
    cases.append((f, _blob_truth(f)))
    cases.append(_near_scene(seed))
    for frame, truth in cases:
        found = measure_objects(frame.left, frame.right, frame.rig)
        assert len(found) == len(truth) and found.reason == ""
        for o, (z, size) in zip(found, truth, strict=False):
            assert abs(o.distance / z - 1) <= 0.01, (o, z)
            assert abs(o.width / size - 1) <= 0.03, (o, size)
            assert abs(o.height / size - 1) <= 0.03, (o, size)
            assert 0 < o.sigma < 0.05 * z
            x, y, w, h = o.bbox
            assert x <= o.centroid_left[0] <= x + w and y <= o.centroid_left[1] <= y + h


def test_dense_median_alternative_where_the_matcher_finds_texture():
    f = synthetic.blobs()
    found = measure_objects(f.left, f.right, f.rig)
    dense = [o for o in found if np.isfinite(o.dense_distance)]
    assert dense, "the matcher found no pixel inside any blob"
    for o in dense:
        assert abs(o.dense_distance / o.distance - 1) < 0.05
    none = measure_objects(f.left, f.right, f.rig, dense=False)
    assert all(np.isnan(o.dense_disparity) for o in none)
    assert [round(o.distance, 6) for o in none] == [round(o.distance, 6) for o in found]


def test_resize_keeps_full_resolution_units():
    f = synthetic.blobs()
    found = measure_objects(f.left, f.right, f.rig, scale=0.5)
    for o, (z, size) in zip(found, _blob_truth(f), strict=False):
        assert abs(o.distance / z - 1) <= 0.02
        assert abs(o.width / size - 1) <= 0.05


def test_bgr_input_gives_the_same_numbers():
    f = synthetic.blobs()
    a = measure_objects(f.left_bgr, f.right_bgr, f.rig)
    b = measure_objects(f.left, f.right, f.rig)
    assert [round(o.distance, 3) for o in a] == [round(o.distance, 3) for o in b]


def test_no_blob_is_an_empty_result_that_says_so():
    rig = synthetic.seed000_rig()
    dark = np.full((240, 320), 15, np.uint8)
    res = measure_objects(dark, dark, rig)
    assert isinstance(res, ObjectMeasurements) and len(res) == 0
    assert "no blob" in res.reason


def test_blob_only_in_one_image_is_unmatched():
    f = synthetic.blobs()
    blank = np.full_like(f.right, 15)
    res = measure_objects(f.left, blank, f.rig)
    assert len(res) == 0 and "right" in res.reason and len(res.unmatched_left) == 4


def test_blobs_on_different_rows_are_not_matched():
    f = synthetic.blobs()
    shifted = np.roll(f.right, 12, axis=0)  # a badly rectified pair
    res = measure_objects(f.left, shifted, f.rig)
    assert len(res) == 0 and "partner" in res.reason
    assert len(res.unmatched_left) == 4 and len(res.unmatched_right) == 4


def test_noise_alone_is_no_object():
    rng = np.random.default_rng(3)
    rig = synthetic.seed000_rig()
    noise = rng.normal(20, 2, (240, 320)).clip(0, 255).astype(np.uint8)
    assert detect_blobs(noise) == []


def test_picture(tmp_path):
    f = synthetic.blobs()
    res = measure_objects(f.left, f.right, f.rig)
    img = draw_objects(f.left, res)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    from stereors.measure.objects import save_objects_picture

    assert save_objects_picture(tmp_path / "o.png", f.left, res).stat().st_size > 0


F = synthetic.blobs()
L, R, RIG = F.left, F.right, F.rig


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "needle"),
    [
        ((L.astype(np.float32), R, RIG), {}, TypeError, "left"),
        ((L, R.tolist(), RIG), {}, TypeError, "right"),
        ((L, R[:, :10], RIG), {}, ValueError, "same shape"),
        ((L[:100], R[:100], RIG), {}, ValueError, "rig's size"),
        ((L, R, None), {}, TypeError, "rig"),
        ((L, R, RIG), {"scale": 2.0}, ValueError, "scale"),
        ((L, R, RIG), {"scale": 0}, ValueError, "scale"),
        ((L, R, RIG), {"median": 4}, ValueError, "median"),
        ((L, R, RIG), {"threshold": "mean"}, ValueError, "threshold"),
        ((L, R, RIG), {"threshold": 300}, ValueError, "threshold"),
        ((L, R, RIG), {"threshold": 1.5}, TypeError, "threshold"),
        ((L, R, RIG), {"morphology": -1}, ValueError, "morphology"),
        ((L, R, RIG), {"min_area": 0}, ValueError, "min_area"),
        ((L, R, RIG), {"row_tolerance": -1.0}, ValueError, "row_tolerance"),
        ((L, R, RIG), {"min_distance": 0}, ValueError, "min_distance"),
        ((L, R, RIG), {"dense": 1}, TypeError, "dense"),
        ((np.zeros((240, 320, 2), np.uint8), R, RIG), {}, TypeError, "left"),
    ],
)
def test_bad_input(args, kwargs, exc, needle):
    with pytest.raises(exc, match=needle):
        measure_objects(*args, **kwargs)
