"""Plain numpy versions of every Rust kernel, for the tests only.

Each is the most obvious way to compute the documented result and shares no code with the
package. The docstrings state the exact semantics the kernels must match.
"""

from __future__ import annotations

import numpy as np


def box_sum(img: np.ndarray, block: int) -> np.ndarray:
    """Sum over the block x block window centred on each pixel whose window fits; 0 elsewhere."""
    r = block // 2
    h, w = img.shape
    ii = np.zeros((h + 1, w + 1), dtype=np.int64)
    ii[1:, 1:] = img.astype(np.int64).cumsum(0).cumsum(1)
    out = np.zeros((h, w), dtype=np.int64)
    if h >= block and w >= block:
        out[r : h - r, r : w - r] = (
            ii[block:, block:] - ii[:-block, block:] - ii[block:, :-block] + ii[:-block, :-block]
        )
    return out


def sad_disparity(left, right, num_disparities, block_size, min_disparity=0, subpixel=False):
    """Winner-take-all SAD disparity, left reference, float32 pixels.

    cost(x, y, d) = sum_{|i|,|j| <= r} |left(x+i, y+j) - right(x+i-d, y+j)|, r = block_size // 2,
    for d = min_disparity + k, k = 0..num_disparities-1. The winner is the first minimum over k
    (ties go to the smaller d). Valid pixels: the window fits (r <= x < W-r, r <= y < H-r) and
    every shifted window fits (0 <= x-d-r and x-d+r < W for every searched d); NaN elsewhere.
    Sub-pixel: for 0 < k < n-1, d + (c[k-1] - c[k+1]) / (2 (c[k-1] - 2 c[k] + c[k+1])) in
    float64, then rounded to float32.
    """
    h, w = left.shape
    r = block_size // 2
    lf = left.astype(np.int64)
    rf = right.astype(np.int64)
    costs = np.zeros((num_disparities, h, w), dtype=np.int64)
    for k in range(num_disparities):
        d = min_disparity + k
        diff = np.zeros((h, w), dtype=np.int64)
        xs = np.arange(w)
        ok = (xs - d >= 0) & (xs - d < w)
        diff[:, ok] = np.abs(lf[:, ok] - rf[:, xs[ok] - d])
        costs[k] = box_sum(diff, block_size)
    x = np.arange(w)
    d_lo, d_hi = min_disparity, min_disparity + num_disparities - 1
    valid_x = (x - r >= 0) & (x + r < w) & (x - d_hi - r >= 0) & (x - d_lo + r < w)
    y = np.arange(h)
    valid_y = (y - r >= 0) & (y + r < h)
    valid = valid_y[:, None] & valid_x[None, :]
    best = np.argmin(costs, axis=0)
    out = (min_disparity + best).astype(np.float64)
    if subpixel and num_disparities >= 3:
        k = best
        inner = (k > 0) & (k < num_disparities - 1)
        kk = np.clip(k, 1, max(1, num_disparities - 2))
        c0 = np.take_along_axis(costs, (kk - 1)[None], 0)[0].astype(np.float64)
        c1 = np.take_along_axis(costs, kk[None], 0)[0].astype(np.float64)
        c2 = np.take_along_axis(costs, np.minimum(kk + 1, num_disparities - 1)[None], 0)[0].astype(np.float64)
        denom = c0 - 2 * c1 + c2
        use = inner & valid
        out[use] = out[use] + (c0[use] - c2[use]) / (2 * denom[use])
    result = out.astype(np.float32)
    result[~valid] = np.nan
    return result


def disparity_to_depth(disparity, focal_px, baseline, scale=1.0, invalid=np.inf, doffs=0.0):
    """Z = (f * B) / (raw / scale + doffs) in float64, rounded to float32; ``invalid`` where
    not d > 0 or not d + doffs > 0."""
    d = disparity.astype(np.float64) / scale
    good = (d > 0) & (d + doffs > 0)
    out = np.full(d.shape, invalid, dtype=np.float64)
    out[good] = (focal_px * baseline) / (d[good] + doffs)
    with np.errstate(over="ignore"):  # depths beyond float32 become inf, as in the kernel
        return out.astype(np.float32)


