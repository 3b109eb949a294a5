"""Plain numpy shiftable-window SAD of chosen pixels, for the tests only (no package code).

For each disparity d of [lo, hi]: the least SAD over the nine b x b windows centred at the
pixel plus (oy, ox), oy and ox each in {-r, 0, r} (r = b // 2), counting only windows wholly
inside the left image whose columns minus d stay inside the right image; the winner is the
smallest d of least cost, refined by the parabola through its neighbours' costs.
"""

from __future__ import annotations

import numpy as np


def window_costs(left: np.ndarray, right: np.ndarray, y: int, x: int, lo: int, hi: int, b: int) -> list[int | None]:
    h, w = left.shape
    r = b // 2
    costs: list[int | None] = []
    for d in range(lo, hi + 1):
        best = None
        for oy in (-r, 0, r):
            for ox in (-r, 0, r):
                y0, y1, x0, x1 = y + oy - r, y + oy + r + 1, x + ox - r, x + ox + r + 1
                if y0 < 0 or y1 > h or x0 - d < 0 or x1 > w:
                    continue
                a = left[y0:y1, x0:x1].astype(np.int64)
                c = right[y0:y1, x0 - d : x1 - d].astype(np.int64)
                s = int(np.abs(a - c).sum())
                best = s if best is None else min(best, s)
        costs.append(best)
    return costs


def shiftable_disparity(left: np.ndarray, right: np.ndarray, ys, xs, lo, hi, b: int) -> tuple[np.ndarray, np.ndarray]:
    n = len(ys)
    disp = np.full(n, np.nan)
    cost = np.full(n, np.nan)
    for i in range(n):
        c = window_costs(left, right, int(ys[i]), int(xs[i]), int(lo[i]), int(hi[i]), b)
        finite = [(v, k) for k, v in enumerate(c) if v is not None]
        if not finite:
            continue
        best, k = min(finite)  # least cost, then the smallest index
        delta = 0.0
        if 0 < k < len(c) - 1 and c[k - 1] is not None and c[k + 1] is not None:
            a, z = float(c[k - 1]), float(c[k + 1])
            denom = a - 2.0 * best + z
            if denom > 0:
                delta = min(max((a - z) / (2.0 * denom), -0.5), 0.5)
        disp[i] = int(lo[i]) + k + delta
        cost[i] = best / (b * b)
    return disp, cost
