"""Every stereo source yields the frames that reading the files directly gives: image
folders, videos, side-by-side videos, ROS 1 / ROS 2 bags (made here from the real pairs with
rosbags' writers), the synthetic stream; and each bad input fails with one clear error."""

from __future__ import annotations

import pickle
from pathlib import Path

import cv2
import numpy as np
import pytest

from recordings import LEFT_TOPIC, RIGHT_TOPIC, bayer_rggb, real_pairs, write_bag, write_folder, write_video
from stereors import StereoError, sources
from stereors.synthetic import seed000_rig

N = 4


@pytest.fixture(scope="module")
def pairs(test_data: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    return real_pairs(test_data, N)


def test_folder_yields_the_files_as_cv2_reads_them(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path, pairs)
    src = sources.folder(str(tmp_path / "left" / "*.png"), str(tmp_path / "right" / "*.png"))
    frames = list(src)
    assert len(src) == N and [f.index for f in frames] == list(range(N))
    for f, (lf, rf) in zip(frames, src.pairs, strict=False):
        assert np.array_equal(f.left, cv2.imread(lf, cv2.IMREAD_ANYCOLOR))
        assert np.array_equal(f.right, cv2.imread(rf, cv2.IMREAD_ANYCOLOR))
        assert f.timestamp == pytest.approx(f.index / 10.0)


def test_folder_pairs_by_number_not_by_position(tmp_path: Path, pairs) -> None:
    # Left numbered 0..3, right 1..4 plus 0: by number, left 3 pairs right 3 whatever the order.
    write_folder(tmp_path, pairs)
    (tmp_path / "right" / "right_0003.png").rename(tmp_path / "right" / "right_3.png")
    src = sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*"), match="number")
    assert [Path(r).name for _, r in src.pairs][3] == "right_3.png"
    assert np.array_equal(list(src)[3].right, pairs[3][1])


def test_folder_mismatch_names_the_first_unmatched_file(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path, pairs)
    (tmp_path / "right" / "right_0002.png").unlink()
    with pytest.raises(StereoError, match=r"left file .*left_0002\.png has no right file numbered 2"):
        sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*"))
    with pytest.raises(
        StereoError, match=r"4 left files but 3 right files; first unmatched left file: .*left_0003\.png"
    ):
        sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*"), match="order")


def test_folder_empty_and_unreadable(tmp_path: Path, pairs) -> None:
    with pytest.raises(StereoError, match="matches no file"):
        sources.folder(str(tmp_path / "nothing*.png"), str(tmp_path / "x*.png"))
    write_folder(tmp_path, pairs[:2])
    (tmp_path / "left" / "left_0001.png").write_bytes(b"not a png")
    src = sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*"))
    with pytest.raises(StereoError, match=r"cannot read image .*left_0001\.png"):
        list(src)


def test_sizes_that_change_within_a_source_are_an_error(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path, pairs[:3])
    small = pairs[2][0][:32, :48]
    cv2.imwrite(str(tmp_path / "left" / "left_0002.png"), small)
    cv2.imwrite(str(tmp_path / "right" / "right_0002.png"), small)
    with pytest.raises(StereoError, match="frame 2 is 48x32 but the source's first frame was 96x64"):
        list(sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*")))
    cv2.imwrite(str(tmp_path / "right" / "right_0001.png"), small)
    with pytest.raises(StereoError, match="frame 1 left is 96x64 but right is 48x32"):
        list(sources.folder(str(tmp_path / "left" / "*"), str(tmp_path / "right" / "*")))


def _video_frames(path: Path) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        out.append(img)
    cap.release()
    return out


def test_two_videos_and_side_by_side_and_top_bottom(tmp_path: Path, pairs) -> None:
    lv = write_video(tmp_path / "left.avi", [l for l, _ in pairs])
    rv = write_video(tmp_path / "right.avi", [r for _, r in pairs])
    direct_l, direct_r = _video_frames(lv), _video_frames(rv)
    frames = list(sources.video(lv, rv))
    assert len(frames) == N
    for f, dl, dr in zip(frames, direct_l, direct_r, strict=False):
        assert np.array_equal(f.left, dl) and np.array_equal(f.right, dr)
    assert [round(f.timestamp, 6) for f in frames] == [0.0, 0.1, 0.2, 0.3]
    sbs = write_video(tmp_path / "sbs.avi", [np.hstack(p) for p in pairs])
    tb = write_video(tmp_path / "tb.avi", [np.vstack(p) for p in pairs])
    for path, layout, axis in ((sbs, "side-by-side", 1), (tb, "top-bottom", 0)):
        direct = _video_frames(path)
        got = list(sources.side_by_side(path, layout=layout))
        assert len(got) == N
        for f, img in zip(got, direct, strict=False):
            assert np.array_equal(np.concatenate([f.left, f.right], axis=axis), img)
    # A lossless codec: the halves are the original pair.
    assert np.array_equal(got[2].left, pairs[2][0])


def test_videos_of_different_lengths_are_noted(tmp_path: Path, pairs) -> None:
    lv = write_video(tmp_path / "left.avi", [l for l, _ in pairs])
    rv = write_video(tmp_path / "right.avi", [r for _, r in pairs[:3]])
    src = sources.video(lv, rv)
    assert len(list(src)) == 3 and "last 1 of the longer one are not used" in src.notes[0]


def test_video_errors(tmp_path: Path) -> None:
    with pytest.raises(StereoError, match="does not exist"):
        sources.side_by_side(tmp_path / "missing.avi")
    bad = tmp_path / "bad.avi"
    bad.write_bytes(b"\0" * 100)
    with pytest.raises(StereoError, match="bad.avi"):
        sources.side_by_side(bad)
    with pytest.raises(StereoError, match="even width"):
        sources.split_pair(np.zeros((4, 5), np.uint8))


@pytest.mark.parametrize("kind", ["ros1", "mcap", "sqlite3"])
@pytest.mark.parametrize("encoding", ["mono8", "bgr8", "rgb8"])
def test_bags_of_raw_images(tmp_path: Path, pairs, kind: str, encoding: str) -> None:
    path = write_bag(tmp_path / ("rec.bag" if kind == "ros1" else "rec"), pairs, kind=kind, encoding=encoding)
    src = sources.bag(path, LEFT_TOPIC, RIGHT_TOPIC)
    frames = list(src)
    assert len(frames) == N and src.notes == []
    for f, (l, r) in zip(frames, pairs, strict=False):
        if encoding == "mono8":
            l, r = cv2.cvtColor(l, cv2.COLOR_BGR2GRAY), cv2.cvtColor(r, cv2.COLOR_BGR2GRAY)
        assert np.array_equal(f.left, l) and np.array_equal(f.right, r)
    assert frames[1].stamp_ns - frames[0].stamp_ns == 100_000_000
    assert frames[0].stamp_ns == 1_700_000_000_123_456_789
    rig = src.rig
    assert rig is not None and (rig.focal_px, rig.baseline, rig.width, rig.height) == (
        400.0,
        pytest.approx(0.1),
        96,
        64,
    )


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_bags_of_compressed_images(tmp_path: Path, pairs, kind: str) -> None:
    path = write_bag(tmp_path / ("rec.bag" if kind == "ros1" else "rec"), pairs, kind=kind, compressed=True)
    frames = list(sources.bag(path, LEFT_TOPIC + "/compressed", RIGHT_TOPIC + "/compressed"))
    assert len(frames) == N
    for f, (l, r) in zip(frames, pairs, strict=False):
        assert np.array_equal(f.left, l) and np.array_equal(f.right, r)


def test_bayer_images_are_demosaiced_like_cv2(tmp_path: Path, pairs) -> None:
    path = write_bag(tmp_path / "rec", pairs, encoding="bayer_rggb8")
    frames = list(sources.bag(path, LEFT_TOPIC, RIGHT_TOPIC))
    expect = cv2.cvtColor(bayer_rggb(pairs[0][0]), cv2.COLOR_BayerBG2BGR)
    assert np.array_equal(frames[0].left, expect)
    # The right pattern: close to the original colours (a wrong one swaps red and blue).
    err = np.abs(frames[0].left[4:-4, 4:-4].astype(int) - pairs[0][0][4:-4, 4:-4]).mean()
    swapped = np.abs(frames[0].left[4:-4, 4:-4, ::-1].astype(int) - pairs[0][0][4:-4, 4:-4]).mean()
    assert err < swapped / 2


def test_bag_pairs_offset_topics_and_skips_a_dropped_frame(tmp_path: Path, pairs) -> None:
    path = write_bag(tmp_path / "rec", pairs, right_offset_ns=3_000_000, drop_right=[1])
    src = sources.bag(path, LEFT_TOPIC, RIGHT_TOPIC, tolerance=0.005)
    frames = list(src)
    assert [f.index for f in frames] == [0, 1, 2]
    for f, k in zip(frames, (0, 2, 3), strict=False):
        assert np.array_equal(f.left, pairs[k][0]) and np.array_equal(f.right, pairs[k][1])
    assert len(src.notes) == 1 and "1 image(s) on /stereo/left/image_raw had no partner within 5 ms" in src.notes[0]
    assert "1700000000.223457" in src.notes[0]
    # A slice reads only its stretch of the bag and still pairs the same images.
    part = list(src.frames(1, 3))
    assert [f.index for f in part] == [1, 2]
    assert all(
        np.array_equal(a.right, b.right) and a.stamp_ns == b.stamp_ns for a, b in zip(part, frames[1:], strict=False)
    )
    # A tolerance below the offset pairs nothing: a clear error.
    with pytest.raises(StereoError, match="no pair of"):
        sources.bag(path, LEFT_TOPIC, RIGHT_TOPIC, tolerance=0.001)


def test_bag_wrong_topic_lists_the_topics(tmp_path: Path, pairs) -> None:
    path = write_bag(tmp_path / "rec", pairs[:1])
    with pytest.raises(
        StereoError,
        match=r"no right topic '/cam/right'; its topics: /stereo/left/camera_info \(sensor_msgs/msg/CameraInfo\), ",
    ):
        sources.bag(path, LEFT_TOPIC, "/cam/right")
    with pytest.raises(StereoError, match="carries sensor_msgs/msg/CameraInfo"):
        sources.bag(path, LEFT_TOPIC, "/stereo/right/camera_info")
    with pytest.raises(StereoError, match="does not exist"):
        sources.bag(tmp_path / "nope.bag", LEFT_TOPIC, RIGHT_TOPIC)
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    with pytest.raises(StereoError, match="cannot read bag"):
        sources.bag(junk, LEFT_TOPIC, RIGHT_TOPIC)


def test_bag_without_camera_info_has_no_rig(tmp_path: Path, pairs) -> None:
    src = sources.bag(write_bag(tmp_path / "rec", pairs[:2], with_info=False), LEFT_TOPIC, RIGHT_TOPIC)
    assert src.rig is None and len(src) == 2


def test_slices_and_pickling(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path / "f", pairs)
    bag_src = sources.bag(write_bag(tmp_path / "rec", pairs), LEFT_TOPIC, RIGHT_TOPIC)
    video_src = sources.side_by_side(write_video(tmp_path / "v.avi", [np.hstack(p) for p in pairs]))
    for src in (sources.open_source(tmp_path / "f"), bag_src, video_src):
        again = pickle.loads(pickle.dumps(src))
        whole = list(src)
        part = list(again.frames(1, 3))
        assert [f.index for f in part] == [1, 2]
        assert all(np.array_equal(a.left, b.left) for a, b in zip(part, whole[1:3], strict=False))
        assert [f.index for f in src.frames(wanted={0, 3})] == [0, 3]


def test_synthetic_stream_matches_the_renderer() -> None:
    from stereors.synthetic import Scene, StereoCamera, render_stereo
    from stereors.synthetic.ready_made import _room_objects, _Textures

    src = sources.synthetic([(0.0, 0.0, 0.0), (0.5, 0.2, 0.3)], width=64, height=48)
    frames = list(src)
    assert src.rig == seed000_rig(64, 48) and frames[1].pose == (0.5, 0.2, 0.3)
    cam = StereoCamera(src.rig, x=0.5, y=0.2, camera_height=0.3, pitch=np.radians(3.0), yaw=0.3)
    direct = render_stereo(Scene(tuple(_room_objects(_Textures(0, 0.04)))), cam, supersample=1, seed=1)
    assert np.array_equal(frames[1].left, direct.left) and np.array_equal(frames[1].right, direct.right)


def test_camera_grabs_both_then_retrieves(tmp_path: Path, pairs) -> None:
    # cv2.VideoCapture opens files like devices: two "cameras" playing the left and right videos.
    lv = write_video(tmp_path / "l.avi", [l for l, _ in pairs])
    rv = write_video(tmp_path / "r.avi", [r for _, r in pairs])
    frames = list(sources.camera(str(lv), str(rv), max_frames=3))
    assert len(frames) == 3 and np.array_equal(frames[2].right, pairs[2][1])
    assert all(f.stamp_ns is not None for f in frames)
    with pytest.raises(StereoError, match="cannot open camera"):
        list(sources.camera(str(tmp_path / "no_device"), side_by_side=True, max_frames=1))
    with pytest.raises(ValueError, match="side_by_side"):
        sources.camera(0)


def test_open_source_names_what_it_cannot_open(tmp_path: Path) -> None:
    with pytest.raises(StereoError, match="does not exist"):
        sources.open_source(tmp_path / "missing")
    with pytest.raises(StereoError, match="give its image topics"):
        sources.open_source(tmp_path / "x.bag")
    (tmp_path / "empty").mkdir()
    with pytest.raises(StereoError, match="neither left/ and right/"):
        sources.open_source(tmp_path / "empty")


def test_folder_poses_from_a_csv(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path / "f", pairs)
    csv = tmp_path / "poses.csv"
    csv.write_text("# x,y,yaw\n" + "".join(f"{0.5 * k},0.25,{0.1 * k}\n" for k in range(N)))
    frames = list(sources.open_source(tmp_path / "f", poses=str(csv)))
    assert frames[2].pose == (1.0, 0.25, pytest.approx(0.2))
    csv.write_text("0,0,0\n")
    with pytest.raises(StereoError, match=r"one finite x,y,yaw row .* per pair \(4\)"):
        sources.open_source(tmp_path / "f", poses=str(csv))
