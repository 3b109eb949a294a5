"""The synthetic-scene kernels (ray casting, textures, rendering) against the numpy
reference in reference_synthetic.py, on generated scenes and cameras."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference_synthetic as ref
from stereors import _core, synthetic
from stereors.synthetic import Box, CheckerTexture, Cylinder, Disc, Material, NoiseTexture, Plane, Rectangle, Scene

coord = st.floats(-1.0, 1.0, allow_nan=False)
size = st.floats(0.05, 0.8, allow_nan=False)
unit = st.tuples(coord, coord, coord).filter(lambda v: math.sqrt(sum(c * c for c in v)) > 0.1)
colour = st.tuples(*[st.floats(0.0, 1.0)] * 3)
texture = st.one_of(
    st.none(),
    st.builds(NoiseTexture, st.floats(0.01, 0.2), st.floats(0.0, 1.0), st.integers(0, 1000)),
    st.builds(CheckerTexture, st.floats(0.01, 0.2), st.floats(0.0, 1.0)),
)
material = st.builds(Material, colour, texture, st.booleans())
ahead = st.tuples(st.floats(-0.8, 0.8), st.floats(-0.8, 0.8), st.floats(0.5, 3.0))


@st.composite
def primitive(draw):
    kind = draw(st.integers(0, 4))
    m = draw(material)
    c = draw(ahead)
    if kind == 0:
        return Plane(c, draw(unit), m)
    if kind == 1:
        n = draw(unit)
        up = draw(unit.filter(lambda u: abs(np.dot(u, n)) / (np.linalg.norm(u) * np.linalg.norm(n)) < 0.95))
        return Rectangle(c, n, draw(size), draw(size), up, m)
    if kind == 2:
        return Disc(c, draw(unit), draw(size), m)
    if kind == 3:
        return Box(c, (draw(size), draw(size), draw(size)), draw(st.floats(-3.2, 3.2)), m)
    return Cylinder(c, draw(st.floats(0.01, 0.4)), draw(size), m)


scenes = st.lists(primitive(), min_size=1, max_size=4).map(lambda ps: Scene.of(*ps))


def _rotation(yaw: float, pitch: float) -> np.ndarray:
    # Camera looks along +z of the world for yaw = pitch = 0.
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    return ry @ rx


@given(
    scene=scenes,
    yaw=st.floats(-0.5, 0.5),
    pitch=st.floats(-0.5, 0.5),
    w=st.integers(1, 7),
    h=st.integers(1, 6),
    s=st.integers(1, 3),
    f=st.floats(2.0, 20.0),
)
def test_render_view_equals_reference(scene, yaw, pitch, w, h, s, f):
    rows, _ = scene.packed()
    rot = _rotation(yaw, pitch)
    origin = [0.01, -0.02, -0.5]
    args = (rot.tolist(), origin, f, f * 1.1, (w - 1) / 2, (h - 1) / 2, w, h, s, list(scene.light), scene.ambient, 0.2)
    colour, depth, index = _core.render_view(rows, *args)
    r_colour, r_depth, r_index = ref.render_view(rows, *args)
    np.testing.assert_array_equal(index, r_index)
    np.testing.assert_allclose(depth, r_depth, rtol=1e-12, atol=0)
    np.testing.assert_allclose(colour, r_colour, rtol=0, atol=1e-6)


@given(scene=scenes, n=st.integers(1, 30), data=st.data())
def test_cast_rays_equals_reference(scene, n, data):
    rows, _ = scene.packed()
    o = np.array(data.draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)))
    d = np.array(data.draw(st.lists(unit, min_size=n, max_size=n)))
    t, index = _core.cast_rays(rows, o, d)
    r_t, r_index, _, _ = ref.nearest(rows, o, d)
    np.testing.assert_array_equal(index, r_index)
    np.testing.assert_allclose(t, r_t, rtol=1e-12, atol=0)


def test_noise_texture_equals_reference_on_a_wall():
    # A whole textured wall, seen straight on: every pixel's colour is the reference texture.
    m = Material((0.5, 0.5, 0.5), NoiseTexture(0.05, 1.0, 7))
    scene = Scene.of(Plane((0.0, 0.0, 2.0), (0.0, 0.0, -1.0), m), ambient=1.0)
    rows, _ = scene.packed()
    args = (np.eye(3).tolist(), [0.0, 0.0, 0.0], 50.0, 50.0, 15.5, 11.5, 32, 24, 1, [0.0, 0.0, -1.0], 1.0, 0.0)
    colour, _, _ = _core.render_view(rows, *args)
    r_colour, _, _ = ref.render_view(rows, *args)
    np.testing.assert_allclose(colour, r_colour, atol=1e-6)
    assert colour.std() > 0.05  # the texture is really there


def test_render_does_not_depend_on_thread_count():
    code = (
        "import numpy as np, sys; from stereors import synthetic;"
        "f = synthetic.room_with_obstacles(width=160, height=120);"
        "sys.stdout.write(str(int(np.int64(f.left.astype(np.int64).sum()))) + ' ' + repr(float(np.nansum(f.depth))))"
    )
    outs = set()
    for threads in ("1", "2", "3"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        outs.add(
            subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
        )
    assert len(outs) == 1


def test_render_view_of_synthetic_scene_matches_reference_with_culling():
    # The tile culling must never change a pixel: a real scene at a small size.
    frame = synthetic.table_above_lidar(width=40, height=30)
    rows, _ = frame.scene.packed()
    cam = frame.camera
    r = frame.rig
    args = (
        cam.rotation.tolist(),
        cam.left_origin.tolist(),
        r.focal_px,
        r.focal_px,
        r.cx,
        r.cy,
        r.width,
        r.height,
        1,
        list(frame.scene.light),
        frame.scene.ambient,
        frame.scene.background,
    )
    colour, depth, index = _core.render_view(rows, *args)
    r_colour, r_depth, r_index = ref.render_view(rows, *args)
    np.testing.assert_array_equal(index, r_index)
    np.testing.assert_allclose(depth, r_depth, rtol=1e-12)
    np.testing.assert_allclose(colour, r_colour, atol=1e-6)


@pytest.mark.parametrize("bad", [np.zeros((1, 23)), np.full((1, 24), np.nan)])
def test_kernel_rejects_malformed_rows(bad):
    with pytest.raises(ValueError):
        _core.cast_rays(bad, np.zeros((1, 3)), np.ones((1, 3)))
