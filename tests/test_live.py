"""The live pipeline: results equal the steps called directly on the same frames, frames are
dropped (and counted) when processing is behind, queues stay bounded, the matcher changes
only after validation, a dead or stalled source is reported without a crash, and stop()
ends every thread."""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np
import pytest

from stereors import GEDMapper, OccupancyGrid, StereoBM, fuse_occupancy, measure_gap, measure_objects, sources
from stereors.live import Pipeline, paced
from stereors.live import _steps as live_steps
from stereors.maps.stereo_occupancy import StereoOccupancyMapper
from stereors.matching.registry import resolve_matcher
from stereors.measure.terrain import TerrainMapper
from stereors.sources import Frame
from stereors.synthetic import seed000_rig

W, H = 160, 120


def bm(num_disparities: int = 32, block_size: int = 9) -> StereoBM:
    """The drop-in with the live "bm" defaults, set by hand (not through the live code)."""
    m = StereoBM.create(num_disparities, block_size)
    m.setUniquenessRatio(10)
    m.setSpeckleWindowSize(50)
    m.setSpeckleRange(2)
    return m


def gray(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image


def collect(p: Pipeline, n: int, timeout: float = 20.0) -> list:
    out, last, end = [], -1, time.monotonic() + timeout
    while len(out) < n and time.monotonic() < end:
        r = p.wait_next(last, timeout=0.5)
        if r is not None:
            out.append(r)
            last = r.index
    return out


PARAMS = {"numDisparities": 32, "blockSize": 9}


def test_results_equal_the_steps_called_directly():
    src = sources.synthetic(3, width=W, height=H)
    frames = list(src)
    rig = src.rig
    # A queue as long as the source: no frame is dropped, so the map integrates all three.
    with Pipeline(src, rig, steps=["depth", "ged", "occupancy"], matcher_params=PARAMS, queue_size=3) as p:
        results = collect(p, 3)
        stats = p.stats()
    assert [r.index for r in results] == [0, 1, 2]
    assert stats.frames_dropped == 0 and stats.frames_processed == 3
    match = resolve_matcher(bm())
    grids = []
    for f, r in zip(frames, results, strict=True):
        l, rr = gray(f.left), gray(f.right)
        d = match(l, rr)
        np.testing.assert_array_equal(r.disparity, d)
        with np.errstate(divide="ignore"):
            z = np.where(d > 0, np.float32(rig.focal_px * rig.baseline) / d, np.nan).astype(np.float32)
        np.testing.assert_allclose(r.depth, z, rtol=1e-6, equal_nan=True)
        ged = GEDMapper(rig, matcher=bm(), num_disparities=32, block_size=9, equalize=False).compute(f.left, f.right)
        np.testing.assert_array_equal(r.ged.min_depth, ged.min_depth)
        like = OccupancyGrid.empty((240, 240), resolution=0.05, origin=(-6.0, -6.0), frame="map")
        # The synthetic source knows its camera's mounting: the pipeline maps with that floor.
        one = StereoOccupancyMapper(
            rig, matcher=bm(), num_disparities=32, block_size=9, camera_height=0.3, pitch=np.radians(3.0)
        )
        grids.append(one.compute(f.left, f.right, like=like, pose=f.pose))
        assert r.pose == f.pose and set(r.timings) >= {"match", "ged", "occupancy", "total"}
        assert r.latency_ms > 0
    expected = OccupancyGrid.from_observations(grids)
    np.testing.assert_array_equal(results[-1].occupancy.data, expected.data)
    assert p._shared.extra_matches == 0  # the maps reused the pipeline's one match per pair


def test_measurement_steps_equal_direct_calls():
    src = sources.synthetic(2, width=W, height=H)
    frames, rig = list(src), src.rig
    with Pipeline(src, rig, steps=["objects", "gap", "terrain"], matcher_params=PARAMS, queue_size=2) as p:
        results = collect(p, 2)
    assert [r.index for r in results] == [0, 1]
    pts_all = []
    for f, r in zip(frames, results, strict=True):
        objs = measure_objects(f.left, f.right, rig, matcher=bm())
        assert [o.distance for o in r.objects] == [o.distance for o in objs]
        gap = measure_gap(gray(f.left), gray(f.right), rig, matcher=bm())
        assert (r.gap.found, r.gap.reason) == (gap.found, gap.reason)
        t = TerrainMapper(rig, turret_offset=(0.0, 0.0, 0.3), pitch=np.radians(3.0), matcher=bm())
        t.add(f.left, f.right, f.pose[2])
        pts_all.append((t.points + np.array([f.pose[0], f.pose[1], 0.0])).astype(np.float32))
    np.testing.assert_array_equal(results[-1].terrain[0], np.concatenate(pts_all))


def test_the_source_mounting_gives_the_floor_unless_the_user_gives_one():
    src = sources.synthetic(2, width=W, height=H)
    assert src.mounting == pytest.approx((0.3, np.radians(3.0)))
    with Pipeline(src, steps=["occupancy"], matcher_params=PARAMS, queue_size=2) as p:
        r = collect(p, 2)[-1]
    # 160x120 holds too little floor for a plane fit; the known mounting maps it anyway.
    assert r.occupancy is not None and int((r.occupancy.data >= 0).sum()) > 10
    assert p._maps.occupancy.mapper._fixed_ground.camera_height == pytest.approx(0.3)
    given = {"occupancy": {"camera_height": 0.5, "pitch": 10.0}}
    with Pipeline(src, steps=["occupancy"], matcher_params=PARAMS, step_params=given) as p:
        ground = p._maps.occupancy.mapper._fixed_ground
    assert (ground.camera_height, ground.pitch) == pytest.approx((0.5, np.radians(10.0)))
    # Frames without a source that knows the mounting: the floor is fitted (the wall's plane,
    # which wins first at 160x120, is set aside and the floor under it found).
    with Pipeline(paced(list(src), 50.0), src.rig, steps=["occupancy"], matcher_params=PARAMS) as p:
        r = collect(p, 1)[-1]
        assert p._maps.occupancy.mapper._fixed_ground is None
    assert int((r.occupancy.data >= 0).sum()) > 10


class _SlowSteps(live_steps.LiveSteps):
    def run(self, frame, timings, pool=None):
        time.sleep(0.04)
        return super().run(frame, timings, pool)


def test_frames_are_dropped_and_counted_when_processing_is_behind(monkeypatch):
    monkeypatch.setattr("stereors.live._pipeline.LiveSteps", _SlowSteps)
    src = paced(sources.synthetic(1, width=W, height=H), fps=200, loop=True, frames=60)
    with Pipeline(src, steps=["ged"], matcher_params=PARAMS) as p:
        end = time.monotonic() + 10
        while not p.stats().finished and time.monotonic() < end:
            time.sleep(0.05)
        s = p.stats()
        peaks = (p._inq.peak, p._midq.peak)
    assert s.finished and s.frames_in == 60
    assert s.frames_dropped > 20  # 200 fps in, about 25 fps out
    assert s.frames_processed + s.frames_dropped + s.frames_rejected == 60
    assert peaks[0] <= 1 and peaks[1] <= 1  # the queues never held more than their size
    assert s.fps > 0 and s.latency_ms_p95 >= s.latency_ms_median > 0 and "ged" in s.stage_ms


class _FailsOnFrame1(live_steps.LiveSteps):
    def run(self, frame, timings, pool=None):
        if frame.index == 1:
            raise RuntimeError("a bug in a step")
        return super().run(frame, timings, pool)


def test_a_step_failing_on_one_frame_is_reported_and_the_next_frames_go_on(monkeypatch):
    monkeypatch.setattr("stereors.live._pipeline.LiveSteps", _FailsOnFrame1)
    src = paced(sources.synthetic(1, width=W, height=H), fps=10, loop=True, frames=4)
    with Pipeline(src, steps=["ged"], matcher_params=PARAMS) as p:
        assert p.wait_next(0, timeout=10).index >= 2
        end = time.monotonic() + 10
        while not p.stats().finished and time.monotonic() < end:
            time.sleep(0.05)
        s = p.stats()
        assert p.running
    assert s.frames_rejected == 1 and s.frames_processed + s.frames_dropped == 3
    assert s.last_rejection == "frame 1: RuntimeError: a bug in a step"


def test_set_matcher_validates_before_changing_anything():
    src = paced(sources.synthetic(1, width=W, height=H), fps=40, loop=True, frames=400)
    with Pipeline(src, matcher_params=PARAMS) as p:
        before = p.matcher_settings()
        for params, kind, words in [
            ({"numDisparities": 20}, ValueError, ("numDisparities", "16")),
            ({"blockSize": 8}, ValueError, ("blockSize", "odd")),
            ({"blockSize": 9, "uniquenessRatio": -1}, ValueError, ("uniquenessRatio", "0 to 100")),
            ({"blockSize": "9"}, TypeError, ("blockSize", "integer")),
            ({"wibble": 1}, TypeError, ("wibble", "numDisparities")),
            ({"numDisparities": 160}, ValueError, ("image width 160",)),
        ]:
            with pytest.raises(kind) as e:
                p.set_matcher("bm", params)
            assert all(w in str(e.value) for w in words), str(e.value)
            assert p.matcher_settings() == before
        with pytest.raises(ValueError, match="matcher must be one of"):
            p.set_matcher("nope", {})
        first = p.wait_next(-1, timeout=10)
        assert first is not None and first.matcher_params["numDisparities"] == 32
        p.set_matcher("bm", {"numDisparities": 16})
        assert p.matcher_settings()[1]["numDisparities"] == 16 and p.matcher_settings()[1]["blockSize"] == 9
        changed, last = None, first.index
        end = time.monotonic() + 10
        while changed is None and time.monotonic() < end:
            r = p.wait_next(last, timeout=1)
            if r is not None:
                last = r.index
                if r.matcher_params["numDisparities"] == 16:
                    changed = r
    assert changed is not None
    f = next(iter(sources.synthetic(1, width=W, height=H)))
    np.testing.assert_array_equal(changed.disparity, resolve_matcher(bm(16, 9))(gray(f.left), gray(f.right)))
    assert not np.array_equal(changed.disparity, first.disparity, equal_nan=True)


def test_matcher_parameters_and_saved_file_read_by_the_drop_in_and_cv2(tmp_path):
    p = Pipeline(sources.synthetic(1, width=W, height=H), matcher="sgbm", matcher_params={"numDisparities": 48})
    names = [d["name"] for d in p.matcher_parameters("sgbm")]
    assert {"numDisparities", "blockSize", "P1", "P2", "uniquenessRatio", "speckleWindowSize", "mode"} <= set(names)
    nd = next(d for d in p.matcher_parameters("bm") if d["name"] == "numDisparities")
    assert (nd["min"], nd["max"], nd["step"], nd["type"]) == (16, 256, 16, "int")
    with pytest.raises(ValueError, match="P2 must be >= P1"):
        p.set_matcher("sgbm", {"P1": 900, "P2": 800})
    p.set_matcher("sgbm", {"P1": 300, "P2": 1200, "blockSize": 7})
    path = p.save_matcher(tmp_path / "sgbm.yml")
    from stereors import StereoSGBM

    ours = StereoSGBM.load(path)
    assert (ours.getNumDisparities(), ours.getP1(), ours.getP2(), ours.getBlockSize()) == (48, 300, 1200, 7)
    theirs = cv2.StereoSGBM.create()
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    theirs.read(fs.getFirstTopLevelNode())
    assert (theirs.getNumDisparities(), theirs.getP2(), theirs.getMode()) == (48, 1200, cv2.STEREO_SGBM_MODE_HH)
    # A file cv2 itself saved loads back into the pipeline, validated.
    bm_cv2 = cv2.StereoBM.create(32, 11)
    bm_cv2.setUniquenessRatio(7)
    bm_cv2.save(str(tmp_path / "bm.yml"))
    p.load_matcher(tmp_path / "bm.yml")
    name, params = p.matcher_settings()
    assert name == "bm" and (params["numDisparities"], params["blockSize"], params["uniquenessRatio"]) == (32, 11, 7)
    bm_cv2.setNumDisparities(24)  # not a multiple of 16: refused, nothing changes
    bm_cv2.save(str(tmp_path / "bad.yml"))
    with pytest.raises(ValueError, match="numDisparities"):
        p.load_matcher(tmp_path / "bad.yml")
    assert p.matcher_settings() == (name, params)


def test_a_camera_that_cannot_be_opened_is_reported_and_the_pipeline_keeps_running():
    rig = seed000_rig(W, H)
    with Pipeline(
        sources.camera("/nonexistent/stereors-camera.avi", "/nonexistent/other.avi"), rig, reconnect=0.2
    ) as p:
        end = time.monotonic() + 5
        while p.stats().error is None and time.monotonic() < end:
            time.sleep(0.05)
        s = p.stats()
        assert p.running and not s.source_alive
        assert "cannot open camera" in s.error
        assert p.latest() is None
    assert all(not t.is_alive() for t in p.threads())


class _Stalls:
    """Three frames, then nothing until released (a camera that stops delivering)."""

    def __init__(self) -> None:
        self.release = threading.Event()
        f = next(iter(sources.synthetic(1, width=W, height=H)))
        self.frames = [Frame(i, i / 10, f.left, f.right) for i in range(3)]

    def __iter__(self):
        yield from self.frames
        self.release.wait(10)


def test_a_source_that_stops_delivering_is_reported_with_the_time_of_its_last_frame():
    src = _Stalls()
    p = Pipeline(src, seed000_rig(W, H), matcher_params=PARAMS, stall_timeout=0.3, reconnect=None).start()
    try:
        assert p.wait_next(1, timeout=10).index == 2  # the last frame before the stall
        end = time.monotonic() + 5
        while "no frames since" not in (p.stats().error or "") and time.monotonic() < end:
            time.sleep(0.05)
        s = p.stats()
        assert "no frames since " + time.strftime("%H:%M", time.localtime(s.last_frame_time)) in s.error
        assert p.running and s.frames_in == 3 and s.frames_processed + s.frames_dropped == 3
    finally:
        src.release.set()
        assert p.stop()
    assert all(not t.is_alive() for t in p.threads()) and not p.running


def test_a_rig_of_another_size_is_a_clear_error():
    with pytest.raises(ValueError, match="rig is for 320x240 images but the source delivers 160x120"):
        Pipeline(sources.synthetic(2, width=W, height=H), seed000_rig(320, 240)).start()
    # A source that does not say its size: the frames are refused and the pipeline says why.
    frames = list(sources.synthetic(2, width=W, height=H))
    with Pipeline(frames, seed000_rig(320, 240)) as p:
        end = time.monotonic() + 5
        while not p.stats().finished and time.monotonic() < end:
            time.sleep(0.05)
        s = p.stats()
    assert s.frames_rejected >= 1 and s.frames_rejected + s.frames_dropped == 2 and s.frames_processed == 0
    assert "rig is for 320x240 images but the source delivers 160x120 frames" in s.error


def test_the_stereo_map_is_made_over_the_lidar_map_and_fused_into_it():
    src = sources.synthetic(1, width=W, height=H)
    f, rig = next(iter(src)), src.rig
    lidar = OccupancyGrid.empty((60, 80), resolution=0.05, origin=(-1.0, -1.5))
    data = lidar.data.copy()
    data[:, :40] = 0  # the LIDAR saw the near half free
    data[30, 10:20] = 100
    lidar = OccupancyGrid(data, 0.05, (-1.0, -1.5), "map")
    with Pipeline(src, rig, steps=["occupancy"], matcher_params=PARAMS, lidar_map=lidar) as p:
        r = p.wait_next(-1, timeout=20)
    camera = StereoOccupancyMapper(
        rig, matcher=bm(), num_disparities=32, block_size=9, camera_height=0.3, pitch=np.radians(3.0)
    )
    grid = OccupancyGrid.from_observations([camera.compute(f.left, f.right, like=lidar, pose=f.pose)])
    assert r.occupancy.shape == (60, 80) and r.occupancy.origin == lidar.origin
    np.testing.assert_array_equal(r.occupancy.data, fuse_occupancy(lidar.data, grid.data))
    assert (r.occupancy.data[30, 10:20] == 100).all()


def test_bad_arguments():
    src = sources.synthetic(1, width=W, height=H)
    with pytest.raises(ValueError, match="steps must be from"):
        Pipeline(src, steps=["disparity", "wings"])
    with pytest.raises(TypeError, match="rig_or_calibration"):
        Pipeline(src, rig_or_calibration=3)
    with pytest.raises(TypeError, match="ged"):
        Pipeline(src, steps=["ged"], step_params={"ged": {"wibble": 2}})
    with pytest.raises(ValueError, match="lidar_map needs"):
        Pipeline(src, lidar_map=OccupancyGrid.empty((10, 10), resolution=0.05))
