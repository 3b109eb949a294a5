"""Plain numpy model of cv2.StereoBM (opencv-python-headless 5.1.0), written from a behavioural
description of OpenCV's source alone (summarised in docs/dropins.md §2). It shares no code with
stereors and is used only by the tests, on small images (it builds the whole cost volume at once).

Semantics (docs/dropins.md section numbers in brackets):
* Prefilter XSOBEL [2.4]: reflect-101 rows, g = row(y-1) + 2 row(y) + row(y+1) of the
  horizontal central difference, clamp to [-cap, cap] + cap; columns 0 and W-1 and, when H is
  odd, the whole last row are ``cap``.
* Prefilter NORMALIZED_RESPONSE [2.5]: ``(N*sg - B*ss) >> 10`` with replicate borders.
* Cost [2.7]: SAD over the prefiltered images, rows clamped to the image, the left column
  clamped to [0, W-1], the right block of nd pixels clamped as a block to [0, W-nd].
  Index k is disparity D - k, so first-index ties go to the larger disparity [2.8].
* Decision [2.8]: texture, uniqueness (neighbours k*-1, k*+1 exempt, inclusive threshold),
  sub-pixel ``(256*d + q + 15) >> 4`` with C-truncated q.
* Assembly [2.9] as single-threaded OpenCV, including the minDisparity > 0 row overflow [2.12a]
  into the row below the last valid row (when that row exists and the output is contiguous).
* validateDisparity and filterSpeckles [2.10]; getValidDisparityROI [2.6].
Returns int16 disparities x16, or ``None`` where OpenCV writes nothing (empty valid region).
"""

from __future__ import annotations

from collections import deque

import numpy as np


