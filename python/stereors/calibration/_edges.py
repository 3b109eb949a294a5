"""Chessboard corners refined from the edges between them rather than from the corner alone.

``cv2.cornerSubPix`` solves for the point every image gradient in a small window points
away from; near the X-junction the sampled gradients are mixed and off the edge lines, and on
a board seen small the window cannot grow past the next corner, so its error is mostly
systematic (about 0.07 px on anti-aliased 320x240 boards, whatever the noise). Here each
corner is instead the crossing of the two board lines through it: every line is located,
away from the junctions, by sub-pixel edge points on the segments on either side of the
corner (the moment-preserving step position of Tabatabai and Mitchell, "Edge location to
sub-pixel values in digital imagery", which a symmetric or asymmetric blur leaves unbiased),
and fitted by a parabola in the line's own frame, which absorbs the bending that lens
distortion gives a line over a few squares.
"""

from __future__ import annotations

import cv2
import numpy as np

# Part of each segment between two corners whose edge points are used: the ends are left
# out, where the edge runs into the blur of the junction.
_SEGMENT_SPAN = (0.2, 0.8)
# The outer segment (from the last corner to the edge of the checks) is one square long; its
# far end meets the white margin.
_OUTER_SPAN = (0.2, 0.65)
# Half-length of each edge profile as a fraction of the corner spacing: long enough to hold
# the blurred step and a plateau on each side, short of the parallel edges one square away.
_PROFILE_HALF = 0.4
_PROFILE_STEP = 0.25  # pixels between profile samples
_SEGMENTS_EACH_SIDE = 5  # segments on each side of a corner used to locate its lines
_MIN_SPACING = 6.0  # pixels: closer corners leave no edge between them to measure


