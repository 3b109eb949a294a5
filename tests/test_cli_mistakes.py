"""Every subcommand: its help shows defaults, and each ordinary user mistake ends with one line
on stderr and exit code 2, never a traceback."""

from __future__ import annotations

import cv2
import pytest
import yaml

from stereors import synthetic
from stereors.cli import SUBCOMMANDS, main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("mistakes")
    f = synthetic.table_above_lidar()
    cv2.imwrite(str(d / "L.png"), f.left_bgr)
    cv2.imwrite(str(d / "R.png"), f.right_bgr)
    cv2.imwrite(str(d / "small.png"), f.right_bgr[:100, :100])
    r = f.rig
    fields = dict(focal_px=r.focal_px, baseline=r.baseline, cx=r.cx, cy=r.cy, width=r.width, height=r.height)
    (d / "rig.yaml").write_text(yaml.safe_dump(fields))
    (d / "rig_other_size.yaml").write_text(yaml.safe_dump({**fields, "width": 640, "height": 480}))
    (d / "partial.yaml").write_text("focal_px: 400\n")
    (d / "garbage.txt").write_text("this is not a calibration\n")
    (d / "text.png").write_text("not an image")
    (d / "bad.dat").write_text("1 2 three\n")
    (d / "scan.csv").write_text("0.0,1.0\n0.1,1.2\n")
    (d / "noyaw").mkdir()
    cv2.imwrite(str(d / "noyaw" / "left_a.png"), f.left_bgr)
    cv2.imwrite(str(d / "noyaw" / "right_a.png"), f.right_bgr)
    return d


