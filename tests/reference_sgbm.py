"""Plain numpy model of cv2.StereoSGBM (OpenCV 5.1.0), written from a behavioural description
of OpenCV's source (summarised in docs/dropins.md §3) and sharing no code with stereors. Slow: for
the small images of the property tests only.

Semantics (all integer):
* Costs: Birchfield-Tomasi on a clipped x-Sobel plane (clip +-ftz, offset ftz, wrapped to a
  byte, replicate rows) and the raw plane (>> 2) per channel; plane columns 0 and W-1 = ftz.
* C'(y, x, d) = wrap16(P2) + box sum of the pixel costs over (2*SW2+1)^2, clamped to the
  computed columns and rows [start, H), evaluated with int16 saturation in cv2's order per mode;
  HH4 leaves the bottom SH2 rows at wrap16(P2).
* L_r(p, d) = sat(sat(min(L(q,d), sat(L(q,d-1)+P1), sat(L(q,d+1)+P1), delta) - delta) + C'(p, d))
  with delta = M(q) + P2 cast to int16 (wrapping; saturating in 3WAY) and P1 likewise; no
  predecessor: L = 0, M = 0; L(q, -1) = L(q, nd) = 32767. (numDisparities % 8 == 0 here.)
* S sums the paths with saturation in cv2's order; winner = first minimum (-1 if all 32767),
  3WAY: 8-lane rule; uniqueness, sub-pixel (C division), right map, whole-pixel LR check;
  invalid = 16*(minD-1); then a 3x3 median (replicate) and the speckle filter.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

MAXC = 32767


def sat(a):
    return np.clip(a, -32768, 32767)


def wrap(a):
    return ((np.asarray(a, np.int64) + 32768) & 0xFFFF) - 32768


def _planes(img, y, ftz):
    h, w, cn = img.shape
    I = img.astype(np.int64)
    yn, ys = max(y - 1, 0), min(y + 1, h - 1)
    out = []
    for c in range(cn):
        p = np.full(w, ftz & 0xFF, np.int64)
        for x in range(1, w - 1):
            g = (
                2 * (I[y, x + 1, c] - I[y, x - 1, c])
                + I[yn, x + 1, c]
                - I[yn, x - 1, c]
                + I[ys, x + 1, c]
                - I[ys, x - 1, c]
            )
            p[x] = (min(max(g, -ftz), ftz) + ftz) & 0xFF
        out.append((p, 0))
    for c in range(cn):
        p = np.full(w, ftz & 0xFF, np.int64)
        p[1 : w - 1] = I[y, 1 : w - 1, c]
        out.append((p, 2))
    res = []
    for p, shift in out:
        left = np.concatenate([p[:1], (p[1:] + p[:-1]) // 2])
        right = np.concatenate([(p[:-1] + p[1:]) // 2, p[-1:]])
        res.append((p, np.minimum(np.minimum(left, right), p), np.maximum(np.maximum(left, right), p), shift))
    return res


def pixel_costs(L, R, y, md, nd, minx1, w1, ftz):
    pl, pr = _planes(L, y, ftz), _planes(R, y, ftz)
    cost = np.zeros((w1, nd), np.int64)
    for (u, u0, u1, shift), (v, v0, v1, _) in zip(pl, pr, strict=False):
        for x in range(w1):
            xi = minx1 + x
            xr = xi - md - np.arange(nd)
            c0 = np.maximum(np.maximum(0, u[xi] - v1[xr]), v0[xr] - u[xi])
            c1 = np.maximum(np.maximum(0, v[xr] - u1[xi]), u0[xi] - v[xr])
            cost[x] += np.minimum(c0, c1) >> shift
    return cost


def _hsum(pix, sw2, add_first, ranges, clamped_first):
    w1 = pix.shape[0]
    out = np.zeros_like(pix)
    for x1, x2 in ranges:
        if x1 >= x2:
            continue
        if clamped_first:
            acc = np.zeros(pix.shape[1], np.int64)
            for j in range(x1 - sw2, x1 + sw2 + 1):
                acc = sat(acc + pix[min(max(j, 0), w1 - 1)])
        else:
            acc = sat(pix[0] * (sw2 + 1))
            for j in range(1, sw2 + 1):
                acc = sat(acc + pix[j])
        out[x1] = acc
        for x in range(x1 + 1, x2):
            a, s = pix[min(x + sw2, w1 - 1)], pix[max(x - sw2 - 1, 0)]
            out[x] = sat(sat(out[x - 1] + a) - s) if add_first else sat(sat(out[x - 1] - s) + a)
    return out


def cost_volume(L, R, rows, md, nd, minx1, w1, ftz, sw2, sh2, p2, mode, ranges):
    """C' for source rows `rows` (a range whose start is the stripe start)."""
    h = L.shape[0]
    start = rows.start
    hs = {}

    def hsum(k):
        if k not in hs:
            add_first = mode == 2 or k <= start + sh2
            rr = ranges if mode == 3 else [(0, w1)]
            hs[k] = _hsum(pixel_costs(L, R, k, md, nd, minx1, w1, ftz), sw2, add_first, rr, mode == 3)
        return hs[k]

    out = {}
    prev = None
    for y in rows:
        if y == start:
            c = np.full((w1, nd), int(wrap(p2)), np.int64)
            for k in range(start, start + sh2 + 1):
                c = sat(c + sat(hsum(k) * (sh2 + 1 if k == start else 1))) if k < h else sat(c + hsum(h - 1))
        else:
            k = y + sh2
            add, sub = hsum(min(k, h - 1)), hsum(max(y - sh2 - 1, start))
            add_sub = sat(sat(prev + add) - sub)
            sub_add = sat(sat(prev - sub) + add)
            if mode == 2:
                c = add_sub
            elif mode == 3:
                if k < h:
                    c = sub_add.copy()
                    for x1, x2 in ranges:
                        if x1 < x2:
                            c[x1] = add_sub[x1]
                else:
                    c = np.full((w1, nd), int(wrap(p2)), np.int64)
            else:
                c = sub_add.copy()
                if k < h:
                    c[0] = add_sub[0]
        out[y] = c
        prev = c
    return out


