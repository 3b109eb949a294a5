"""Plain numpy references of the dense matcher's kernels (rust/src/dense/), sharing no code
with the package. Each function states the exact semantics it checks.

Conventions: disparity index d stands for disparity min_disparity + d pixels; a left pixel x
reaches index d when its right pixel x - min_disparity - d is inside the image.
"""

from __future__ import annotations

import numpy as np

UNREACHABLE = 64  # cost of an index whose right pixel is outside the image
NONE = -1
VALID, OCCLUDED, MISMATCH, NO_VALUE = 0, 1, 2, 3


def census(img: np.ndarray) -> np.ndarray:
    """9 x 7 census (columns x rows, centre left out), bit k for the k-th neighbour in row-major
    window order, set where the neighbour is darker than the centre; borders replicated."""
    h, w = img.shape
    pad = np.pad(img, ((3, 3), (4, 4)), mode="edge")
    out = np.zeros((h, w), dtype=np.uint64)
    bit = 0
    for dy in range(-3, 4):
        for dx in range(-4, 5):
            if dy == 0 and dx == 0:
                continue
            nb = pad[3 + dy : 3 + dy + h, 4 + dx : 4 + dx + w]
            out |= (nb < img).astype(np.uint64) << np.uint64(bit)
            bit += 1
    return out


def popcount(v: np.ndarray) -> np.ndarray:
    return np.array([bin(int(x)).count("1") for x in v.ravel()], dtype=np.uint8).reshape(v.shape)


def costs(left: np.ndarray, right: np.ndarray, nd: int, min_disparity: int) -> np.ndarray:
    """(H, W, nd) u8 Hamming distance of the census strings, UNREACHABLE outside the image."""
    cl, cr = census(left), census(right)
    h, w = left.shape
    out = np.full((h, w, nd), UNREACHABLE, dtype=np.uint8)
    for x in range(w):
        for d in range(nd):
            xr = x - min_disparity - d
            if 0 <= xr < w:
                out[:, x, d] = popcount(cl[:, x] ^ cr[:, xr])
    return out


def p2_table(p1: int, p2: int, edge_scale: float) -> np.ndarray:
    """P2 for intensity steps 0..255: max(P1, round(P2 / (1 + step / edge_scale))) in float32,
    rounding half away from zero; P2 everywhere when edge_scale is 0."""
    if edge_scale == 0:
        return np.full(256, p2, dtype=np.int64)
    steps = np.arange(256, dtype=np.float32)
    v = np.float32(p2) / (np.float32(1) + steps / np.float32(edge_scale))
    return np.maximum(np.floor(v.astype(np.float64) + 0.5).astype(np.int64), p1)


def aggregate(c: np.ndarray, guide: np.ndarray, paths: int, p1: int, p2: int, edge_scale: float) -> np.ndarray:
    """S = sum over paths r of L_r, L_r(p, d) = C(p, d) + min(L(p-r, d), L(p-r, d±1) + P1,
    min L(p-r) + P2(|I(p) - I(p-r)|)) - min L(p-r); L_r = C where p - r is outside the image.
    Paths: (dx, dy) in (±1, 0), (0, ±1) and, with 8, the four diagonals."""
    h, w, nd = c.shape
    table = p2_table(p1, p2, edge_scale)
    dirs = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if paths == 8:
        dirs += [(1, 1), (-1, 1), (1, -1), (-1, -1)]
    cost = c.astype(np.int64)
    g = guide.astype(np.int64)
    total = np.zeros((h, w, nd), dtype=np.int64)
    for dx, dy in dirs:
        lr = np.zeros((h, w, nd), dtype=np.int64)
        ys = range(h) if dy >= 0 else range(h - 1, -1, -1)
        xs = list(range(w)) if dx >= 0 else list(range(w - 1, -1, -1))
        for y in ys:
            for x in xs:
                py, px = y - dy, x - dx
                if not (0 <= py < h and 0 <= px < w):
                    lr[y, x] = cost[y, x]
                    continue
                prev = lr[py, px]
                m = prev.min()
                up = np.concatenate([prev[1:], [10**9]]) + p1
                down = np.concatenate([[10**9], prev[:-1]]) + p1
                jump = m + table[abs(g[y, x] - g[py, px])]
                lr[y, x] = cost[y, x] + np.minimum(np.minimum(prev, jump), np.minimum(up, down)) - m
        total += lr
    return total.astype(np.uint16)


