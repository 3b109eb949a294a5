"""Plain-loop reference of rust/src/post/refine.rs (shares no code with the package).

Semantics: for each pixel (x, y) whose starting disparity d0 is finite, d = d0, then up to
``iterations`` times: over the window rows y-ry..y+ry and columns x-rx..x+rx clipped to the
image, skipping window pixels whose xs = u - d is outside [0, W-1] (and every pixel when
W < 2): i = min(floor(xs), W-2), t = xs - i, r = R[v,i] + (R[v,i+1]-R[v,i]) t,
g = R[v,i+1]-R[v,i], e = L[v,u] - r; sum g*e and g*g in float64 in row-major window order.
Stop if sum g*g < 1e-9, else d -= step = clip(sum ge / sum gg, -max_step, max_step), and
stop after a step with |step| < 1e-3. The result is
float32(d), or d0 when |d - d0| > max_shift; NaN stays NaN.
"""

from __future__ import annotations

import math

import numpy as np


def refine_disparity(left, right, disparity, rx, ry, iterations, max_step, max_shift):
    h, w = left.shape
    out = np.full((h, w), np.nan, np.float32)
    L = left.astype(np.float64)
    R = right.astype(np.float64)
    for y in range(h):
        for x in range(w):
            d0 = disparity[y, x]
            if not math.isfinite(d0):
                out[y, x] = d0
                continue
            d = float(d0)
            for _ in range(iterations):
                ge = gg = 0.0
                for v in range(max(0, y - ry), min(h - 1, y + ry) + 1):
                    for u in range(max(0, x - rx), min(w - 1, x + rx) + 1):
                        xs = u - d
                        if w < 2 or not 0.0 <= xs <= w - 1:
                            continue
                        i = min(int(math.floor(xs)), w - 2)
                        t = xs - i
                        a, b = R[v, i], R[v, i + 1]
                        e = L[v, u] - (a + (b - a) * t)
                        ge += (b - a) * e
                        gg += (b - a) * (b - a)
                if gg < 1e-9:
                    break
                step = min(max(ge / gg, -max_step), max_step)
                d -= step
                if abs(step) < 1e-3:
                    break
            out[y, x] = d0 if abs(d - float(d0)) > max_shift else np.float32(d)
    return out
