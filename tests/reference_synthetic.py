"""Plain numpy references of the synthetic-scene kernels (rust/src/synthetic/raycast.rs, texture.rs,
render.rs), sharing no code with the package; the hypothesis tests check kernel == reference.

Semantics:
- A primitive is a packed row of 24 floats: kind (0 plane, 1 rectangle, 2 disc, 3 box,
  4 cylinder), centre, frame rows a0 a1 a2 (world), half sizes, BGR colour, texture kind
  (0 uniform, 1 noise, 2 checker), texture scale (m), contrast, seed, emissive flag.
- A ray o + t d hits a primitive where 1e-9 < t <= 1e12; the nearest hit wins, ties go to the lower
  index; t is NaN and the index -1 where nothing is hit. From inside a box the exit face is hit.
- A pixel (x, y) averages s*s rays through (x + (i + 0.5)/s - 0.5, y + (j + 0.5)/s - 0.5),
  direction R @ ((u - cx)/fx, (v - cy)/fy, 1); depth and index come from the centre ray.
- Colour = colour * (shade) * (texture): shade 1 if emissive, else ambient + (1 - ambient) *
  |n . light|; texture: 1 (uniform), value noise (3 octaves, smoothstep, rotated lattice,
  splitmix-style hash) or a checker of parity floor((u + hu)/s) + floor((v + hv)/s).
"""

from __future__ import annotations

import numpy as np

T_MIN = 1e-9
T_MAX = 1e12  # farther hits (grazing rays) are misses
LATTICE_LIMIT = float(2**62)  # noise lattice coordinates are clamped here, NaN -> 0
_M = np.uint64(0xFFFFFFFFFFFFFFFF)
_K = [
    np.uint64(0x9E3779B97F4A7C15),
    np.uint64(0xC2B2AE3D27D4EB4F),
    np.uint64(0x165667B19E3779F9),
    np.uint64(0xD6E8FEB86659FD93),
]
_LATTICE = np.array([[0.8, 0.36, -0.48], [-0.6, 0.48, -0.64], [0.0, 0.8, 0.6]])
_OCTAVES = [(1.0, 0.5), (0.5, 0.3), (0.25, 0.2)]


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def intersect(row, o, d):
    """(t, normal, local) of N rays with one primitive; t = inf where missed."""
    # Grazing rays overflow to inf, as in the kernel; that is not an error here.
    with np.errstate(all="ignore"):
        return _intersect(row, o, d)


def _intersect(row, o, d):
    kind, c = row[0], row[1:4]
    f = row[4:13].reshape(3, 3)
    h = row[13:16]
    rel = o - c
    lo = np.stack([_dot(f[k][None], rel) for k in range(3)], axis=1)
    ld = np.stack([_dot(f[k][None], d) for k in range(3)], axis=1)
    n = len(o)
    t = np.full(n, np.inf)
    nl = np.zeros((n, 3))
    if kind in (0, 1, 2):
        tt = -lo[:, 2] / ld[:, 2]
        ok = (ld[:, 2] != 0) & (tt > T_MIN)
        u, v = lo[:, 0] + tt * ld[:, 0], lo[:, 1] + tt * ld[:, 1]
        if kind == 1:
            ok &= (np.abs(u) <= h[0]) & (np.abs(v) <= h[1])
        if kind == 2:
            ok &= u * u + v * v <= h[0] * h[0]
        t = np.where(ok, tt, np.inf)
        nl[:, 2] = 1.0
    elif kind == 3:
        for i in range(n):
            t_near, t_far, a_near, a_far, miss = -np.inf, np.inf, 0, 0, False
            for k in range(3):
                if ld[i, k] == 0.0:
                    if abs(lo[i, k]) > h[k]:
                        miss = True
                    continue
                inv = 1.0 / ld[i, k]
                t0 = (-h[k] - lo[i, k]) * inv
                t1 = (h[k] - lo[i, k]) * inv
                a, b = (t0, t1) if t0 < t1 else (t1, t0)
                if a > t_near:
                    t_near, a_near = a, k
                if b < t_far:
                    t_far, a_far = b, k
            if miss or t_near > t_far:
                continue
            if t_near > T_MIN:
                t[i], nl[i, a_near] = t_near, 1.0
            elif t_far > T_MIN:
                t[i], nl[i, a_far] = t_far, 1.0
    else:
        r, hl = h[0], h[2]
        for i in range(n):
            ox, oy, oz = lo[i]
            dx, dy, dz = ld[i]
            best, bn = np.inf, None
            a = dx * dx + dy * dy
            if a > 0:
                b = ox * dx + oy * dy
                cc = ox * ox + oy * oy - r * r
                disc = b * b - a * cc
                if disc >= 0:
                    s = np.sqrt(disc)
                    for tt in ((-b - s) / a, (-b + s) / a):
                        if abs(oz + tt * dz) <= hl and tt > T_MIN and tt < best:
                            best, bn = tt, [(ox + tt * dx) / r, (oy + tt * dy) / r, 0.0]
            if dz != 0:
                for zc in (-hl, hl):
                    tt = (zc - oz) / dz
                    x, y = ox + tt * dx, oy + tt * dy
                    if x * x + y * y <= r * r and tt > T_MIN and tt < best:
                        best, bn = tt, [0.0, 0.0, 1.0]
            if bn is not None:
                t[i], nl[i] = best, bn
    t = np.where(t <= T_MAX, t, np.inf)
    local = lo + np.where(np.isfinite(t), t, 0.0)[:, None] * ld
    normal = np.stack([f[0][k] * nl[:, 0] + f[1][k] * nl[:, 1] + f[2][k] * nl[:, 2] for k in range(3)], axis=1)
    flip = _dot(normal, d) > 0
    normal[flip] = -normal[flip]
    return t, normal, local