def winners(s: np.ndarray, min_disparity: int):
    """(best, subpixel, ratio, right) of S (H, W, nd): best = first index of the least S among
    reachable ones (NONE if none); subpixel = best + (a - c) / (2 (a + c - 2 b)) through the
    neighbours when both are reachable and the denominator is > 0 (float32); ratio = 1 - S_best /
    S_second with S_second the least S at least 2 indices away (0 if none or 0); right[xr] = the
    index d with the least S(xr + min_disparity + d, d), ties to the smaller d (NONE if none)."""
    h, w, nd = s.shape
    best = np.full((h, w), NONE, dtype=np.int16)
    sub = np.full((h, w), np.nan, dtype=np.float32)
    ratio = np.zeros((h, w), dtype=np.float32)
    right = np.full((h, w), NONE, dtype=np.int16)
    for y in range(h):
        for x in range(w):
            ds = [d for d in range(nd) if 0 <= x - min_disparity - d < w]
            if not ds:
                continue
            lo, hi = ds[0], ds[-1] + 1
            v = s[y, x].astype(np.int64)
            b = lo + int(np.argmin(v[lo:hi]))
            best[y, x] = b
            far = [int(v[d]) for d in range(lo, hi) if abs(d - b) >= 2]
            s2 = min(far) if far else 0
            ratio[y, x] = 0.0 if s2 == 0 else np.float32(1) - np.float32(v[b]) / np.float32(s2)
            sp = np.float32(b)
            if b > lo and b + 1 < hi:
                a, bb, c = (np.float32(v[b - 1]), np.float32(v[b]), np.float32(v[b + 1]))
                den = a + c - np.float32(2) * bb
                if den > 0:
                    sp = sp + (a - c) / (np.float32(2) * den)
            sub[y, x] = sp
        for xr in range(w):
            cands = [(int(s[y, xr + min_disparity + d, d]), d) for d in range(nd) if 0 <= xr + min_disparity + d < w]
            if cands:
                right[y, xr] = min(cands)[1]
    return best, sub, ratio, right


def lr_states(best: np.ndarray, right: np.ndarray, nd: int, min_disparity: int, tol: int) -> np.ndarray:
    """NO_VALUE without a winner; OCCLUDED where the winner is the largest reachable index and
    the range goes on (the image border hides the match); otherwise VALID where
    |right[x - min_disparity - best] - best| <= tol, OCCLUDED where the right winner is larger,
    MISMATCH where it is smaller."""
    h, w = best.shape
    out = np.full((h, w), NO_VALUE, dtype=np.uint8)
    for y in range(h):
        for x in range(w):
            b = int(best[y, x])
            if b < 0:
                continue
            hi = min(nd, x - min_disparity + 1)
            if hi < nd and b + 1 == hi:
                out[y, x] = OCCLUDED
                continue
            xr = x - min_disparity - b
            r = int(right[y, xr]) if 0 <= xr < w else -1
            if r < 0:
                continue
            out[y, x] = VALID if abs(r - b) <= tol else (OCCLUDED if r > b else MISMATCH)
    return out