def step(prev, mprev, c, p1, p2, three_way):
    conv = sat if three_way else wrap
    P1, delta = int(conv(p1)), int(conv(p2 + int(mprev)))
    lm = np.concatenate([[MAXC], prev[:-1]])
    lp = np.concatenate([prev[1:], [MAXC]])
    best = np.minimum(np.minimum(prev, sat(lm + P1)), np.minimum(sat(lp + P1), delta))
    L = sat(sat(best - delta) + c)
    return L, int(L.min())


def _winner(s, three_way):
    nd = len(s)
    if three_way:
        lanes = []
        for ln in range(8):
            vals = s[ln::8]
            m = vals.min()
            lanes.append((int(m), int(np.nonzero(vals == m)[0].max()) * 8 + ln))
        ms = min(m for m, _ in lanes)
        return min(p for m, p in lanes if m == ms), ms
    ms = int(s.min())
    return (-1, ms) if ms == MAXC else (int(np.argmax(s == ms)), ms)


def decide(S, w, md, nd, minx1, w1, uniq, d12, three_way):
    inv = 16 * (md - 1)
    out = np.full(w, inv, np.int64)
    d2, c2 = np.full(w, inv, np.int64), np.full(w, MAXC, np.int64)
    for x in range(w1 - 1, -1, -1):
        s = S[x]
        b, ms = _winner(s, three_way)
        far = np.abs(np.arange(nd) - b) > 1
        if three_way:
            if uniq > 0 and np.any((s < wrap(math.trunc(100 * ms / (100 - uniq)) + 1)) & far):
                continue
        elif np.any((s * (100 - uniq) < ms * 100) & far):
            continue
        x2 = x + minx1 - b - md
        if 0 <= x2 < w and c2[x2] > ms:
            c2[x2], d2[x2] = ms, b + md
        if 0 < b < nd - 1:
            den = max(int(s[b - 1] + s[b + 1] - 2 * s[b]), 1)
            num = int(s[b - 1] - s[b + 1]) * 16 + den
            d = b * 16 + math.trunc(num / (2 * den))
        else:
            d = b * 16
        out[x + minx1] = d + md * 16
    for x in range(minx1, minx1 + w1):
        v = int(out[x])
        if v == inv:
            continue

        def fails(xc, dc):
            return 0 <= xc < w and d2[xc] >= md and abs(d2[xc] - dc) > d12

        if fails(x - (v >> 4), v >> 4) and fails(x - ((v + 15) >> 4), (v + 15) >> 4):
            out[x] = inv
    return out


def median3(img):
    p = np.pad(img, 1, mode="edge")
    h, w = img.shape
    stack = np.stack([p[i : i + h, j : j + w] for i in range(3) for j in range(3)])
    return np.sort(stack, axis=0)[4]


def speckles(img, new_val, max_size, max_diff):
    h, w = img.shape
    label = np.zeros((h, w), np.int64)
    out = img.copy()
    n = 0
    for y in range(h):
        for x in range(w):
            if img[y, x] == new_val or label[y, x]:
                continue
            n += 1
            label[y, x] = n
            comp, q = [], deque([(y, x)])
            while q:
                a, b = q.popleft()
                comp.append((a, b))
                for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    c, e = a + dy, b + dx
                    if (
                        0 <= c < h
                        and 0 <= e < w
                        and not label[c, e]
                        and img[c, e] != new_val
                        and abs(int(img[c, e]) - int(img[a, b])) <= max_diff
                    ):
                        label[c, e] = n
                        q.append((c, e))
            if len(comp) <= max_size:
                for a, b in comp:
                    out[a, b] = new_val
    return out