def reproject_direct(disparity, Q):
    """[X Y Z W] = Q @ [x y d 1] per pixel, (X/W, Y/W, Z/W) in float64 (no cv2 accumulation)."""
    h, w = disparity.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    d = disparity.astype(np.float32).astype(np.float64)
    hom = np.stack([xs, ys, d, np.ones_like(d)], axis=-1) @ np.asarray(Q, np.float64).T
    return hom[..., :3] / hom[..., 3:4]


def sobel_edges(image, threshold=None):
    """MATLAB edge(I, 'sobel') with thinning, in exact integers.

    gx = Sobel across x, gy across y, replicated borders; m = gx^2 + gy^2. Above the cutoff:
    m > (2040 T)^2 for a threshold T, else N m > 4 sum(m). Thinning: |gx| >= |gy| and
    m > m(left) and m >= m(right), or |gy| >= |gx| and m > m(up) and m >= m(down), with
    replicated neighbours.
    """
    a = np.pad(image.astype(np.int64), 1, mode="edge")
    gx = (a[:-2, 2:] + 2 * a[1:-1, 2:] + a[2:, 2:]) - (a[:-2, :-2] + 2 * a[1:-1, :-2] + a[2:, :-2])
    gy = (a[2:, :-2] + 2 * a[2:, 1:-1] + a[2:, 2:]) - (a[:-2, :-2] + 2 * a[:-2, 1:-1] + a[:-2, 2:])
    m = gx * gx + gy * gy
    if threshold is None:
        above = m * m.size > 4 * m.sum()
    else:
        c = threshold * 2040.0
        above = m.astype(np.float64) > c * c
    p = np.pad(m, 1, mode="edge")
    left, right, up, down = p[1:-1, :-2], p[1:-1, 2:], p[:-2, 1:-1], p[2:, 1:-1]
    ax, ay = np.abs(gx), np.abs(gy)
    across_row = (ax >= ay) & (m > left) & (m >= right)
    across_col = (ay >= ax) & (m > up) & (m >= down)
    return above & (across_row | across_col)


def edge_depth(depth, edges, far):
    """depth where edges (non-zero) and depth is finite, far elsewhere (float32)."""
    return np.where((edges != 0) & np.isfinite(depth), depth, np.float32(far)).astype(np.float32)


def grid_reduce(values, rows, cols, reduce):
    """Per-cell reduction over numpy.array_split cells, NaN ignored, float64 out.

    All-NaN cells give NaN (count_finite: 0). count_finite counts finite values.
    """
    out = np.zeros((rows, cols), dtype=np.float64)
    for i, band in enumerate(np.array_split(values.astype(np.float64), rows, axis=0)):
        for j, cell in enumerate(np.array_split(band, cols, axis=1)):
            v = cell[~np.isnan(cell)]
            if reduce == "count_finite":
                out[i, j] = np.isfinite(v).sum()
            elif v.size == 0:
                out[i, j] = np.nan
            else:
                out[i, j] = {"min": np.min, "max": np.max, "mean": np.mean}[reduce](v)
    return out


def fuse_occupancy(lidar, camera, occupied_thresh=0.65, free_thresh=0.196):
    """Vyroubalová's fusion rule (eq. 12) on map_server-classified cells: occupied if either is occupied,
    free if the LIDAR is free (and the camera not occupied), unknown otherwise."""

    def classify(g):
        p = g.astype(np.float64) / 100.0
        known = g >= 0
        return known & (p > occupied_thresh), known & (p < free_thresh)

    l_occ, l_free = classify(lidar)
    c_occ, _ = classify(camera)
    out = np.full(lidar.shape, -1, dtype=np.int8)
    out[l_free] = 0
    out[l_occ | c_occ] = 100
    return out
