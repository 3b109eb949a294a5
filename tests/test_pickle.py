"""Every public class crosses a process boundary (process pools, Dask workers): instances
pickle, come back equal in what they hold, and keep working; caches are rebuilt, not sent.
Also checks the matcher contract's picklability and that every public class is covered."""

from __future__ import annotations

import inspect
import pickle

import numpy as np
import pytest

import stereors
from stereors import synthetic
from stereors.matching import resolve_matcher

ROOM = synthetic.room_with_obstacles()
PLANE = synthetic.plane_at(1.5)


def roundtrip(obj):
    return pickle.loads(pickle.dumps(obj))


def assert_same(a, b, where="") -> None:
    """Equal held state, recursively through attributes, tuples, lists and dicts (NaN == NaN)."""
    if isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
        assert a.flags.writeable == b.flags.writeable, f"{where}: writeable flag changed"
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, float):
        assert a == b or (a != a and b != b), where
    elif isinstance(a, (int, str, bool, type(None))):
        assert a == b, where
    elif hasattr(a, "__dict__") and not callable(a):
        assert type(a) is type(b), where
        for k, v in vars(a).items():
            if not k.startswith("__"):
                assert_same(v, getattr(b, k), f"{where}.{k}")


def instances(data_root):
    from calibration_views import PATTERN, SQUARE, stereo_views
    from stereors.calibration import Rectifier, RejectionReason, calibrate_stereo
    from stereors.measure.terrain import PAPER_BINS

    rig = ROOM.rig
    ged = stereors.GEDMapper(rig)
    occ = stereors.StereoOccupancyMapper(rig)
    occupancy = occ.compute_all(ROOM.left, ROOM.right)
    terrain = stereors.TerrainMapper(rig, turret_offset=(0.0, 0.0, 0.3), pitch=0.05)
    terrain.add(PLANE.left, PLANE.right, 0.0)
    blobs = synthetic.blobs()
    objs = stereors.measure_objects(blobs.left, blobs.right, blobs.rig)
    gap_frame = synthetic.gap()
    gap = stereors.measure_gap(gap_frame.left, gap_frame.right, gap_frame.rig)
    _, lefts, rights = stereo_views(8, seed=3)
    lefts[0] = np.zeros_like(lefts[0])  # no board: one rejected view
    calib = calibrate_stereo(lefts, rights, pattern=PATTERN, square_size=SQUARE)
    rectifier = Rectifier(calib)
    return {
        "StereoRig": rig,
        "StereoBM": stereors.StereoBM_create(32, 9),
        "StereoSGBM": stereors.StereoSGBM_create(0, 32, 5),
        "GEDMapper": ged,
        "GEDConfig": ged.config,
        "StereoOccupancyConfig": occ.config,
        "GEDMap": ged.compute(ROOM.left, ROOM.right),
        "StereoOccupancyMapper": occ,
        "StereoOccupancy": occupancy,
        "OccupancyGrid": occupancy.grid,
        "GroundFit": occupancy.ground,
        "GroundPlane": occupancy.ground.plane,
        "TerrainMapper": terrain,
        "DistanceBin": PAPER_BINS[0],
        "ObjectMeasurements": objs,
        "ObjectMeasurement": objs[0],
        "GapMeasurement": gap,
        "GapFrame": gap.frames[0],
        "StereoError": stereors.StereoError("x"),
        "DenseStereo": stereors.DenseStereo(num_disparities=32, preset="fast"),
        "DenseResult": stereors.DenseStereo(num_disparities=32, preset="fast").compute(PLANE.left, PLANE.right),
        "StereoCalibration": calib,
        "CalibrationView": calib.views[0],
        "RejectedView": calib.rejected[0],
        "RejectionReason": RejectionReason(calib.rejected[0].reason),
        "Rectifier": rectifier,
        "RectifiedPair": rectifier.rectify(lefts[1], rights[1]),
        "HokuyoLog": stereors.read_hokuyo_log(data_root / "lidar2d_breezyslam_mines" / "exp2.dat"),
    }


@pytest.fixture(scope="module")
def made(test_data):
    return {k: v for k, v in instances(test_data).items() if v is not None}


def test_instances_pickle(made):
    for name, obj in made.items():
        back = roundtrip(obj)
        assert type(back) is type(obj), name
        if not isinstance(obj, BaseException):
            assert_same(obj, back, name)


def test_drop_ins_compute_the_same_after_pickling(made):
    for name in ("StereoBM", "StereoSGBM"):
        m = made[name]
        np.testing.assert_array_equal(roundtrip(m).compute(ROOM.left, ROOM.right), m.compute(ROOM.left, ROOM.right))
    dense = made["DenseStereo"]
    np.testing.assert_array_equal(
        roundtrip(dense).compute(PLANE.left, PLANE.right).disparity, made["DenseResult"].disparity
    )


def test_mappers_compute_the_same_after_pickling(made):
    ged = made["GEDMapper"]
    np.testing.assert_array_equal(roundtrip(ged).compute(ROOM.left, ROOM.right).min_depth, made["GEDMap"].min_depth)
    occ = made["StereoOccupancyMapper"]
    np.testing.assert_array_equal(
        roundtrip(occ).compute_all(ROOM.left, ROOM.right).grid.data, made["StereoOccupancy"].grid.data
    )
    terrain = roundtrip(made["TerrainMapper"])
    terrain.add(PLANE.left, PLANE.right, np.pi)
    assert len(terrain.frames) == 2


def test_stereo_error_pickles_as_stereors_error():
    e = stereors.StereoError("bad")
    e.code = -215  # type: ignore[attr-defined]
    back = roundtrip(e)
    assert type(back) is stereors.StereoError and back.args == ("bad",) and back.code == -215
    assert stereors.StereoError.__module__ == "stereors"


@pytest.mark.parametrize("name", sorted(stereors.matching.MATCHERS))
def test_resolved_matchers_pickle_and_agree(name):
    m = resolve_matcher(name, num_disparities=32, block_size=9)
    np.testing.assert_array_equal(roundtrip(m)(PLANE.left, PLANE.right), m(PLANE.left, PLANE.right))


def test_every_public_class_is_covered(made):
    classes = {n for n in stereors.__all__ if inspect.isclass(getattr(stereors, n))}
    missing = classes - set(made)
    assert not missing, f"public classes without a pickle check: {sorted(missing)}"


def test_mapper_settings_are_frozen_validated_config_dataclasses():
    import dataclasses

    for mapper_cls, config_cls in (
        (stereors.GEDMapper, stereors.GEDConfig),
        (stereors.StereoOccupancyMapper, stereors.StereoOccupancyConfig),
    ):
        assert mapper_cls.Config is config_cls and dataclasses.is_dataclass(config_cls)
        config = config_cls(num_disparities=64)
        mapper = mapper_cls(ROOM.rig, config, block_size=7)
        assert mapper.config == dataclasses.replace(config, block_size=7)
        assert (mapper.num_disparities, mapper.block_size) == (64, 7)
        with pytest.raises(dataclasses.FrozenInstanceError):
            mapper.config.block_size = 9  # type: ignore[misc]
        with pytest.raises(AttributeError, match="frozen"):
            mapper.block_size = 9
        with pytest.raises(ValueError, match="num_disparities"):
            config_cls(num_disparities=0)
        with pytest.raises(TypeError, match="no_such_setting"):
            mapper_cls(ROOM.rig, no_such_setting=1)
        with pytest.raises(TypeError, match="config"):
            mapper_cls(ROOM.rig, {"block_size": 7})
        assert roundtrip(mapper).config == mapper.config
