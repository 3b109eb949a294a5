"""Plain numpy version of the underside-run walk (rust/src/mapping/underside.rs), for the
tests only; it shares no code with the package. Rays are written out per component (no
matrix product, so no fused multiply-add) and distances use numpy's hypot, as the kernel does.
"""

from __future__ import annotations

import math

import numpy as np

OBSTACLE = 2


def _reach(p: np.ndarray, robot: tuple[float, float]) -> float:
    return float(np.hypot(p[0] - robot[0], p[1] - robot[1]))


def _plane(ray, t, height, reach0, robot, max_depth, max_range):
    if ray[2] <= 1e-9:
        return None
    z = (height - t[2]) / ray[2]
    p = ray * z + t
    reach = _reach(p, robot)
    if reach - reach0 > max_depth or reach > max_range:
        return None
    return p, z


def underside_runs(labels, disparity, camera, rot, t, robot, heights, max_range, tolerance, max_depth):
    """float64 (N, 5): column, start x, y, end x, y of every run (see the kernel's doc)."""
    f, b, cx, cy = camera
    lowest, min_height, max_height = heights
    rot, t = np.asarray(rot, np.float64), np.asarray(t, np.float64)
    fb = f * b
    h, w = disparity.shape
    d = np.where(np.isfinite(disparity) & (disparity > 0), disparity, np.nan).astype(np.float64)
    vv, uu = np.mgrid[0:h, 0:w]
    xn, yn = (uu - cx) / f, (vv - cy) / f
    world = np.stack([rot[k, 0] * xn + rot[k, 1] * yn + rot[k, 2] for k in range(3)], axis=-1)
    out: list[list[float]] = []

    def start(v, u):
        p = world[v, u] * (fb / d[v, u]) + t
        r = _reach(p, robot)
        ok = p[2] > lowest and p[2] >= min_height and p[2] <= max_height and r <= max_range
        return (p, r) if ok else None

    ends = [(v, u) for v in range(h - 1) for u in range(w)
            if labels[v, u] == OBSTACLE and not math.isnan(d[v, u]) and math.isnan(d[v + 1, u])]  # fmt: skip
    for v, u in ends:
        s = start(v, u)
        if s is None:
            continue
        p0, r0 = s
        last = None
        for row in range(v + 1, h):
            hit = _plane(world[row, u], t, p0[2], r0, robot, max_depth, max_range)
            if hit is None:
                last = None
                break
            p, z = hit
            m, plane_d = d[row, u], fb / z
            if math.isnan(m) or abs(m - plane_d) <= tolerance:
                last = p[:2]
                continue
            if not m < plane_d - tolerance:
                last = None
            break
        else:
            last = None
        if last is not None:
            out.append([u, p0[0], p0[1], last[0], last[1]])
    if not ends:
        return np.zeros((0, 5))
    for v in range(1, h - 1):
        for u in range(w):
            if labels[v, u] != OBSTACLE or math.isnan(d[v, u]) or not d[v - 1, u] < d[v, u] - tolerance:
                continue
            s = start(v, u)
            if s is None:
                continue
            p0, r0 = s
            face, height, last, found = d[v, u], math.nan, None, False
            for row in range(v, h):
                m = d[row, u]
                if last is None and not math.isnan(m) and abs(m - face) <= tolerance:
                    p = world[row, u] * (fb / m) + t
                    if p[2] < lowest:
                        break
                    height = p[2]
                    continue
                hit = _plane(world[row, u], t, height, r0, robot, max_depth, max_range)
                if hit is None:
                    break
                p, z = hit
                plane_d = fb / z
                if math.isnan(m) or plane_d - tolerance <= m <= face + tolerance:
                    last = p[:2]
                    continue
                found = m < plane_d - tolerance
                break
            if found and last is not None:
                out.append([u, p0[0], p0[1], last[0], last[1]])
    return np.array(out, np.float64).reshape(-1, 5)