# (arguments with {d} for the fixture folder, a word the error line must contain)
MISTAKES = [
    ("run nope {d}/L.png", "invalid choice"),
    ("run disparity {d}/nothing_here", "does not exist"),
    ("ged {d}/L.png {d}/R.png", "needs the rig"),
    ("ged {d}/L.png {d}/R.png --rig {d}/missing.yaml", "does not exist"),
    ("ged {d}/L.png {d}/R.png --rig {d}/garbage.txt", "garbage.txt"),
    ("ged {d}/L.png {d}/R.png --rig {d}/partial.yaml", "without baseline"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --block-size 24", "--block-size"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --rows 0", "--rows"),
    ("ged {d}/L.png {d}/small.png --rig {d}/rig.yaml", "different sizes"),
    ("ged {d}/missing.png {d}/R.png --rig {d}/rig.yaml", "no such image file"),
    ("ged {d}/text.png {d}/R.png --rig {d}/rig.yaml", "cannot read"),
    ("ged {d}/L.png {d}/R.png --focal 428", "go together"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --focal 428 --baseline 0.07", "not both"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --num-disparities -16", "--num-disparities"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --matcher nope", "--matcher"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --far abc", "--far"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --block-size 301", "--block-size"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig_other_size.yaml", "640x480"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --min-distance 0.001", "--min-distance"),
    ("ged {d}/L.png {d}/R.png --focal -5 --baseline 0.07", "--focal"),
    ("occupancy {d}/L.png {d}/R.png --rig {d}/rig.yaml --camera-height 0.5", "--pitch"),
    ("occupancy {d}/L.png {d}/R.png --rig {d}/rig.yaml --pose 0 0 0", "--lidar-map"),
    ("occupancy {d}/L.png {d}/R.png --rig {d}/rig.yaml --lidar-map {d}/missing.yaml", "missing.yaml"),
    ("occupancy {d}/L.png {d}/R.png --rig {d}/rig.yaml --resolution 0", "--resolution"),
    ("occupancy {d}/L.png {d}/R.png --rig {d}/rig.yaml --pose 0 0", "--pose"),
    ("occupancy {d}/L.png {d}/R.png", "needs the rig"),
    ("occupancy {d}/L.png --rig {d}/rig.yaml", "RIGHT"),
    ("rectify {d}/L.png {d}/R.png", "--rig"),
    ("rectify {d}/L.png {d}/R.png --rig {d}/rig.yaml", "already rectified"),
    ("calibrate {d}/a* {d}/b*", "--square"),
    ("calibrate {d}/a* {d}/b* --square 1 --pattern 9by6", "--pattern"),
    ("calibrate {d}/nothing* {d}/nothing* --square 0.025", "matches no files"),
    ("calibrate {d}/L.png {d}/R.png --square 0.025 -o {d}/rig.txt", "-o must name"),
    ("gap {d}/L.png {d}/R.png", "needs the rig"),
    ("gap --focal 428 --baseline 0.07", "two quoted globs"),
    ("gap --synthetic --max-angle abc", "--max-angle"),
    ("gap --synthetic --frames 0", "--frames"),
    ("objects {d}/L.png {d}/R.png", "needs the rig"),
    ("objects --synthetic --threshold purple", "--threshold"),
    ("objects --synthetic --scale 2", "--scale"),
    ("objects {d}/L.png {d}/small.png --focal 428 --baseline 0.07", "different sizes"),
    ("terrain --focal 428 --baseline 0.07", "SOURCE"),
    ("terrain {d}/nowhere --focal 428 --baseline 0.07", "no such folder"),
    ("terrain {d}/noyaw --focal 428 --baseline 0.07", "no yaw"),
    ("terrain --synthetic --positions 0", "--positions"),
    ("lidar {d}/missing.dat", "does not exist"),
    ("lidar {d}/bad.dat", "line 1"),
    ("lidar {d}/scan.csv --resolution -1", "--resolution"),
    ("lidar", "LOG"),
    ("demo --seed -1", "--seed"),
    ("live synthetic:2 --param numDisparities=20", "numDisparities"),
    ("live synthetic:2 --param blockSize", "NAME=VALUE"),
    ("serve synthetic:0", "frame count"),
    ("serve {d}/nowhere --rig {d}/rig.yaml", "does not exist"),
    ("serve synthetic:2 --port 70000", "--port"),
    ("serve synthetic:2 --token short", "token"),
    ("serve synthetic:2 --steps everything", "--steps"),
    ("serve synthetic:2 --max-depth 0", "--max-depth"),
    ("serve camera:0 --loop", "--loop"),
    ("serve synthetic:2 --rig {d}/missing.yaml", "does not exist"),
    ("", "COMMAND"),
    ("nope", "nope"),
    ("ged {d}/L.png {d}/R.png --unknown-option", "--unknown-option"),
    ("ged {d}/L.png {d}/R.png --rig {d}/rig.yaml --cx 10", "--cx"),
]


def test_there_are_enough_mistakes():
    assert len(MISTAKES) >= 30
    assert {m.split()[0] for m, _ in MISTAKES if m} >= set(SUBCOMMANDS)


@pytest.mark.parametrize("command, word", MISTAKES, ids=[m or "(nothing)" for m, _ in MISTAKES])
def test_a_mistake_is_one_line_and_exit_code_2(files, tmp_path, capsys, command, word):
    argv = command.format(d=files).split()
    if argv and argv[0] in SUBCOMMANDS and argv[0] != "calibrate":
        argv += ["-o", str(tmp_path / "out")]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err + captured.out
    assert word in lines[0], lines[0]
    assert lines[0].startswith("stereors")
    assert not (tmp_path / "out").exists()  # nothing written before the inputs were checked


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_help_shows_defaults_and_units(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "-o OUTPUT, --output OUTPUT" in text and f"(default: stereors-{command})" in text
    if any(angle in text for angle in ("--pitch", "--pose", "--max-angle")):
        assert "degrees" in text
    assert "--help" in text


def test_every_matcher_option_is_the_same(capsys):
    texts = {}
    for command in ("ged", "occupancy", "gap", "objects", "terrain"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        start = text.rindex("--matcher {")
        texts[command] = text[start : text.index(")", text.index("(default:", start)) + 1]
    assert len(set(texts.values())) == 1, texts
