"""Bad input to stereors.synthetic: a TypeError or ValueError that names the argument, a
warning instead of a silent all-NaN result, never a panic or a hang."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereors import StereoRig
from stereors import synthetic as syn
from stereors.synthetic import (
    Box,
    CheckerTexture,
    Cylinder,
    Disc,
    Material,
    NoiseTexture,
    Plane,
    Rectangle,
    Scene,
    SceneObject,
    StereoCamera,
)

NAN = float("nan")


def _box_scene():
    return Scene((SceneObject("box", (Box.on_floor(2.0, 0.0, (0.5, 0.5, 0.5)),)),))


@pytest.mark.parametrize(
    "call, exc, word",
    [
        (lambda: syn.plane_at(0.0), ValueError, "distance"),
        (lambda: syn.plane_at(-1.0), ValueError, "distance"),
        (lambda: syn.plane_at(NAN), ValueError, "distance"),
        (lambda: syn.plane_at("1"), TypeError, "distance"),
        (lambda: syn.plane_at(1.0, width=0), ValueError, "width"),
        (lambda: syn.plane_at(1.0, height=-5), ValueError, "height"),
        (lambda: syn.plane_at(1.0, width=32.5), TypeError, "width"),
        (lambda: syn.plane_at(1.0, rig="rig"), TypeError, "rig"),
        (lambda: syn.plane_at(1.0, seed=-1), ValueError, "seed"),
        (lambda: syn.plane_at(1.0, supersample=0), ValueError, "supersample"),
        (lambda: syn.plane_at(1.0, supersample=17), ValueError, "supersample"),
        (lambda: syn.plane_at(1.0, supersample=2.0), TypeError, "supersample"),
        (lambda: syn.plane_at(1.0, noise=-1.0), ValueError, "noise"),
        (lambda: syn.plane_at(1.0, noise=NAN), ValueError, "noise"),
        (lambda: syn.plane_at(1.0, right_gain=0.0), ValueError, "right_gain"),
        (lambda: syn.room_with_obstacles(width=-320), ValueError, "width"),
        (lambda: syn.gap(0.0), ValueError, "width"),
        (lambda: syn.gap(0.22, -0.27), ValueError, "near_edge"),
        (lambda: syn.gap(NAN), ValueError, "width"),
        (lambda: syn.gap(0.22, image_width=0), ValueError, "width"),
        (lambda: syn.table_above_lidar(lidar_height=0.0), ValueError, "lidar_height"),
        (lambda: syn.table_above_lidar(lidar_height=0.6), ValueError, "lidar_height"),
        (lambda: syn.turret_sweep([]), ValueError, "angles"),
        (lambda: syn.turret_sweep([0.0, NAN]), ValueError, "angles"),
        (lambda: syn.turret_sweep(1.0), TypeError, "angles"),
        (lambda: syn.turret_sweep(["a"]), TypeError, "angles"),
        (lambda: syn.chessboard_views(0), ValueError, "n"),
        (lambda: syn.chessboard_views(2, square=0.0), ValueError, "square"),
        (lambda: syn.chessboard_views(2, square=NAN), ValueError, "square"),
        (lambda: syn.chessboard_views(2, seed=-1), ValueError, "seed"),
        (lambda: syn.chessboard_views(2, width=10), ValueError, "width"),
        (lambda: syn.seed000_rig(0, 240), ValueError, "width"),
        (lambda: syn.seed000_rig(320, 240, baseline=0.0), ValueError, "baseline"),
        (lambda: syn.seed000_rig(320, 240, baseline=-0.07), ValueError, "baseline"),
        (lambda: syn.rig_with_fov(320, 240, math.pi), ValueError, "vertical_fov"),
        (lambda: syn.rig_with_fov(320, 240, 0.0), ValueError, "vertical_fov"),
        (lambda: StereoRig(428.0, 0.0, 160, 120, 320, 240), ValueError, "baseline"),
    ],
)
def test_ready_made_scenes_reject_bad_parameters(call, exc, word):
    with pytest.raises(exc, match=word):
        call()


@pytest.mark.parametrize(
    "call, exc, word",
    [
        (lambda: Box((0, 0, 0), (0.0, 1, 1)), ValueError, "size"),
        (lambda: Box((0, 0, 0), (-1.0, 1, 1)), ValueError, "size"),
        (lambda: Box((0, 0, 0), (1, 1)), TypeError, "size"),
        (lambda: Box((0, NAN, 0), (1, 1, 1)), ValueError, "centre"),
        (lambda: Box((0, 0, 0), (1, 1, 1), yaw=NAN), ValueError, "yaw"),
        (lambda: Box("origin", (1, 1, 1)), TypeError, "centre"),
        (lambda: Box((0, 0), (1, 1, 1)), ValueError, "centre"),
        (lambda: Cylinder((0, 0, 0), 0.0, 1.0), ValueError, "radius"),
        (lambda: Cylinder((0, 0, 0), 0.1, NAN), ValueError, "height"),
        (lambda: Disc((0, 0, 0), (1, 0, 0), -0.1), ValueError, "radius"),
        (lambda: Disc((0, 0, 0), (0, 0, 0), 0.1), ValueError, "normal"),
        (lambda: Plane((0, 0, 0), (0, 0, 0)), ValueError, "normal"),
        (lambda: Rectangle((0, 0, 0), (1, 0, 0), 0.0, 1.0), ValueError, "width"),
        (lambda: Rectangle((0, 0, 0), (0, 0, 1), 1.0, 1.0, up=(0, 0, 1)), ValueError, "up"),
        (lambda: Plane(material="red"), TypeError, "material"),
        (lambda: Material((1.5, 0, 0)), ValueError, "colour"),
        (lambda: Material((0.5, 0.5)), TypeError, "colour"),
        (lambda: Material(texture="noise"), TypeError, "texture"),
        (lambda: Material(emissive=1), TypeError, "emissive"),
        (lambda: NoiseTexture(scale=0.0), ValueError, "scale"),
        (lambda: NoiseTexture(contrast=1.5), ValueError, "contrast"),
        (lambda: NoiseTexture(seed=-3), ValueError, "seed"),
        (lambda: CheckerTexture(square=-0.02), ValueError, "square"),
        (lambda: Scene(()), ValueError, "empty"),
        (lambda: Scene([Plane()]), TypeError, "SceneObject"),
        (lambda: Scene((SceneObject("a", (Plane(),)), SceneObject("a", (Plane(),)))), ValueError, "unique"),
        (lambda: Scene((SceneObject("a", (Plane(),)),), light=(0, 0, 0)), ValueError, "light"),
        (lambda: Scene((SceneObject("a", (Plane(),)),), ambient=2.0), ValueError, "ambient"),
        (lambda: SceneObject("a", ()), ValueError, "parts"),
        (lambda: SceneObject("", (Plane(),)), TypeError, "name"),
        (lambda: SceneObject("a", ("plane",)), TypeError, "parts"),
        (lambda: StereoCamera("rig"), TypeError, "rig"),
        (lambda: StereoCamera(syn.seed000_rig(), camera_height=0.0), ValueError, "camera_height"),
        (lambda: StereoCamera(syn.seed000_rig(), camera_height=NAN), ValueError, "camera_height"),
        (lambda: StereoCamera(syn.seed000_rig(), pitch=math.pi / 2), ValueError, "pitch"),
        (lambda: StereoCamera(syn.seed000_rig(), x=NAN), ValueError, "x"),
    ],
)
def test_scene_description_rejects_bad_values(call, exc, word):
    with pytest.raises(exc, match=word):
        call()


def test_camera_inside_a_box_is_named():
    scene = Scene((SceneObject("crate", (Box.on_floor(0.0, 0.0, (1.0, 1.0, 1.0)),)),))
    with pytest.raises(ValueError, match="camera.*inside object 'crate'"):
        syn.render_stereo(scene, StereoCamera(syn.seed000_rig(32, 24), camera_height=0.3))
    with pytest.raises(ValueError, match="pose.*inside object 'crate'"):
        syn.lidar_scan(scene, (0.0, 0.0, 0.0))


def test_camera_seeing_nothing_warns():
    scene = Scene((SceneObject("box", (Box.on_floor(-3.0, 0.0, (0.5, 0.5, 0.5)),)),))
    with pytest.warns(RuntimeWarning, match="sees nothing"):
        frame = syn.render_stereo(scene, StereoCamera(syn.seed000_rig(32, 24), camera_height=0.3))
    assert np.isnan(frame.disparity).all()


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        (dict(fov=0.0), ValueError, "fov"),
        (dict(fov=7.0), ValueError, "fov"),
        (dict(resolution=0.0), ValueError, "resolution"),
        (dict(resolution=1e-9), ValueError, "resolution"),
        (dict(max_range=-1.0), ValueError, "max_range"),
        (dict(max_range=NAN), ValueError, "max_range"),
        (dict(height=0.0), ValueError, "height"),
        (dict(pose=(0.0, 0.0)), TypeError, "pose"),
        (dict(pose=(0.0, NAN, 0.0)), ValueError, "pose"),
        (dict(scene="room"), TypeError, "scene"),
    ],
)
def test_lidar_scan_rejects_bad_parameters(kwargs, exc, word):
    args = dict(scene=_box_scene(), pose=(0.0, 0.0, 0.0))
    args.update(kwargs)
    with pytest.raises(exc, match=word):
        syn.lidar_scan(**args)


def test_lidar_scan_hitting_nothing_warns():
    with pytest.warns(RuntimeWarning, match="no LIDAR beam"):
        scan = syn.lidar_scan(_box_scene(), (0.0, 0.0, math.pi), fov=0.5, max_range=5.0)
    assert np.isinf(scan.ranges).all()


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        (dict(bounds=(0, 1, 0)), TypeError, "bounds"),
        (dict(bounds=(1, 0, 0, 1)), ValueError, "bounds"),
        (dict(bounds=(0, 1, 0, NAN)), ValueError, "bounds"),
        (dict(resolution=0.0), ValueError, "resolution"),
        (dict(resolution=1e-6), ValueError, "resolution"),
        (dict(z_min=1.0, z_max=0.0), ValueError, "z_max"),
    ],
)
def test_obstacle_footprint_rejects_bad_parameters(kwargs, exc, word):
    args = dict(bounds=(0.0, 4.0, -1.0, 1.0))
    args.update(kwargs)
    with pytest.raises(exc, match=word):
        syn.obstacle_footprint(_box_scene(), **args)


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        (dict(rotation=np.eye(2)), ValueError, "rotation"),
        (dict(rotation=2 * np.eye(3)), ValueError, "orthonormal"),
        (dict(origin=(0, 0)), ValueError, "origin"),
        (dict(fx=0.0), ValueError, "fx"),
        (dict(cy=NAN), ValueError, "cy"),
        (dict(width=0), ValueError, "width"),
        (dict(width=1 << 20, height=1 << 20), ValueError, "size"),
        (dict(scene=None), TypeError, "scene"),
    ],
)
def test_render_view_rejects_bad_parameters(kwargs, exc, word):
    args = dict(
        scene=_box_scene(),
        rotation=np.eye(3),
        origin=(0.0, 0.0, 0.3),
        fx=10.0,
        fy=10.0,
        cx=4.0,
        cy=3.0,
        width=8,
        height=6,
    )
    args.update(kwargs)
    with pytest.raises(exc, match=word):
        syn.render_view(**args)


def test_render_stereo_rejects_wrong_types():
    with pytest.raises(TypeError, match="camera"):
        syn.render_stereo(_box_scene(), syn.seed000_rig())
    with pytest.raises(TypeError, match="scene"):
        syn.render_stereo([Plane()], StereoCamera(syn.seed000_rig()))


@pytest.mark.parametrize(
    "points, exc",
    [
        (np.zeros((4, 2)), ValueError),
        ([[0, 0, NAN]], ValueError),
        ("xyz", TypeError),
        (np.zeros((2, 2, 3)), ValueError),
    ],
)
def test_projection_rejects_bad_points(points, exc):
    with pytest.raises(exc, match="points"):
        StereoCamera(syn.seed000_rig()).project_left(points)


def test_projection_puts_a_point_ahead_on_the_principal_point():
    cam = StereoCamera(syn.seed000_rig(), camera_height=0.5)
    u, v, z = cam.project_left(cam.left_origin + np.array([2.0, 0.0, 0.0]))
    assert (u[0], v[0], z[0]) == pytest.approx((159.5, 119.5, 2.0))


def test_frame_lookup_of_unknown_object_is_a_key_error():
    frame = syn.plane_at(1.0, width=32, height=24)
    with pytest.raises(KeyError):
        frame.object("sofa")
    with pytest.raises(KeyError):
        frame.mask("sofa")


@pytest.mark.parametrize("size", [2**31, 2**64, 2**1024, 40000, 0])
@pytest.mark.parametrize("name", ["width", "height"])
def test_image_sizes_beyond_what_opencv_takes_are_a_value_error(name, size):
    # Not an OverflowError from the renderer's FFI or from float conversion.
    for scene in (syn.plane_at, syn.turret_sweep):
        with pytest.raises(ValueError, match=name):
            scene(**{name: size})
