"""The mapping kernels (Rust) against their numpy references, plus metamorphic properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference_maps as ref
from stereors import _core
from stereors.kernels.smoothing import wls_filter


@st.composite
def disparity_and_guide(draw):
    h = draw(st.integers(1, 7))
    w = draw(st.integers(1, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    d = rng.uniform(0, 40, (h, w)).astype(np.float32)
    d[rng.random((h, w)) < draw(st.floats(0, 0.6))] = np.nan
    g = rng.integers(0, 256, (h, w), dtype=np.uint8)
    return d, g


@given(disparity_and_guide(), st.floats(0.5, 500), st.floats(0.5, 50), st.integers(1, 3), st.floats(0.1, 1.0))
def test_wls_matches_reference(dg, lam, sigma, iterations, attenuation):
    d, g = dg
    got = wls_filter(d, g, lam=lam, sigma_color=sigma, iterations=iterations, attenuation=attenuation)
    want = ref.wls_filter(d, g, lam, sigma, iterations, attenuation)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got[~np.isnan(got)], want[~np.isnan(want)], rtol=1e-4, atol=1e-3)


def test_wls_keeps_a_constant_map_and_stops_at_guide_edges():
    d = np.full((30, 40), 12.0, np.float32)
    d[::3, ::5] = np.nan
    g = (np.arange(40)[None] * 2 + np.arange(30)[:, None]).astype(np.uint8)  # smooth: holes fill
    np.testing.assert_allclose(wls_filter(d, g), 12.0, atol=1e-3)
    # A guide of strong texture isolates each hole: it stays invalid rather than guessed.
    noisy = np.random.default_rng(0).integers(0, 256, d.shape, dtype=np.uint8)
    out = wls_filter(d, noisy)
    np.testing.assert_allclose(out[np.isfinite(out)], 12.0, atol=1e-3)
    # Two plateaus split by a guide edge: the filled values stay on their own side.
    d2 = np.where(np.arange(40) < 20, 10.0, 30.0).astype(np.float32)[None].repeat(30, 0)
    d2[:, 15:25] = np.nan
    g2 = np.where(np.arange(40) < 20, 50, 200).astype(np.uint8)[None].repeat(30, 0)
    out = wls_filter(d2, g2)
    assert np.all(np.abs(out[:, 15:20] - 10) < 0.5) and np.all(np.abs(out[:, 20:25] - 30) < 0.5)


@pytest.mark.parametrize("lam", [1e17, 1e30, 1e300])
def test_wls_with_a_huge_lambda_converges_to_the_mean_instead_of_nan(lam):
    # On a flat guide every weight is lam: each row pass leaves the row's confidence-weighted
    # mean, each column pass the image's, so the output is the mean of the valid input.
    rng = np.random.default_rng(3)
    d = rng.uniform(1, 40, (24, 31)).astype(np.float32)
    d[rng.random(d.shape) < 0.3] = np.nan
    out = wls_filter(d, np.full(d.shape, 90, np.uint8), lam=lam)
    np.testing.assert_allclose(out, np.nanmean(d.astype(np.float64)), rtol=1e-5)
    # On a textured guide the weights span 1e-74..1: still a finite answer where a valid
    # disparity reaches, never NaN from the solver.
    g = rng.integers(0, 256, d.shape, dtype=np.uint8)
    out = wls_filter(d, g, lam=lam)
    assert np.isfinite(out[np.isfinite(d)]).all()
    assert np.nanmin(out) >= np.nanmin(d) - 1e-3 and np.nanmax(out) <= np.nanmax(d) + 1e-3


@st.composite
def plane_points(draw):
    n = draw(st.integers(20, 120))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    u = rng.uniform(0, 320, n)
    v = rng.uniform(120, 240, n)
    slope = draw(st.floats(0.05, 0.4))
    d = slope * (v - 100) + rng.normal(0, 0.1, n)
    out = rng.random(n) < draw(st.floats(0, 0.4))
    d[out] += rng.uniform(3, 20, out.sum())
    return np.stack([u, v, d], axis=1)


@given(plane_points(), st.integers(1, 40), st.floats(0.2, 2.0), st.integers(0, 2**64 - 1))
def test_ransac_matches_reference(pts, iterations, threshold, seed):
    min_slope = 0.01
    try:
        want = ref.ransac_plane(pts, iterations, threshold, seed, min_slope)
    except AssertionError:
        with pytest.raises(ValueError):
            _core.fit_plane_ransac(pts, iterations, threshold, seed, min_slope)
        return
    normal, offset, ratio, mask = _core.fit_plane_ransac(pts, iterations, threshold, seed, min_slope)
    np.testing.assert_allclose(normal, want[0], atol=1e-7)
    assert math.isclose(offset, want[1], rel_tol=1e-7, abs_tol=1e-6)
    assert math.isclose(ratio, want[2], abs_tol=2.0 / len(pts))
    assert mask.dtype == np.bool_ and mask.shape == (len(pts),)


@given(plane_points())
def test_lsq_plane_matches_eigh_and_ignores_order(pts):
    normal, offset = _core.fit_plane_lsq(pts)
    want_n, want_o = ref.plane_lsq(pts)
    np.testing.assert_allclose(normal, want_n, atol=1e-8)
    assert math.isclose(offset, want_o, rel_tol=1e-8, abs_tol=1e-8)
    perm = np.random.default_rng(0).permutation(len(pts))
    np.testing.assert_allclose(_core.fit_plane_lsq(pts[perm])[0], normal, atol=1e-9)


@given(disparity_and_guide(), st.floats(-2, 2), st.floats(0, 5), st.floats(0.1, 0.5))
def test_classify_matches_reference(dg, low, span, slope):
    d, _ = dg
    n = np.array([0.0, -slope, 1.0])
    n /= np.linalg.norm(n)
    off = -3.0 / np.linalg.norm([0.0, -slope, 1.0])
    got = _core.classify_disparity(d, n.tolist(), off, low, low + span)
    np.testing.assert_array_equal(got, ref.classify(d, n, off, low, low + span))


@st.composite
def scans_inside(draw):
    rows, cols = draw(st.integers(5, 30)), draw(st.integers(5, 30))
    res = draw(st.sampled_from([0.05, 0.1, 0.25]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    s, n = draw(st.integers(1, 3)), draw(st.integers(1, 12))
    origin = (-cols * res / 2, -rows * res / 3)
    poses = np.stack(
        [
            rng.uniform(origin[0] + res, origin[0] + (cols - 1) * res, s),
            rng.uniform(origin[1] + res, origin[1] + (rows - 1) * res, s),
            rng.uniform(-math.pi, math.pi, s),
        ],
        axis=1,
    )
    angles = rng.uniform(-math.pi, math.pi, n)
    # Ranges that keep every beam end inside the grid (the reference does no clipping).
    ranges = np.empty((s, n))
    for k in range(s):
        for b in range(n):
            a = poses[k, 2] + angles[b]
            limit = []
            for comp, lo, hi in (
                (math.cos(a), origin[0], origin[0] + cols * res),
                (math.sin(a), origin[1], origin[1] + rows * res),
            ):
                p = poses[k, 0] if lo == origin[0] else poses[k, 1]
                if comp > 1e-9:
                    limit.append((hi - p) / comp)
                elif comp < -1e-9:
                    limit.append((lo - p) / comp)
            ranges[k, b] = rng.uniform(0.01, 0.98) * min(limit)
    ranges[rng.random((s, n)) < 0.1] = np.nan
    return (rows, cols), origin, res, angles, ranges, poses


@given(scans_inside(), st.floats(0.1, 2.0), st.floats(-2.0, -0.1))
def test_integrate_scans_matches_reference(case, hit, miss):
    shape, origin, res, angles, ranges, poses = case
    max_range = float(np.nanmax(ranges)) + 1.0 if np.isfinite(ranges).any() else 1.0
    got = _core.integrate_scans(
        np.zeros(shape, np.float32), origin, res, angles, ranges, poses, max_range, hit, miss, -2.0, 3.5
    )
    want = ref.integrate_scans(
        shape, origin, res, angles, ranges, poses, max_range, np.float32(hit), np.float32(miss), -2.0, 3.5
    )
    np.testing.assert_allclose(got, want, atol=1e-5)
    np.testing.assert_array_equal(_core.log_odds_to_occupancy(got), ref.log_odds_to_occupancy(got))


def test_integration_clamps_and_clipped_beams_stay_inside():
    l = np.zeros((3, 40), np.float32)
    poses = np.tile([[0.05, 0.15, 0.0]], (20, 1))
    out = _core.integrate_scans(
        l, (0.0, 0.0), 0.1, np.array([0.0]), np.full((20, 1), 2.05), poses, 10.0, 0.85, -0.4, -2.0, 3.5
    )
    assert out[1, 20] == pytest.approx(3.5) and out[1, 5] == pytest.approx(-2.0)
    # A beam far beyond the grid frees its row up to the edge and marks nothing occupied.
    far = _core.integrate_scans(
        l, (0.0, 0.0), 0.1, np.array([0.0]), np.array([[1e4]]), poses[:1], 2e4, 0.85, -0.4, -2.0, 3.5
    )
    assert (far[1] < 0).all() and (far[0] == 0).all() and (far[2] == 0).all()


@st.composite
def labelled_disparity(draw):
    h, w = draw(st.integers(2, 16)), draw(st.integers(2, 16))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    d = rng.uniform(1, 40, (h, w)).astype(np.float32)
    d[rng.random((h, w)) < 0.1] = np.nan
    labels = rng.integers(0, 4, (h, w)).astype(np.uint8)
    return d, labels


@given(labelled_disparity(), st.floats(0, 0.3), st.integers(1, 3))
def test_stereo_grid_matches_reference(dl, pitch, min_points):
    d, labels = dl
    h, w = d.shape
    c, s = math.cos(pitch), math.sin(pitch)
    # camera (x right, y down, z forward), tilted down by pitch -> robot (x fwd, y left, z up)
    rot = np.array([[0.0, s, c], [-1.0, 0.0, 0.0], [0.0, -c, s]])
    t = [0.0, 0.0, 0.4]
    args = (100.0, 0.1, (w - 1) / 2, (h - 1) / 2)
    got = _core.stereo_grid(
        d, labels, args, rot.tolist(), t, (0.05, 1.5), 4.0, (0.0, -2.0), 0.1, (40, 45), min_points, False
    )
    want = ref.stereo_grid(d, labels, *args, rot, t, 0.05, 1.5, 4.0, (0.0, -2.0), 0.1, (40, 45), min_points)
    np.testing.assert_array_equal(got, want)


@given(labelled_disparity(), st.floats(0, 0.3), st.integers(1, 3), st.sampled_from([(0.0, 0.0), (-0.7, 2.3)]))
def test_stereo_grid_free_rays_match_reference(dl, pitch, min_points, camera):
    # Each ground pixel's line from the camera is walked once per distinct pair of end
    # cells; the grid must be that of every line walked. A camera outside the grid clips the
    # lines' starts to different cells.
    d, labels = dl
    h, w = d.shape
    c, s = math.cos(pitch), math.sin(pitch)
    rot = np.array([[0.0, s, c], [-1.0, 0.0, 0.0], [0.0, -c, s]])
    t = [camera[0], camera[1], 0.4]
    args = (60.0, 0.1, (w - 1) / 2, (h - 1) / 2)
    got = _core.stereo_grid(
        d, labels, args, rot.tolist(), t, (0.05, 1.5), 4.0, (-0.5, -2.0), 0.1, (40, 45), min_points, True
    )
    occupied = ref.stereo_grid(d, labels, *args, rot, t, 0.05, 1.5, 4.0, (-0.5, -2.0), 0.1, (40, 45), min_points)
    free = ref.stereo_free_cells(d, labels, *args, rot.tolist(), t, 4.0, (-0.5, -2.0), 0.1, (40, 45))
    want = np.where(occupied == 100, np.int8(100), np.where(free, np.int8(0), np.int8(-1)))
    np.testing.assert_array_equal(got, want)
    if camera == (0.0, 0.0) and (labels == 1).any():
        assert (got == 0).any() or not np.isfinite(d[labels == 1]).any()


@given(st.integers(1, 20), st.integers(1, 20), st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_grid_kth_smallest_matches_reference(h, w, seed, k):
    rng = np.random.default_rng(seed)
    v = rng.uniform(0, 5, (h, w)).astype(np.float32)
    v[rng.random((h, w)) < 0.2] = np.nan
    rows, cols = rng.integers(1, h + 1), rng.integers(1, w + 1)
    got = _core.grid_kth_smallest(v, int(rows), int(cols), k)
    np.testing.assert_array_equal(got, ref.grid_kth_smallest(v, int(rows), int(cols), k))


@given(st.integers(1, 6), st.integers(1, 6), st.integers(1, 5), st.integers(0, 2**32 - 1))
def test_integrating_observations_matches_reference(h, w, n, seed):
    from stereors import OccupancyGrid

    rng = np.random.default_rng(seed)
    grids = [OccupancyGrid(rng.choice(np.array([-1, 0, 30, 50, 70, 100], np.int8), (h, w)), 0.05) for _ in range(n)]
    l = np.zeros((h, w))
    for g in grids:
        l = np.where(
            g.data > 50, l + np.float32(0.85), np.where((g.data >= 0) & (g.data < 50), l + np.float32(-1.5), l)
        )
        l = np.clip(l, -2.0, 3.5).astype(np.float32)
    got = OccupancyGrid.from_observations(grids)
    np.testing.assert_array_equal(got.data, ref.log_odds_to_occupancy(l))


@given(disparity_and_guide(), st.floats(0, 3), st.booleans())
def test_left_right_check_matches_reference(dg, tol, negative):
    from stereors.matching import left_right_check

    dl, _ = dg
    dl = (dl / 4 - (5 if negative else 0)).astype(np.float32)
    rng = np.random.default_rng(int(np.nansum(dl) * 1000) % 2**32)
    dr = (dl + rng.choice(np.array([0.0, 0.4, 2.0], np.float32), dl.shape)).astype(np.float32)
    dr[rng.random(dl.shape) < 0.2] = np.nan
    got = left_right_check(dl, dr, tol)
    np.testing.assert_array_equal(got, ref.left_right_check(dl, dr, tol))