def _tdiv(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """C integer division (truncation toward zero) for int64 arrays, b != 0."""
    q = np.abs(a) // np.abs(b)
    return np.where((a < 0) != (b < 0), -q, q)


def prefilter_xsobel(img: np.ndarray, cap: int) -> np.ndarray:
    img = img.astype(np.int64)
    h, w = img.shape
    up = np.array([y - 1 if y > 0 else 1 for y in range(h)])
    dn = np.array([y + 1 if y < h - 1 else h - 2 for y in range(h)])
    dx = np.zeros_like(img)
    dx[:, 1:-1] = img[:, 2:] - img[:, :-2]
    g = dx[up] + 2 * dx + dx[dn]
    out = np.clip(g, -cap, cap) + cap
    out[:, 0] = cap
    out[:, -1] = cap
    if h % 2 == 1:
        out[-1, :] = cap
    return out.astype(np.int64)


def box_sum_replicate(img: np.ndarray, size: int) -> np.ndarray:
    r = size // 2
    p = np.pad(img.astype(np.int64), r, mode="edge")
    c = np.cumsum(np.cumsum(np.pad(p, ((1, 0), (1, 0))), axis=0), axis=1)
    return c[size:, size:] - c[:-size, size:] - c[size:, :-size] + c[:-size, :-size]


def prefilter_normalized(img: np.ndarray, size: int, cap: int) -> np.ndarray:
    i = img.astype(np.int64)
    sg0 = size * size // 8
    ss = (1024 + sg0) // (2 * sg0)
    sg = sg0 * ss
    b = box_sum_replicate(i, size)
    p = np.pad(i, 1, mode="edge")
    n = 4 * i + p[1:-1, :-2] + p[1:-1, 2:] + p[:-2, 1:-1] + p[2:, 1:-1]
    v = (n * sg - b * ss) >> 10
    return np.clip(v, -cap, cap) + cap


def valid_disparity_roi(r1, r2, min_disparity: int, num_disparities: int, block_size: int):
    s = block_size // 2
    max_d = min_disparity + num_disparities - 1
    xmin = max(r1[0], r2[0] + max_d) + s
    xmax = min(r1[0] + r1[2], r2[0] + r2[2]) - s
    ymin = max(r1[1], r2[1]) + s
    ymax = min(r1[1] + r1[3], r2[1] + r2[3]) - s
    if xmax - xmin > 0 and ymax - ymin > 0:
        return (xmin, ymin, xmax - xmin, ymax - ymin)
    return (0, 0, 0, 0)


def validate_disparity(disp: np.ndarray, cost: np.ndarray, min_d: int, nd: int, d12: int) -> np.ndarray:
    disp = disp.astype(np.int64).copy()
    h, w = disp.shape
    min_x1 = max(min_d + nd, 0)
    max_x1 = w + min(min_d, 0)
    inv = 16 * (min_d - 1)
    thr = 16 * d12
    for y in range(h):
        best = np.full(w, np.iinfo(np.int64).max)
        d2 = np.full(w, inv)
        row = disp[y]
        for x in range(min_x1, max_x1):
            d = int(row[x])
            if d == inv:
                continue
            xr = x - ((d + 8) >> 4)
            if 0 <= xr < w and cost[y, x] < best[xr]:
                best[xr] = cost[y, x]
                d2[xr] = d
        for x in range(min_x1, max_x1):
            d = int(row[x])
            if d == inv:
                continue
            fails = 0
            for xc in (x - (d >> 4), x - ((d + 15) >> 4)):
                if 0 <= xc < w and d2[xc] > inv and abs(int(d2[xc]) - d) > thr:
                    fails += 1
            if fails == 2:
                row[x] = inv
    return disp


def filter_speckles(img: np.ndarray, new_val: int, max_size: int, max_diff: int) -> np.ndarray:
    out = img.astype(np.int64).copy()
    h, w = out.shape
    seen = np.zeros((h, w), bool)
    for y0 in range(h):
        for x0 in range(w):
            if seen[y0, x0] or out[y0, x0] == new_val:
                continue
            comp = [(y0, x0)]
            seen[y0, x0] = True
            queue = deque(comp)
            while queue:
                y, x = queue.popleft()
                for yy, xx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
                    if 0 <= yy < h and 0 <= xx < w and not seen[yy, xx] and out[yy, xx] != new_val:
                        if abs(int(out[yy, xx]) - int(out[y, x])) <= max_diff:
                            seen[yy, xx] = True
                            queue.append((yy, xx))
                            comp.append((yy, xx))
            if len(comp) <= max_size:
                for y, x in comp:
                    out[y, x] = new_val
    return out


def stereo_bm(left: np.ndarray, right: np.ndarray, p: dict, *, contiguous: bool = True):
    """cv2.StereoBM.compute for a checked parameter dict with cv2's getter names
    (numDisparities, blockSize, minDisparity, preFilterType, preFilterSize, preFilterCap,
    textureThreshold, uniquenessRatio, speckleWindowSize, speckleRange, disp12MaxDiff, ROI1, ROI2)."""
    h, w = left.shape
    nd, bs, md = p["numDisparities"], p["blockSize"], p["minDisparity"]
    cap = p["preFilterCap"]
    w2 = bs // 2
    big_d = md + nd - 1
    lofs, rofs = max(big_d, 0), max(-big_d, 0)
    width1 = w - rofs - nd + 1
    filtered = (md - 1) * 16
    if lofs >= w or rofs >= w or width1 < 1:
        return np.full((h, w), filtered, np.int16)
    if p["preFilterType"] == 1:
        pl, pr = prefilter_xsobel(left, cap), prefilter_xsobel(right, cap)
    else:
        pl = prefilter_normalized(left, p["preFilterSize"], cap)
        pr = prefilter_normalized(right, p["preFilterSize"], cap)
    full = (0, 0, w, h)
    r1 = p["ROI1"] if p["ROI1"][2] > 0 and p["ROI1"][3] > 0 else full
    r2 = p["ROI2"] if p["ROI2"][2] > 0 and p["ROI2"][3] > 0 else full
    vx, vy, vw, vh = valid_disparity_roi(r1, r2, md, nd, bs)
    # V clipped to the image (OpenCV intersects it with each stripe).
    x0, x1 = max(vx, 0), min(vx + vw, w)
    y0, y1 = max(vy, 0), min(vy + vh, h)
    if vw <= 0 or vh <= 0 or x0 >= x1 or y0 >= y1:
        return None

    # Cost volume over window-centre columns c' in [lofs - w2, lofs + width1 + w2).
    cols = np.arange(lofs - w2, lofs + width1 + w2)
    lc = np.clip(cols, 0, w - 1)
    rb = np.clip(cols - big_d, 0, w - nd)
    k = np.arange(nd)
    diff = np.abs(pl[:, lc][None, :, :] - pr[:, rb[None, :] + k[:, None]].transpose(1, 0, 2))
    tex = np.abs(pl[:, lc] - cap)

    def window(a: np.ndarray) -> np.ndarray:  # sum over rows clamp(y+i) and w2-neighbour columns
        pad = [(0, 0)] * (a.ndim - 2) + [(w2, w2), (0, 0)]
        v = np.cumsum(np.pad(np.pad(a, pad, mode="edge"), [(0, 0)] * (a.ndim - 2) + [(1, 0), (0, 0)]), axis=-2)
        v = v[..., bs:, :] - v[..., :-bs, :]
        c = np.cumsum(np.pad(v, [(0, 0)] * (v.ndim - 1) + [(1, 0)]), axis=-1)
        return c[..., bs:] - c[..., :-bs]

    sad = window(diff)  # (nd, H, width1)
    texture = window(tex)  # (H, width1)
    kstar = np.argmin(sad, axis=0)
    s = np.take_along_axis(sad, kstar[None], 0)[0]
    bad = texture < p["textureThreshold"]
    u = p["uniquenessRatio"]
    if u > 0:
        thr = s + (s * u) // 100
        far = np.abs(k[:, None, None] - kstar[None]) >= 2
        bad |= ((sad <= thr[None]) & far).any(axis=0)
    inner = (kstar > 0) & (kstar < nd - 1)
    pp = np.take_along_axis(sad, np.clip(kstar + 1, 0, nd - 1)[None], 0)[0]
    nn = np.take_along_axis(sad, np.clip(kstar - 1, 0, nd - 1)[None], 0)[0]
    den = pp + nn - 2 * s + np.abs(pp - nn)
    q = np.where(inner & (den != 0), _tdiv(256 * (pp - nn), np.where(den == 0, 1, den)), 0)
    val = (256 * (big_d - kstar) + q + 15) >> 4
    val = np.where(bad, filtered, val)

    out = np.full((h, w), filtered, np.int64)
    ncomp = min(lofs + width1, w) - lofs
    out[y0:y1, lofs : lofs + ncomp] = val[y0:y1, :ncomp]
    if md > 0 and contiguous and y1 < h:
        # Virtual columns W..W+md-1 of each valid row land in the next row's first columns.
        for y in range(y0, y1):
            out[y + 1, :md] = val[y, ncomp : ncomp + md]
    cost = s
    if p["disp12MaxDiff"] >= 0:
        full_cost = np.zeros((h, w), np.int64)
        full_cost[:, lofs : lofs + ncomp] = cost[:, :ncomp]
        out[y0:y1] = validate_disparity(out[y0:y1], full_cost[y0:y1], md, nd, p["disp12MaxDiff"])
    out[y0:y1, :x0] = filtered
    out[y0:y1, x1:] = filtered
    if p["speckleRange"] >= 0 and p["speckleWindowSize"] > 0:
        out = filter_speckles(out, filtered, p["speckleWindowSize"], p["speckleRange"])
    return out.astype(np.int16)
