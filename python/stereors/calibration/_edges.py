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
_DEGREE = 2  # of the polynomial a line is fitted by in its own frame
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


def _local_line(
    points: np.ndarray, segments: np.ndarray, corner_index: int, origin: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Parabola v = c0 + c1 u + c2 u^2 in the frame (origin, direction) through the edge
    points of the segments nearest corner ``corner_index`` (segment i ends at corner i)."""
    near = (segments >= corner_index + 1 - _SEGMENTS_EACH_SIDE) & (segments <= corner_index + _SEGMENTS_EACH_SIDE)
    p = points[near]
    if p.shape[0] < 8:
        return None
    normal = np.array([-direction[1], direction[0]])
    u = (p - origin) @ direction
    v = (p - origin) @ normal
    if u.min() > -1.0 or u.max() < 1.0:
        return None  # points on one side only: the crossing would be extrapolated
    coef = np.polyfit(u, v, _DEGREE)
    return coef, direction, normal


def _crossing(origin: np.ndarray, a: tuple, b: tuple) -> np.ndarray | None:
    """The point near ``origin`` on both parabolas (Newton on the two frame equations)."""
    p = origin.copy()
    for _ in range(8):
        res, jac = np.zeros(2), np.zeros((2, 2))
        for row, (coef, direction, normal) in enumerate((a, b)):
            u, v = (p - origin) @ direction, (p - origin) @ normal
            res[row] = v - np.polyval(coef, u)
            jac[row] = normal - np.polyval(np.polyder(coef), u) * direction
        try:
            delta = np.linalg.solve(jac, -res)
        except np.linalg.LinAlgError:
            return None
        p = p + delta
        if float(np.hypot(*delta)) < 1e-6:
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
    out = grid.copy()
    for j in range(rows):
        for i in range(cols):
            c = grid[j, i]
            h_dir = grid[j, min(i + 1, cols - 1)] - grid[j, max(i - 1, 0)]
            v_dir = grid[min(j + 1, rows - 1), i] - grid[max(j - 1, 0), i]
            h = _local_line(*across_rows[j], i, c, h_dir / np.hypot(*h_dir))
            v = _local_line(*down_cols[i], j, c, v_dir / np.hypot(*v_dir))
            if h is None or v is None:
                continue
            p = _crossing(c, h, v)
            if p is not None and np.all(np.isfinite(p)) and float(np.hypot(*(p - c))) < 1.0:
                out[j, i] = p
    return out.reshape(-1, 2).astype(corners.dtype)