def fill(d: np.ndarray, state: np.ndarray, min_disparity: int, reach: int = 48):
    """Fill of OCCLUDED / MISMATCH pixels from VALID ones only. With l, r the nearest valid
    values to the left / right on the row: if r > x - min_disparity (the pixel would fall
    outside the right image) take r; an occlusion takes min(l, r) (one if only one exists);
    a mismatch the lower median of the first valid values met within ``reach`` steps along the
    8 directions, min(l, r) if none. NO_VALUE stays NaN. Returns (disparity, filled)."""
    h, w = d.shape
    out = np.where(state == VALID, d, np.nan).astype(np.float32)
    filled = np.zeros((h, w), dtype=bool)
    for y in range(h):
        for x in range(w):
            st = state[y, x]
            if st in (VALID, NO_VALUE):
                continue
            lv = [d[y, i] for i in range(x - 1, -1, -1) if state[y, i] == VALID][:1]
            rv = [d[y, i] for i in range(x + 1, w) if state[y, i] == VALID][:1]
            bg = min(lv + rv) if lv + rv else np.nan
            if rv and rv[0] > x - min_disparity:
                v = rv[0]
            elif st == OCCLUDED:
                v = bg
            else:
                found = []
                for dx, dy in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)]:
                    for k in range(1, reach + 1):
                        xx, yy = x + k * dx, y + k * dy
                        if not (0 <= xx < w and 0 <= yy < h):
                            break
                        if state[yy, xx] == VALID:
                            found.append(d[yy, xx])
                            break
                v = sorted(found)[(len(found) - 1) // 2] if found else bg
            out[y, x] = v
            filled[y, x] = not np.isnan(v)
    return out, filled


def halve(img: np.ndarray) -> np.ndarray:
    """(ceil(H/2), ceil(W/2)) image: the rounded mean (sum + 2) // 4 of each 2 x 2 block, the
    last row / column repeated where H / W is odd."""
    p = img.astype(np.int64)
    if p.shape[0] % 2:
        p = np.vstack([p, p[-1:]])
    if p.shape[1] % 2:
        p = np.hstack([p, p[:, -1:]])
    s = p[0::2, 0::2] + p[0::2, 1::2] + p[1::2, 0::2] + p[1::2, 1::2]
    return ((s + 2) // 4).astype(np.uint8)


def upsample(d, conf, filled, half_guide, guide, nd: int, min_disparity: int, sigma: int = 12, surface: float = 2.0):
    """Guided upsampling of half-resolution maps (disparity in half-resolution pixels) to the
    guide's size. Full coordinate x has half neighbours (x/2 - 1, x/2) with weights (1, 3) when
    x is even, (x//2, x//2 + 1) with (3, 1) when odd, indices clamped into the half image; the
    same for y. A neighbour q with a value weighs wy * wx * (1024 s^2 // (s^2 + diff^2)), diff
    = |guide(p) - half_guide(q)|. The strongest (first in row-major neighbour order among equal)
    gives confidence and filled; the disparity is sum(w * 2 d) / sum(w) (float64, in neighbour
    order) over the neighbours with |2 d - 2 d_strongest| <= surface, as float32, clamped to
    [min_disparity, min_disparity + nd - 1]. NaN / 0 / False where no neighbour has a value or
    no index of the range reaches inside the right image."""
    h, w = guide.shape
    hh, wh = d.shape
    out_d = np.full((h, w), np.nan, dtype=np.float32)
    out_c = np.zeros((h, w), dtype=np.float32)
    out_f = np.zeros((h, w), dtype=bool)

    def near(x: int, n: int):
        k = x // 2
        if x % 2 == 0:
            return [(max(k - 1, 0), 1), (min(k, n - 1), 3)]
        return [(min(k, n - 1), 3), (min(k + 1, n - 1), 1)]

    for y in range(h):
        for x in range(w):
            if not any(0 <= x - min_disparity - i < w for i in range(nd)):
                continue
            cand = []
            for yh, wy in near(y, hh):
                for xh, wx in near(x, wh):
                    v = d[yh, xh]
                    if np.isnan(v):
                        continue
                    diff = abs(int(guide[y, x]) - int(half_guide[yh, xh]))
                    wq = wy * wx * (1024 * sigma * sigma // (sigma * sigma + diff * diff))
                    cand.append((wq, np.float32(2) * v, yh, xh))
            if not cand:
                continue
            best = max(range(len(cand)), key=lambda k: (cand[k][0], -k))
            _, vb, yb, xb = cand[best]
            num = den = 0.0
            for wq, v, _, _ in cand:
                if abs(v - vb) <= surface:
                    num += float(wq) * float(v)
                    den += float(wq)
            val = np.float32(num / den) if den > 0 else vb
            out_d[y, x] = np.clip(val, np.float32(min_disparity), np.float32(min_disparity + nd - 1))
            out_c[y, x] = conf[yb, xb]
            out_f[y, x] = filled[yb, xb]
    return out_d, out_c, out_f
