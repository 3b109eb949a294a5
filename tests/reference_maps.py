"""Plain numpy versions of the mapping kernels (wls, plane, log_odds, stereo_grid, k-th
smallest), for the tests only; they share no code with the package.
"""

from __future__ import annotations

import math

import numpy as np

MASK64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15


def wls_line(f: np.ndarray, g: np.ndarray, lam: float, sigma: float) -> np.ndarray:
    """Solve (I + lam L) u = f on one line by a dense solve; L the weighted path Laplacian
    with weights exp(-|g_i - g_{i+1}| / sigma)."""
    n = f.size
    w = np.exp(-np.abs(np.diff(g.astype(np.float64))) / sigma)
    a = np.eye(n)
    for i in range(n - 1):
        a[i, i] += lam * w[i]
        a[i + 1, i + 1] += lam * w[i]
        a[i, i + 1] -= lam * w[i]
        a[i + 1, i] -= lam * w[i]
    return np.linalg.solve(a, f)


def wls_filter(
    d: np.ndarray, g: np.ndarray, lam: float, sigma: float, iterations: int, attenuation: float
) -> np.ndarray:
    """Rows then columns per iteration, lam *= attenuation after each; confidence-normalised;
    NaN where the smoothed confidence is below 1e-3."""
    valid = np.isfinite(d)
    a = np.where(valid, d, 0).astype(np.float64)
    c = valid.astype(np.float64)
    for _ in range(iterations):
        for img in (a, c):
            for y in range(img.shape[0]):
                img[y] = wls_line(img[y], g[y], lam, sigma)
            for x in range(img.shape[1]):
                img[:, x] = wls_line(img[:, x], g[:, x], lam, sigma)
        lam *= attenuation
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c >= 1e-3, a / c, np.nan)