def _edge_offsets(image: np.ndarray, mids: np.ndarray, normals: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance along ``normals`` from each of ``mids`` to the step edge it lies on.

    The profile across the edge is normalised by its two plateaus (the outer quarters) to
    rise from 0 to 1; its integral over [-L, L] is then L - s0 for a step at s0, for any
    blur that keeps the step inside the profile. NaN where the plateaus differ too little.
    """
    n = mids.shape[0]
    count = int(np.ceil(2 * float(half.max()) / _PROFILE_STEP)) + 1
    unit = np.linspace(-1.0, 1.0, count)
    s = unit[None, :] * half[:, None]  # (n, count) pixels
    xs = (mids[:, 0:1] + s * normals[:, 0:1]).astype(np.float32)
    ys = (mids[:, 1:2] + s * normals[:, 1:2]).astype(np.float32)
    prof = cv2.remap(image, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float64)
    quarter = max(2, count // 4)
    lo = prof[:, :quarter].mean(axis=1)
    hi = prof[:, -quarter:].mean(axis=1)
    contrast = hi - lo
    ok = np.abs(contrast) > 8.0
    q = (prof - lo[:, None]) / np.where(ok, contrast, 1.0)[:, None]
    area = np.trapezoid(q, unit, axis=1) * half  # integral over s
    out = half - area
    out[~ok] = np.nan
    return out.reshape(n)


def _line_points(image: np.ndarray, grid: np.ndarray, spacing: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each line of corners (rows of ``grid``, (lines, k, 2)), the edge points on each of
    its k + 1 segments (the k - 1 between corners and one beyond each end): a list of
    (points (m, 2), segment index (m,)) per line."""
    lines, k, _ = grid.shape
    ends = np.concatenate(
        [2 * grid[:, :1] - grid[:, 1:2], grid, 2 * grid[:, -1:] - grid[:, -2:-1]], axis=1
    )  # (lines, k + 2, 2): the outer ends extrapolated one square
    centres = 0.5 * (ends[:, 1:] + ends[:, :-1])  # (lines, k + 1, 2) segment midpoints
    # How far the parallel lines are: a profile across a foreshortened board must stop
    # short of the next line, whose edge has the opposite polarity on every other segment.
    gaps = np.linalg.norm(np.diff(centres, axis=0), axis=2)  # (lines - 1, k + 1)
    apart = np.minimum(np.vstack([gaps[:1], gaps]), np.vstack([gaps, gaps[-1:]]))
    step = max(0.5, _PROFILE_STEP * 2)
    mids, normals, halves, owner, segment = [], [], [], [], []
    for li in range(lines):
        for si in range(k + 1):
            a, b = ends[li, si], ends[li, si + 1]
            d = b - a
            length = float(np.hypot(*d))
            if length < _MIN_SPACING:
                continue
            lo, hi = _OUTER_SPAN if si in (0, k) else _SEGMENT_SPAN
            if si == 0:  # the outer segment runs from the board's edge (a) to the first corner (b)
                lo, hi = 1 - hi, 1 - lo
            count = max(2, int(length * (hi - lo) / step))
            t = np.linspace(lo, hi, count)
            mids.append(a[None, :] + t[:, None] * d[None, :])
            normals.append(np.repeat([[-d[1] / length, d[0] / length]], count, axis=0))
            halves.append(np.full(count, _PROFILE_HALF * min(length, float(apart[li, si]), spacing)))
            owner.append(np.full(count, li))
            segment.append(np.full(count, si))
    if not mids:
        return [(np.zeros((0, 2)), np.zeros(0, int)) for _ in range(lines)]
    m, nv, hv = np.concatenate(mids), np.concatenate(normals), np.concatenate(halves)
    own, seg = np.concatenate(owner), np.concatenate(segment)
    off = _edge_offsets(image, m, nv, hv)
    good = np.isfinite(off) & (np.abs(off) < 0.5 * hv)
    pts = m + off[:, None] * nv
    return [(pts[good & (own == li)], seg[good & (own == li)]) for li in range(lines)]


def _local_lines(
    points: np.ndarray, segments: np.ndarray, origins: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """For each corner k of one board line (``origins`` (k, 2), unit ``directions`` (k, 2)),
    the parabola v = c0 + c1 u + c2 u^2 in its frame through the edge points of the segments
    nearest it (segment i ends at corner i): coefficients (k, 3), lowest power first, and
    whether the fit holds (enough points, on both sides of the corner)."""
    k = origins.shape[0]
    index = np.arange(k)[:, None]
    near = (segments[None, :] >= index + 1 - _SEGMENTS_EACH_SIDE) & (segments[None, :] <= index + _SEGMENTS_EACH_SIDE)
    normals = np.stack([-directions[:, 1], directions[:, 0]], axis=1)
    rel = points[None, :, :] - origins[:, None, :]  # (k, m, 2)
    u = np.einsum("kmc,kc->km", rel, directions)
    v = np.einsum("kmc,kc->km", rel, normals)
    big = np.inf
    ok = (near.sum(axis=1) >= 8) & (np.where(near, u, big).min(axis=1, initial=big) <= -1.0)
    ok &= np.where(near, u, -big).max(axis=1, initial=-big) >= 1.0  # else the crossing is extrapolated
    # Least squares by the normal equations in a scaled abscissa (u / scale stays near 1, so
    # the 3x3 system is well conditioned); rows outside the segments weigh nothing.
    scale = np.maximum(np.sqrt(np.where(near, u * u, 0.0).sum(axis=1) / np.maximum(near.sum(axis=1), 1)), 1.0)
    w = near.astype(np.float64)
    t = u / scale[:, None]
    powers = np.stack([np.ones_like(t), t, t * t], axis=2)  # (k, m, 3)
    normal_matrix = np.einsum("km,kmi,kmj->kij", w, powers, powers)
    rhs = np.einsum("km,kmi,km->ki", w, powers, v)
    normal_matrix[~ok] = np.eye(3)
    coef = np.linalg.solve(normal_matrix, rhs[:, :, None])[:, :, 0]
    coef /= np.stack([np.ones(k), scale, scale * scale], axis=1)
    return coef, ok


def _crossings(origins: np.ndarray, a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The points near ``origins`` (n, 2) on both parabolas of each: ``a`` and ``b`` are
    (coefficients (n, 3), unit directions (n, 2)). Newton on the two frame equations; NaN
    where the two lines do not cross."""
    p = origins.copy()
    frames = []
    for coef, direction in (a, b):
        frames.append((coef, direction, np.stack([-direction[:, 1], direction[:, 0]], axis=1)))
    for _ in range(8):
        res = np.empty((p.shape[0], 2))
        jac = np.empty((p.shape[0], 2, 2))
        rel = p - origins
        for row, (coef, direction, normal) in enumerate(frames):
            u = np.einsum("nc,nc->n", rel, direction)
            v = np.einsum("nc,nc->n", rel, normal)
            res[:, row] = v - (coef[:, 0] + u * (coef[:, 1] + u * coef[:, 2]))
            jac[:, row] = normal - (coef[:, 1] + 2 * u * coef[:, 2])[:, None] * direction
        det = jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            dx = (-res[:, 0] * jac[:, 1, 1] + res[:, 1] * jac[:, 0, 1]) / det
            dy = (-res[:, 1] * jac[:, 0, 0] + res[:, 0] * jac[:, 1, 0]) / det
        step = np.stack([dx, dy], axis=1)
        p = np.where((det != 0)[:, None], p + step, np.nan)
        if not np.any(np.hypot(dx, dy) >= 1e-6):
            break
    return p


def refine_from_edges(image: np.ndarray, corners: np.ndarray, pattern: tuple[int, int]) -> np.ndarray:
    """``corners`` ((cols * rows, 2) pixels, row by row) moved to the crossings of the board
    lines located from the edges between them; a corner whose lines cannot be located, or
    whose crossing lies more than a pixel from where it was, is left as it was."""
    cols, rows = pattern
    grid = corners.reshape(rows, cols, 2).astype(np.float64)
    spacing_along = np.linalg.norm(np.diff(grid, axis=1), axis=2)
    spacing_across = np.linalg.norm(np.diff(grid, axis=0), axis=2)
    spacing = float(np.median(np.concatenate([spacing_along.ravel(), spacing_across.ravel()])))
    if spacing < 2 * _MIN_SPACING:
        return corners
    img = np.ascontiguousarray(image, dtype=np.float32)
    across_rows = _line_points(img, grid, spacing)  # lines of constant row
    down_cols = _line_points(img, grid.transpose(1, 0, 2), spacing)  # lines of constant column

    def unit(d: np.ndarray) -> np.ndarray:
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    # Each corner's line directions from its neighbours (one-sided at the board's border).
    right, left = np.minimum(np.arange(cols) + 1, cols - 1), np.maximum(np.arange(cols) - 1, 0)
    below, above = np.minimum(np.arange(rows) + 1, rows - 1), np.maximum(np.arange(rows) - 1, 0)
    h_dir = unit(grid[:, right] - grid[:, left])  # (rows, cols, 2)
    v_dir = unit(grid[below] - grid[above])
    h_coef, h_ok = np.zeros((rows, cols, 3)), np.zeros((rows, cols), bool)
    v_coef, v_ok = np.zeros((rows, cols, 3)), np.zeros((rows, cols), bool)
    for j in range(rows):
        h_coef[j], h_ok[j] = _local_lines(*across_rows[j], grid[j], h_dir[j])
    for i in range(cols):
        v_coef[:, i], v_ok[:, i] = _local_lines(*down_cols[i], grid[:, i], v_dir[:, i])
    flat = grid.reshape(-1, 2)
    p = _crossings(flat, (h_coef.reshape(-1, 3), h_dir.reshape(-1, 2)), (v_coef.reshape(-1, 3), v_dir.reshape(-1, 2)))
    moved = (h_ok & v_ok).reshape(-1) & np.all(np.isfinite(p), axis=1)
    moved &= np.hypot(*(np.where(moved[:, None], p, flat) - flat).T) < 1.0
    out = np.where(moved[:, None], p, flat)
    return out.reshape(-1, 2).astype(corners.dtype)