def stereo_sgbm(L, R, md, nd, bs, P1, P2, d12, cap, uniq, sws, sr, mode):
    """int16 output of cv2.StereoSGBM.create(...).compute(L, R) for (H, W, cn) uint8 inputs."""
    mode = mode if mode in (1, 2, 3) else 0
    h, w, _ = L.shape
    p1 = P1 if P1 > 0 else 2
    p2 = max(P2 if P2 > 0 else 5, p1 + 1)
    uniq = uniq if uniq >= 0 else 10
    d12 = d12 if d12 > 0 else 1
    ftz = max(cap, 15) | 1
    sw2 = (bs // 2 if bs > 0 else 1) if mode == 2 else (bs if bs > 0 else 5) // 2
    minx1, maxx1 = max(md + nd, 0), w + min(md, 0)
    w1 = maxx1 - minx1
    inv = 16 * (md - 1)
    raw = np.full((h, w), inv, np.int64)
    if w1 > 0:
        tw = mode == 2
        if mode == 2:
            ss = -(-h // 4)
            ov = bs // 2 + 1 + math.ceil(0.1 * ss)
            for s_i in range(4):
                start = max(min(s_i * ss - ov, h), 0)
                end = min((s_i + 1) * ss, h)
                buf = np.full((ss + ov, w), inv, np.int64)
                C = cost_volume(L, R, range(start, end), md, nd, minx1, w1, ftz, sw2, sw2, p2, 2, None)
                top = [(np.zeros(nd, np.int64), 0) for _ in range(w1)]
                for y in range(start, end):
                    c = C[y]
                    left, prev, m = [], np.zeros(nd, np.int64), 0
                    for x in range(w1):
                        prev, m = step(prev, m, c[x], p1, p2, True)
                        left.append(prev)
                        top[x] = step(top[x][0], top[x][1], c[x], p1, p2, True)
                    S = np.zeros((w1, nd), np.int64)
                    prev, m = np.zeros(nd, np.int64), 0
                    for x in range(w1 - 1, -1, -1):
                        prev, m = step(prev, m, c[x], p1, p2, True)
                        S[x] = sat(sat(prev + left[x]) + top[x][0])
                    buf[(ov if s_i == 0 else 0) + y - start] = decide(S, w, md, nd, minx1, w1, uniq, d12, True)
                for i in range(h):
                    if i // ss == s_i:
                        raw[i] = buf[ov + i % ss]
        else:
            ranges = [((i * w1 + 4) // 8, ((i + 1) * w1 + 4) // 8) for i in range(8)]
            C = cost_volume(L, R, range(0, h), md, nd, minx1, w1, ftz, sw2, sw2, p2, mode, ranges)
            S = {y: np.zeros((w1, nd), np.int64) for y in range(h)}
            z = np.zeros(nd, np.int64)
            if mode == 3:
                order = [(range(h), (0, -1))] + [(range(h - 1, -1, -1), (0, 1))]
                for rows, _ in order:
                    prev = [(z, 0)] * w1
                    for y in rows:
                        for x in range(w1):
                            prev[x] = step(prev[x][0], prev[x][1], C[y][x], p1, p2, False)
                            S[y][x] = sat(S[y][x] + prev[x][0])
                for y in range(h):
                    for xs in (range(w1), range(w1 - 1, -1, -1)):
                        prev, m = z, 0
                        for x in xs:
                            prev, m = step(prev, m, C[y][x], p1, p2, False)
                            S[y][x] = sat(S[y][x] + prev)
            else:
                passes = [(range(h), range(w1), -1)]
                if mode == 1:
                    passes.append((range(h - 1, -1, -1), range(w1 - 1, -1, -1), 1))
                for pi, (rows, xs, dx) in enumerate(passes):
                    last = [[(z, 0)] * w1 for _ in range(3)]
                    for y in rows:
                        cur = [[None] * w1 for _ in range(3)]
                        prev, m = z, 0
                        for x in xs:
                            c = C[y][x]
                            prev, m = step(prev, m, c, p1, p2, False)
                            s = sat(S[y][x] + prev)
                            for k, off in enumerate((-1, 0, 1)):
                                q = x + off
                                lq, mq = last[k][q] if 0 <= q < w1 else (z, 0)
                                cur[k][x] = step(lq, mq, c, p1, p2, False)
                                s = sat(s + cur[k][x][0])
                            S[y][x] = s
                        last = cur
                        if mode == 0:
                            prev, m = z, 0
                            for x in range(w1 - 1, -1, -1):
                                prev, m = step(prev, m, C[y][x], p1, p2, False)
                                S[y][x] = sat(S[y][x] + prev)
            for y in range(h):
                raw[y] = decide(S[y], w, md, nd, minx1, w1, uniq, d12, False)
    out = median3(wrap(raw))
    if sws > 0:
        out = speckles(out, int(wrap(inv)), sws, int(wrap(16 * sr)))
    return out.astype(np.int16)