def plane_lsq(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Normal = eigenvector of the smallest eigenvalue of the centred scatter, c >= 0."""
    mu = pts.mean(axis=0)
    q = pts - mu
    vals, vecs = np.linalg.eigh(q.T @ q)
    n = vecs[:, np.argmin(vals)]
    n = n / np.linalg.norm(n)
    if n[2] < 0:
        n = -n
    return n, float(n @ mu)


def splitmix(state: int) -> tuple[int, int]:
    state = (state + GOLDEN) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return state, z ^ (z >> 31)


def ransac_plane(pts: np.ndarray, iterations: int, threshold: float, seed: int, min_slope: float, refinements: int = 2):
    """Hypothesis k samples 3 indices from SplitMix64 seeded seed + k * GOLDEN; inliers by
    |disparity residual| <= threshold; planes with -b/c < min_slope or |c| < 1e-9 score 0; most
    inliers wins, lowest k on ties; then LSQ refits with inliers within threshold / 2."""
    n = len(pts)
    best = (0, None)
    for k in range(iterations):
        state = (seed + k * GOLDEN) & MASK64
        idx = []
        for _ in range(3):
            state, z = splitmix(state)
            idx.append(z % n)
        a, b, c = pts[idx]
        nrm = np.cross(b - a, c - a)
        length = np.linalg.norm(nrm)
        if not length > 1e-9 * max(np.linalg.norm(b - a) * np.linalg.norm(c - a), 1e-300):
            continue
        nrm = nrm / length
        if abs(nrm[2]) < 1e-9 or -nrm[1] / nrm[2] < min_slope:
            continue
        count = int((np.abs((pts @ nrm - nrm @ a) / nrm[2]) <= threshold).sum())
        if count > best[0]:
            best = (count, (nrm, float(nrm @ a)))
    assert best[1] is not None
    nrm, off = best[1]
    for r in range(refinements + 1):
        t = threshold if r == 0 else 0.5 * threshold
        inl = pts[np.abs((pts @ nrm - off) / nrm[2]) <= t]
        if len(inl) < 3:
            break
        nrm, off = plane_lsq(inl)
    ratio = float((np.abs((pts @ nrm - off) / nrm[2]) <= threshold).mean())
    return nrm, off, ratio


def classify(d: np.ndarray, normal, offset: float, low: float, high: float) -> np.ndarray:
    """0 invalid, 1 free (dd < low), 2 occupied (low <= dd <= high), 3 above high."""
    a, b, c = normal
    v, u = np.mgrid[0 : d.shape[0], 0 : d.shape[1]]
    dd = d - (offset - a * u - b * v) / c
    out = np.zeros(d.shape, np.uint8)
    fin = np.isfinite(d)
    out[fin & (dd < low)] = 1
    out[fin & (dd >= low) & (dd <= high)] = 2
    out[fin & (dd > high)] = 3
    return out


def bresenham(i0: int, j0: int, i1: int, j1: int) -> list[tuple[int, int]]:
    """All-octant integer Bresenham from (i0, j0) to (i1, j1), both included."""
    cells = []
    dj, di = abs(j1 - j0), -abs(i1 - i0)
    sj, si = (1 if j0 < j1 else -1), (1 if i0 < i1 else -1)
    err = dj + di
    i, j = i0, j0
    while True:
        cells.append((i, j))
        if (i, j) == (i1, j1):
            return cells
        e2 = 2 * err
        if e2 >= di:
            err += di
            j += sj
        if e2 <= dj:
            err += dj
            i += si


def integrate_scans(shape, origin, res, angles, ranges, poses, max_range, hit, miss, lo, hi):
    """Beams whose end cell is inside the grid: free along the Bresenham line, occupied at the
    end for a return within max_range; per scan occupied wins and each cell is updated once."""
    l = np.zeros(shape, np.float64)
    for s in range(ranges.shape[0]):
        x, y, yaw = poses[s]
        state = {}
        for a, r in zip(angles, ranges[s], strict=False):
            if not r > 0:
                continue
            hit_ = r <= max_range
            reach = r if hit_ else max_range
            ex, ey = x + reach * math.cos(yaw + a), y + reach * math.sin(yaw + a)
            i0, j0 = math.floor((y - origin[1]) / res), math.floor((x - origin[0]) / res)
            i1, j1 = math.floor((ey - origin[1]) / res), math.floor((ex - origin[0]) / res)
            line = bresenham(i0, j0, i1, j1)
            for k, cell in enumerate(line):
                v = 2 if (k == len(line) - 1 and hit_) else 1
                state[cell] = max(state.get(cell, 0), v)
        for (i, j), v in state.items():
            l[i, j] = min(hi, max(lo, l[i, j] + (hit if v == 2 else miss)))
    return l


def log_odds_to_occupancy(l: np.ndarray) -> np.ndarray:
    out = np.rint(100.0 / (1.0 + np.exp(-l.astype(np.float64))))
    return np.where(l == 0, -1, out).astype(np.int8)


def stereo_grid(d, labels, f, b, cx, cy, rot, t, hmin, hmax, max_range, origin, res, shape, min_points):
    """Occupied where >= min_points obstacle points (height in [hmin, hmax], horizontal range
    from the camera <= max_range) fall in a cell, unknown elsewhere (no free rays)."""
    v, u = np.nonzero(np.isfinite(d) & (d > 0) & (labels == 2))
    z = f * b / d[v, u].astype(np.float64)
    cam = np.stack([(u - cx) * z / f, (v - cy) * z / f, z], axis=1)
    p = cam @ np.asarray(rot).T + np.asarray(t)
    keep = (np.hypot(p[:, 0] - t[0], p[:, 1] - t[1]) <= max_range) & (p[:, 2] >= hmin) & (p[:, 2] <= hmax)
    p = p[keep]
    j = np.floor((p[:, 0] - origin[0]) / res).astype(np.int64)
    i = np.floor((p[:, 1] - origin[1]) / res).astype(np.int64)
    inside = (i >= 0) & (i < shape[0]) & (j >= 0) & (j < shape[1])
    counts = np.zeros(shape, np.int64)
    np.add.at(counts, (i[inside], j[inside]), 1)
    return np.where(counts >= min_points, 100, -1).astype(np.int8)


def stereo_free_cells(d, labels, f, b, cx, cy, rot, t, max_range, origin, res, shape):
    """bool grid: the cells on the Bresenham line from the camera's cell to each ground
    pixel's point (label 1, horizontal range from the camera <= max_range), the segment
    clipped to the grid (Liang-Barsky) and its ends' cells clamped into it. Scalar f64
    arithmetic in the kernel's order, one line per pixel."""
    rows, cols = shape
    free = np.zeros(shape, bool)
    for v, u in zip(*np.nonzero(labels == 1), strict=True):
        dv = float(d[v, u])
        if not (math.isfinite(dv) and dv > 0):
            continue
        z = f * b / dv
        c = ((u - cx) * z / f, (v - cy) * z / f, z)
        q = [rot[k][0] * c[0] + rot[k][1] * c[1] + rot[k][2] * c[2] + t[k] for k in range(3)]
        if not all(math.isfinite(x) for x in q) or math.hypot(q[0] - t[0], q[1] - t[1]) > max_range:
            continue
        ax, ay = (t[0] - origin[0]) / res, (t[1] - origin[1]) / res
        bx, by = (q[0] - origin[0]) / res, (q[1] - origin[1]) / res
        dx, dy = bx - ax, by - ay
        t0, t1, hit = 0.0, 1.0, True
        for p_, q_ in ((-dx, ax), (dx, cols - ax), (-dy, ay), (dy, rows - ay)):
            if p_ == 0.0:
                hit = hit and q_ >= 0.0
            elif p_ < 0.0:
                t0 = max(t0, q_ / p_)
            else:
                t1 = min(t1, q_ / p_)
        if not (hit and t0 <= t1):
            continue

        def cell(x: float, n: int) -> int:
            return min(max(math.floor(x), 0), n - 1)

        j0, i0 = cell(ax + t0 * (bx - ax), cols), cell(ay + t0 * (by - ay), rows)
        j1, i1 = cell(ax + t1 * (bx - ax), cols), cell(ay + t1 * (by - ay), rows)
        for i, j in bresenham(i0, j0, i1, j1):
            free[i, j] = True
    return free


def grid_kth_smallest(values: np.ndarray, rows: int, cols: int, k: int) -> np.ndarray:
    out = np.full((rows, cols), np.nan)
    for i, band in enumerate(np.array_split(values, rows, axis=0)):
        for j, cell in enumerate(np.array_split(band, cols, axis=1)):
            v = np.sort(cell[~np.isnan(cell)].astype(np.float64))
            if v.size >= k:
                out[i, j] = v[k - 1]
    return out


def left_right_check(dl: np.ndarray, dr: np.ndarray, tol: float) -> np.ndarray:
    """Keep dl(x) where x' = x - round_half_away(dl(x)) is inside the row and dr(x') is NaN or
    within tol of dl(x); NaN elsewhere."""
    h, w = dl.shape
    out = np.full((h, w), np.nan, np.float32)
    for y in range(h):
        for x in range(w):
            d = dl[y, x]
            if not np.isfinite(d):
                continue
            xr = x - int(math.copysign(math.floor(abs(float(d)) + 0.5), float(d)))
            # float32 arithmetic, as the kernel.
            if 0 <= xr < w and (
                np.isnan(dr[y, xr]) or np.abs(np.float32(d) - np.float32(dr[y, xr])) <= np.float32(tol)
            ):
                out[y, x] = d
    return out


def depth_tail_pixels(labels, d, f, b, cx, cy, rot, t, bin_size, disparity_error, spread, ratio, max_reach):
    """Obstacle pixels (label 2) whose bin of horizontal distance, along their image column,
    holds (with its two neighbours) fewer than ``ratio`` times the densest such bin within
    ``spread`` depth errors (r^2 / (f b) * disparity_error at the bin's centre r); points at
    ``max_reach`` or beyond neither examined nor counted. ``rot`` / ``t``: the first two rows
    of the camera-to-robot rotation and translation. A loop over the bins of each column."""
    v, u = np.nonzero((labels == 2) & np.isfinite(d) & (d > 0))
    out = np.zeros(labels.shape, bool)
    fb = f * b
    z = fb / d[v, u].astype(np.float64)
    xn, yn = (u - cx) / f, (v - cy) / f
    x = z * (rot[0][0] * xn + rot[0][1] * yn + rot[0][2]) + t[0]
    y = z * (rot[1][0] * xn + rot[1][1] * yn + rot[1][2]) + t[1]
    with np.errstate(invalid="ignore"):
        reach = np.hypot(x, y)
        near = reach < max_reach
    v, u, reach = v[near], u[near], reach[near]
    if v.size == 0:
        return out
    bins = np.floor(reach / bin_size).astype(np.int64)
    nb = int(bins.max()) + 1
    counts = np.zeros((labels.shape[1], nb), np.int64)
    np.add.at(counts, (u, bins), 1)
    padded = np.pad(counts, ((0, 0), (1, 1)))
    support = padded[:, :-2] + padded[:, 1:-1] + padded[:, 2:]
    tail = np.zeros_like(support, bool)
    for k in range(nb):
        centre = (k + 0.5) * bin_size
        r = math.ceil(spread * disparity_error * (centre * centre) / fb / bin_size)
        densest = support[:, max(0, k - r) : k + r + 1].max(axis=1)
        tail[:, k] = support[:, k] < np.float32(ratio) * densest.astype(np.float32)
    out[v, u] = tail[u, bins]
    return out
