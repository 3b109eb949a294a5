"""stereors.measure.gap on the synthetic gap ("Stereo vision in modular robots"): acceptance figures
against the renderer's truth, honest "not found" results and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import stereors
from stereors import synthetic
from stereors.measure.gap import draw_gap, measure_gap

WIDTHS = (0.11, 0.22, 0.33, 0.44, 0.55)
NEAR_EDGES = (0.27, 0.38, 0.5)
SEEDS = (0, 1)


@pytest.fixture(scope="module")
def sweep():
    out = []
    for ne in NEAR_EDGES:
        for w in WIDTHS:
            for seed in SEEDS:
                f = synthetic.gap(w, ne, seed=seed)
                out.append((w, ne, seed, f, measure_gap(f.left, f.right, f.rig)))
    return out


def test_edge_found_and_class_correct_over_widths_and_distances(sweep):
    found = [m.found for *_, m in sweep]
    correct = [m.found and math.isclose(m.width_class, w, abs_tol=1e-9) for w, _, _, _, m in sweep]
    assert np.mean(found) >= 0.95
    assert np.mean(correct) >= 0.97


def test_widths_before_quantisation(sweep):
    err = np.array([m.width - w for w, _, _, _, m in sweep if m.found])
    # Measured with the sub-pixel refinement: all within 1.5 cm (without it, up to 3 cm:
    # the matcher's pull towards whole pixels on the far wall of the widest gaps).
    assert np.max(np.abs(err)) <= 0.02


def test_without_subpixel_refinement_the_far_wall_bias_shows():
    f = synthetic.gap(0.44, 0.5, seed=0)
    plain = measure_gap(f.left, f.right, f.rig, subpixel=False)
    refined = measure_gap(f.left, f.right, f.rig)
    assert plain.found and refined.found
    assert abs(refined.width - 0.44) < abs(plain.width - 0.44)


def test_chosen_line_is_the_near_edge(sweep):
    for w, ne, seed, f, m in sweep:
        x1, y1, x2, y2 = m.frames[0].line
        assert abs((y1 + y2) / 2 - f.truth["near_edge_row"]) <= 2.5, (w, ne, seed)


def test_near_range_matches_truth_at_the_line_columns(sweep):
    for w, ne, seed, f, m in sweep:
        fr = m.frames[0]
        x, y = fr.near_point
        cam = f.camera
        # The true near edge seen through the line's middle column: ray meets the edge line.
        ray = cam.rotation @ np.array([(x - f.rig.cx) / f.rig.focal_px, (y - f.rig.cy) / f.rig.focal_px, 1.0])
        t = (ne - cam.left_origin[0]) / ray[0]
        true_range = float(np.linalg.norm(t * ray))
        assert abs(fr.near_range - true_range) <= 0.03 * true_range, (w, ne, seed)


def test_several_frames_average_with_a_spread():
    frames = [synthetic.gap(0.33, 0.38, seed=s) for s in range(3)]
    m = measure_gap(frames[0].left, frames[0].right, frames[0].rig, frames=[(f.left, f.right) for f in frames[1:]])
    assert m.found and len(m.frames) == 3
    assert m.width_class == pytest.approx(0.33)
    assert m.confidence == 1.0
    assert 0.0 <= m.spread < 0.02
    assert m.width == pytest.approx(np.median([fr.width for fr in m.frames]))


def test_no_quantisation():
    f = synthetic.gap(0.22, 0.3)
    m = measure_gap(f.left, f.right, f.rig, module=None)
    assert m.found and math.isnan(m.width_class) and m.modules == 0


@pytest.mark.parametrize("scene", ["wall", "blank", "noise"])
def test_no_edge_says_not_found(scene):
    rig = synthetic.gap().rig
    if scene == "wall":
        f = synthetic.plane_at(1.0, rig=rig)
        left, right = f.left, f.right
    elif scene == "blank":
        left = right = np.full((240, 320), 128, np.uint8)
    else:
        rng = np.random.default_rng(0)
        left = rng.integers(0, 256, (240, 320), dtype=np.uint8)
        right = rng.integers(0, 256, (240, 320), dtype=np.uint8)
    m = measure_gap(left, right, rig)
    assert not m.found and m.reason
    assert math.isnan(m.width) and math.isnan(m.width_class)


def test_picture_marks_line_and_points(tmp_path):
    f = synthetic.gap(0.22, 0.3)
    m = measure_gap(f.left, f.right, f.rig)
    img = draw_gap(f.left, m)
    assert img.shape == (480, 640, 3)
    x1, y1, x2, y2 = m.frames[0].line
    assert tuple(img[y1 * 2, (x1 + x2)]) != tuple(np.repeat(f.left[y1, (x1 + x2) // 2], 3))
    from stereors.measure.gap import save_gap_picture

    path = save_gap_picture(tmp_path / "g.png", f.left, m)
    assert path.stat().st_size > 0 and not list(tmp_path.glob(".*.tmp"))


def test_matcher_is_a_parameter():
    f = synthetic.gap(0.22, 0.3)
    calls = []

    def truth_matcher(left, right):
        calls.append(left.shape)
        return np.nan_to_num(f.disparity, nan=0.0)

    m = measure_gap(f.left, f.right, f.rig, matcher=truth_matcher)
    assert calls and m.found and abs(m.width - 0.22) < 0.01


F = synthetic.gap(0.22, 0.3)
L, R, RIG = F.left, F.right, F.rig


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "needle"),
    [
        ((L.astype(np.float32), R, RIG), {}, TypeError, "left"),
        ((L, R[:, :100], RIG), {}, ValueError, "same shape"),
        ((L[:100], R[:100], RIG), {}, ValueError, "rig's size"),
        ((L, R, "rig"), {}, TypeError, "rig"),
        ((L, R, RIG), {"module": -0.11}, ValueError, "module"),
        ((L, R, RIG), {"max_angle_deg": 60}, ValueError, "max_angle_deg"),
        ((L, R, RIG), {"frames": "abc"}, TypeError, "frames"),
        ((L, R, RIG), {"frames": [(L,)]}, TypeError, "frames"),
        ((L, R, RIG), {"frames": [(L[:100], R[:100])]}, ValueError, "rig's size"),
        ((L, R, RIG), {"frames": [(L, R[:, :50])]}, ValueError, "same shape"),
        ((L, R, RIG), {"matcher": "nope"}, ValueError, "matcher"),
        ((L, R, RIG), {"matcher": 3}, TypeError, "matcher"),
        ((L, R, RIG), {"kernel": 5}, TypeError, "kernel"),
        ((L, R, RIG), {"depth_tolerance": 0}, ValueError, "depth_tolerance"),
        ((L, R, RIG), {"subpixel": "yes"}, TypeError, "subpixel"),
    ],
)
def test_bad_input(args, kwargs, exc, needle):
    with pytest.raises(exc, match=needle):
        measure_gap(*args, **kwargs)


def test_matcher_returning_wrong_shape_is_an_error():
    with pytest.raises(ValueError, match="shape"):
        measure_gap(L, R, RIG, matcher=lambda a, b: np.zeros((3, 3), np.float32))


def test_public_names():
    assert stereors.measure_gap is measure_gap


@pytest.mark.parametrize(("width", "near_edge"), [(0.11, 0.27), (0.33, 0.38), (0.55, 0.5)])
def test_sensor_noise_and_a_gain_difference(width, near_edge):
    f = synthetic.gap(width, near_edge, seed=3, noise=2.0, right_gain=1.1)
    m = measure_gap(f.left, f.right, f.rig)
    assert m.found and m.width_class == pytest.approx(width)
    assert abs(m.width - width) <= 0.02
