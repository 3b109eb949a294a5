"""A live recording holds the GED grid, the objects and the gap of every recorded frame, and
they read back (mcap reader, ROS 2 CDR) with the values the pipeline published."""

from __future__ import annotations

import json
import math
import time

import numpy as np

from stereors import sources
from stereors.live import LiveRecording, Pipeline


def _close(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


def test_a_recording_with_the_measurement_steps_holds_them_and_reads_back(tmp_path):
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    src = sources.synthetic(2, width=160, height=120)
    path = tmp_path / "live.mcap"
    results = {}
    rec = LiveRecording(path, src.rig)
    with Pipeline(src, steps=["ged", "objects", "gap"], matcher_params={"numDisparities": 32, "blockSize": 9},
                  queue_size=2) as p:  # fmt: skip
        p.subscribe(rec)
        p.subscribe(lambda r: results.__setitem__(r.stamp_ns, r))
        end = time.monotonic() + 30
        while not p.stats().finished and time.monotonic() < end:
            time.sleep(0.05)
    rec.close()
    assert len(results) == 2 and all(r.objects and r.gap is not None for r in results.values())
    ts = get_typestore(Stores.ROS2_HUMBLE)
    got: dict[str, dict[int, object]] = {}
    with open(path, "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            got.setdefault(channel.topic, {})[message.log_time] = ts.deserialize_cdr(message.data, schema.name)
    assert set(got["/stereors/ged"]) == set(results)  # every frame, at its own time
    for ns, r in results.items():
        ged = json.loads(got["/stereors/ged"][ns].data)
        np.testing.assert_array_equal(np.array(ged["min_depth_m"]), r.ged.min_depth)
        assert ged["occupied"] == r.ged.occupied.tolist() and ged["far_m"] == r.ged.far
        image = got["/stereors/ged/min_depth"][ns]
        assert (image.height, image.width, image.encoding) == (5, 5, "32FC1")
        cells = np.frombuffer(bytes(image.data), "<f4").reshape(5, 5)
        np.testing.assert_array_equal(cells, r.ged.min_depth.astype(np.float32))
        objects = json.loads(got["/stereors/objects"][ns].data)["objects"]
        assert [o["bbox_px"] for o in objects] == [list(o.bbox) for o in r.objects]
        assert all(_close(o["distance_m"], m.distance) and _close(o["sigma_m"], m.sigma)
                   for o, m in zip(objects, r.objects, strict=True))  # fmt: skip
        gap = json.loads(got["/stereors/gap"][ns].data)
        assert gap["found"] == r.gap.found and gap["reason"] == r.gap.reason
        assert _close(gap["width_m"], r.gap.width if math.isfinite(r.gap.width) else None)


def test_a_gap_not_found_is_null_widths_in_strict_json():
    from types import SimpleNamespace

    from stereors.live._measurement_json import gap_json, measurement_text

    nan = float("nan")
    gap = SimpleNamespace(found=False, reason="no edge", width=nan, width_class=nan, modules=0, near_range=nan,
                          far_range=float("inf"), spread=nan, confidence=0.0)  # fmt: skip
    back = json.loads(measurement_text(gap_json(gap)))
    assert back["found"] is False and back["reason"] == "no edge"
    assert back["width_m"] is None and back["far_range_m"] is None and back["confidence"] == 0.0
