"""The same run on a process pool and on a real Dask ``LocalCluster`` (2 worker processes,
1 thread each) gives the serial run's outputs, for a per-frame pipeline and for accumulating
ones; failed tasks are retried and reported, and a task out of tries fails the run."""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
from pathlib import Path

import numpy as np
import pytest

import stereors
from recordings import LEFT_TOPIC, RIGHT_TOPIC, real_pairs, write_bag
from stereors import StereoError, sources
from stereors.batch._execute import DaskPool, ordered_results, segments


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as c:
        yield c


def _files(folder: Path) -> dict[str, bytes]:
    skip = {"summary.json", "run.json"}  # timings and the executor differ
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name not in skip and p.parent.name != "frames"
    }


def _same_outputs(a: Path, b: Path) -> None:
    fa, fb = _files(a), _files(b)
    assert sorted(fa) == sorted(fb)
    for name in fa:
        assert fa[name] == fb[name], name


def test_dask_and_pool_equal_serial_per_frame(tmp_path: Path, test_data: Path, cluster) -> None:
    bag = write_bag(tmp_path / "bag", real_pairs(test_data, 6), kind="mcap")
    src = sources.bag(bag, LEFT_TOPIC, RIGHT_TOPIC)
    list(stereors.run("disparity", src, tmp_path / "serial"))
    run = stereors.run("disparity", src, tmp_path / "dask", dask=cluster.scheduler_address, workers=2, segment=2)
    assert [r.index for r in run] == list(range(6))
    assert run.summary["computed"] == 6
    _same_outputs(tmp_path / "serial", tmp_path / "dask")
    list(stereors.run("disparity", src, tmp_path / "pool", workers=2, segment=2))
    _same_outputs(tmp_path / "serial", tmp_path / "pool")


@pytest.mark.parametrize("pipeline", ["occupancy", "terrain"])
def test_dask_accumulating_map_equals_serial(tmp_path: Path, cluster, pipeline: str) -> None:
    src = sources.synthetic(5, width=128, height=96)
    list(stereors.run(pipeline, src, tmp_path / "serial", keep_data=False))
    list(
        stereors.run(
            pipeline, src, tmp_path / "dask", dask=cluster.scheduler_address, workers=2, segment=2, keep_data=False
        )
    )
    _same_outputs(tmp_path / "serial", tmp_path / "dask")
    assert list((tmp_path / "dask").glob("map.*.pgm" if pipeline == "occupancy" else "terrain.ply"))


def _flaky(marker: str, value: int) -> int:
    # Fails the first time it runs for each marker file, then succeeds.
    p = Path(marker)
    if not p.exists():
        p.write_text("tried")
        raise RuntimeError(f"worker lost (simulated) for {value}")
    return value * 10


def _always_fails(value: int) -> int:
    raise RuntimeError("machine on fire")


def test_failed_tasks_are_retried_and_reported_on_dask(tmp_path: Path, cluster) -> None:
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        pool = DaskPool(cluster.scheduler_address, 2)
        messages: list[str] = []
        tasks = [(str(tmp_path / f"m{k}"), k) for k in range(4)]
        labels = [f"task {k}" for k in range(4)]
        try:
            got = list(ordered_results(pool, _flaky, tasks, labels=labels, retries=1, report=messages.append))
            assert got == [0, 10, 20, 30]
            assert (
                len(messages) == 4
                and "task 0 failed (RuntimeError: worker lost (simulated) for 0); retrying (1 of 1)" in messages[0]
            )
            with pytest.raises(StereoError, match="task 0 failed 3 times, last with RuntimeError: machine on fire"):
                list(ordered_results(pool, _always_fails, [(1,)], labels=["task 0"], retries=2, report=messages.append))
        finally:
            pool.client.close()
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_input_errors_are_not_retried(tmp_path: Path) -> None:
    def bad(v: int) -> int:
        raise StereoError("frame 3 is 10x10 but the source's first frame was 20x20")

    with cf.ThreadPoolExecutor(2) as ex:

        class Pool:
            def submit(self, fn, *a):
                return ex.submit(fn, *a)

            def broken(self, exc):
                return False

        messages: list[str] = []
        with pytest.raises(StereoError, match="^seg 0: frame 3 is 10x10"):
            list(ordered_results(Pool(), bad, [(1,)], labels=["seg 0"], report=messages.append))
        assert messages == []


def test_segments_cut_runs_of_consecutive_frames() -> None:
    assert segments([0, 1, 2, 3, 4, 7, 8, 10], 2) == [[0, 1], [2, 3], [4], [7, 8], [10]]


def test_resume_after_a_partial_run_on_dask(tmp_path: Path, cluster) -> None:
    src = sources.synthetic(4, width=96, height=64)
    list(stereors.run("disparity", src, tmp_path / "full", num_disparities=16))
    first = stereors.run("disparity", src, tmp_path / "part", num_disparities=16)
    next(first), next(first)
    first._iter.close()
    again = stereors.run(
        "disparity", src, tmp_path / "part", num_disparities=16, dask=cluster.scheduler_address, workers=2, segment=1
    )
    results = list(again)
    assert again.summary["resumed"] >= 2 and [r.index for r in results] == [0, 1, 2, 3]
    for a, b in zip(
        sorted((tmp_path / "full" / "disparity").iterdir()),
        sorted((tmp_path / "part" / "disparity").iterdir()),
        strict=False,
    ):
        assert a.read_bytes() == b.read_bytes()
    assert np.isfinite(results[3].data["disparity"]).any()


def test_cli_dask_address_gives_the_serial_map(tmp_path: Path, cluster) -> None:
    from stereors.cli import main

    base = ["run", "occupancy", "synthetic:3", "--no-progress", "--map-size", "6"]
    assert main([*base, "-o", str(tmp_path / "serial")]) == 0
    assert main([*base, "-o", str(tmp_path / "dask"), "--dask", cluster.scheduler_address, "--segment", "1"]) == 0
    _same_outputs(tmp_path / "serial", tmp_path / "dask")


def _die_once(marker: str, value: int) -> int:
    # The first run for each marker kills its worker process outright (as the OOM killer would).
    p = Path(marker)
    if not p.exists():
        p.write_text("died")
        os._exit(1)
    return value + 1


def test_a_dead_pool_worker_is_replaced_and_its_task_retried(tmp_path: Path) -> None:
    from stereors.batch._execute import LocalPool

    pool = LocalPool(2)
    messages: list[str] = []
    try:
        tasks = [(str(tmp_path / "m0"), 0), (str(tmp_path / "m1"), 1), (str(tmp_path / "m1"), 2)]
        got = list(ordered_results(pool, _die_once, tasks, labels=["a", "b", "c"], retries=2, report=messages.append))
    finally:
        pool.close()
    assert got == [1, 2, 3]
    assert messages and all("BrokenProcessPool" in m for m in messages)
