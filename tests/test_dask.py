"""The same sweep on a dask.distributed LocalCluster (loopback, 2 worker processes)."""

import json
import os
import signal
import threading
import time

import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")

from lkbench.study.dask_backend import DaskSubmitter  # noqa: E402
from lkbench.study.reproduce import reproduce  # noqa: E402
from lkbench.study.sweep import RECORDS_FILE, read_records, run_sweep  # noqa: E402
from lkbench.study.sweep_spec import load_sweep  # noqa: E402

SWEEP = """
name = "dask_test"
scenario = "circle_300"
plant = "single_track"
controllers = ["cubic"]
seeds = [0, 1]
[set]
"duration_s" = 15.0
"metrics.steady_from_m" = 150.0
[[grid]]
"noise.yaw_deg" = [0.5, 1.0]
"noise.position_m" = [0.0, 0.02]
"""


# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("dask")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as local:
        yield local


def _sweep(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    return load_sweep(str(path), ["cubic"])


def test_dask_gives_exactly_the_local_pool_table(cluster, tmp_path):
    sweep = _sweep(tmp_path)
    local = run_sweep(sweep, tmp_path / "local", workers=2)
    submitter = DaskSubmitter(cluster.scheduler_address)
    try:
        remote = run_sweep(sweep, tmp_path / "dask", workers=2, submit=submitter)
    finally:
        submitter.close()
    assert local.ran == remote.ran == 8 and remote.failed == 0
    pd.testing.assert_frame_equal(pd.read_csv(local.folder / "aggregate.csv"),
                                  pd.read_csv(remote.folder / "aggregate.csv"))
    # bit-identical metrics, not just close
    a = read_records(local.folder / RECORDS_FILE)
    b = read_records(remote.folder / RECORDS_FILE)
    assert {k: v["metrics"] for k, v in a.items()} == {k: v["metrics"] for k, v in b.items()}


def test_the_jobs_of_reproduce_give_on_dask_the_tables_of_this_process(cluster, tmp_path):
    only = ("design", "jturn")
    here = reproduce(tmp_path / "c1", tmp_path / "r1", workers=1, only=only, figures=False)
    submitter = DaskSubmitter(cluster.scheduler_address)
    try:
        there = reproduce(tmp_path / "c2", tmp_path / "r2", workers=2, only=only,
                          runner=submitter, figures=False)
    finally:
        submitter.close()
    assert set(here.tables) == set(there.tables) == set(only)
    for name in only:
        pd.testing.assert_frame_equal(here.tables[name], there.tables[name], check_exact=True)
    assert (tmp_path / "r2" / "jturn" / "fig3_jturn.png").exists()


def test_killing_a_worker_mid_sweep_loses_and_duplicates_nothing(cluster, tmp_path):
    sweep = _sweep(tmp_path)
    submitter = DaskSubmitter(cluster.scheduler_address)
    pids = list(submitter._client.run(os.getpid).values())
    records = tmp_path / "out" / "sweeps" / "dask_test" / RECORDS_FILE
    killed = []

    def kill_one_when_started():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if records.exists() and len(records.read_text().splitlines()) >= 2:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
                return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_one_when_started)
    killer.start()
    try:
        outcome = run_sweep(sweep, tmp_path / "out", workers=2, submit=submitter)
    finally:
        killer.join()
        submitter.close()
    assert killed, "the worker was not killed mid-sweep"
    lines = records.read_text().splitlines()
    ids = [json.loads(line)["run_id"] for line in lines]
    assert sorted(ids) == sorted(run.run_id for run in sweep.runs)  # each run exactly once
    assert outcome.failed == 0


def test_unreachable_scheduler_is_one_line_exit_2_and_writes_nothing(cli, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    # port 9 (discard) on loopback: nothing listens there
    result = cli("sweep", str(path), "--scheduler", "tcp://127.0.0.1:9",
                 "--out", str(tmp_path / "out"))
    assert result.code == 2
    assert len(result.err.strip().splitlines()) == 1
    assert "--scheduler tcp://127.0.0.1:9: cannot reach the scheduler" in result.err
    assert not (tmp_path / "out").exists()