def nearest(rows, o, d):
    """(t, index, normal, local) of the nearest hit of each ray (t NaN, index -1 if none)."""
    n = len(o)
    best_t = np.full(n, np.inf)
    idx = np.full(n, -1)
    normal = np.zeros((n, 3))
    local = np.zeros((n, 3))
    for i, row in enumerate(rows):
        t, nn, ll = intersect(row, o, d)
        better = t < best_t
        best_t[better], idx[better], normal[better], local[better] = t[better], i, nn[better], ll[better]
    return np.where(idx >= 0, best_t, np.nan), idx, normal, local


def lattice_value(i, j, k, seed):
    h = (i.astype(np.int64).view(np.uint64) * _K[0]) ^ (j.astype(np.int64).view(np.uint64) * _K[1])
    h = h ^ (k.astype(np.int64).view(np.uint64) * _K[2]) ^ (np.array([seed], dtype=np.uint64) * _K[3])
    h = h ^ (h >> np.uint64(32))
    h = h * _K[3]
    h = h ^ (h >> np.uint64(29))
    return (h >> np.uint64(11)).astype(np.float64) / float(2**53)


def value_noise(p, seed):
    p = np.clip(np.where(np.isnan(p), 0.0, p), -LATTICE_LIMIT, LATTICE_LIMIT)
    base = np.floor(p)
    fr = p - base
    f = fr * fr * (3.0 - 2.0 * fr)
    b = base.astype(np.int64)
    acc = np.zeros(len(p))
    for corner in range(8):
        dx, dy, dz = corner & 1, (corner >> 1) & 1, (corner >> 2) & 1
        w = (f[:, 0] if dx else 1.0 - f[:, 0]) * (f[:, 1] if dy else 1.0 - f[:, 1]) * (f[:, 2] if dz else 1.0 - f[:, 2])
        acc = acc + w * lattice_value(b[:, 0] + dx, b[:, 1] + dy, b[:, 2] + dz, seed)
    return acc


def noise_factor(points, scale, contrast, seed):
    n = np.zeros(len(points))
    for octave, (size, weight) in enumerate(_OCTAVES):
        s = scale * size
        q = np.stack([points[:, 0] / s, points[:, 1] / s, points[:, 2] / s], axis=1)
        p = np.stack(
            [_LATTICE[r, 0] * q[:, 0] + _LATTICE[r, 1] * q[:, 1] + _LATTICE[r, 2] * q[:, 2] for r in range(3)], axis=1
        )
        n = n + weight * value_noise(p, int(seed) + octave)
    return np.clip(1.0 + contrast * 2.5 * (2.0 * n - 1.0), 0.0, 2.0)


def shade(rows, o, d, light, ambient, background):
    t, idx, normal, local = nearest(rows, o, d)
    out = np.full((len(o), 3), float(background))
    for i, row in enumerate(rows):
        m = idx == i
        if not m.any():
            continue
        pts = o[m] + t[m][:, None] * d[m]
        lit = (
            np.ones(m.sum())
            if row[23] != 0
            else ambient + (1.0 - ambient) * np.abs(_dot(normal[m], np.asarray(light)[None]))
        )
        if row[19] == 1:
            tex = noise_factor(pts, row[20], row[21], row[22])
        elif row[19] == 2:
            hu, hv = (row[13], row[14]) if row[0] == 1 else (0.0, 0.0)
            ii = np.floor((local[m, 0] + hu) / row[20]).astype(np.int64)
            jj = np.floor((local[m, 1] + hv) / row[20]).astype(np.int64)
            tex = np.where((ii + jj) % 2 == 0, 1.0, 1.0 - row[21])
        else:
            tex = np.ones(m.sum())
        k = lit * tex
        out[m] = row[16:19][None] * k[:, None]
    return out


def render_view(rows, rotation, origin, fx, fy, cx, cy, width, height, s, light, ambient, background):
    """(colour float32 (H, W, 3), depth float64 (H, W), index int32 (H, W))."""
    r = np.asarray(rotation, dtype=np.float64)
    ys, xs = np.mgrid[0:height, 0:width]
    xs, ys = xs.ravel().astype(np.float64), ys.ravel().astype(np.float64)

    def rays(u, v):
        c = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], axis=1)
        return np.stack([_dot(r[k][None], c) for k in range(3)], axis=1)

    o = np.broadcast_to(np.asarray(origin, dtype=np.float64), (len(xs), 3))
    offsets = [(i + 0.5) / s - 0.5 for i in range(s)]
    acc = np.zeros((len(xs), 3))
    for dy in offsets:
        for dx in offsets:
            acc = acc + shade(rows, o, rays(xs + dx, ys + dy), light, ambient, background)
    colour = (acc * (1.0 / (s * s))).astype(np.float32).reshape(height, width, 3)
    t, idx, _, _ = nearest(rows, o, rays(xs, ys))
    return colour, t.reshape(height, width), idx.astype(np.int32).reshape(height, width)
