"""The pool of warm workers: costliest job first, builds kept per worker, workers kept
across sweeps, a job's exception raised as it was, a Ctrl-C that leaves nothing behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lkbench.errors import ConfigError
from lkbench.study.sweep import RECORDS_FILE, read_records, run_sweep, submitter
from lkbench.study.sweep_spec import load_sweep
from lkbench.study.workers import InProcess, Job, WorkerPool, take_next

REPO = Path(__file__).resolve().parents[1]
SWEEP = """
name = "pool"
scenario = "lane_change"
plant = "single_track"
controllers = ["cubic"]
seeds = {seeds}
[set]
"duration_s" = {duration}
"noise.yaw_deg" = 0.5
"""


def _sweep(tmp_path: Path, seeds: list[int], duration: float = 2.0, name: str = "pool"):
    path = tmp_path / f"{name}.toml"
    path.write_text(SWEEP.format(seeds=seeds, duration=duration).replace('"pool"', f'"{name}"'))
    return path


def _job(key: str, cost: float, warm: tuple[str, ...] = ()) -> Job:
    return Job(key, os.getpid, (), cost, warm)


def test_the_costliest_job_goes_first_and_a_worker_prefers_what_it_has_built():
    pending = [_job("short", 1.0), _job("long", 10.0), _job("cold", 9.0, ("b",)),
               _job("warm", 9.0, ("a",))]
    assert take_next(pending, set(), set()).key == "long"
    assert take_next(pending, {"a"}, set()).key == "warm"  # as long, within the tier
    assert take_next(pending, set(), {"b"}).key == "cold"  # nothing warm: the first queued
    assert take_next(pending, {"a"}, set()).key == "short"


def test_a_cold_worker_leaves_to_another_the_builds_it_holds():
    pending = [_job("theirs", 5.0, ("a",)), _job("free", 5.0, ("b",))]
    assert take_next(pending, set(), {"a"}).key == "free"


def test_in_process_runs_costliest_first():
    runner = InProcess()
    for key, cost in (("a", 1.0), ("b", 3.0), ("c", 2.0)):
        runner.submit(_job(key, cost))
    assert [job.key for job, _ in runner.results()] == ["b", "c", "a"]


def _pids(pool: WorkerPool) -> set[int]:
    """The worker pids: the first round of dispatch gives every idle worker a job."""
    for i in range(4):
        pool.submit(_job(f"pid{i}", 1.0))
    return {value for _, value in pool.results()}


def test_workers_serve_every_sweep_of_the_pool_and_stay_the_same(tmp_path):
    first = load_sweep(str(_sweep(tmp_path, [0, 1, 2, 3])), [])
    second = load_sweep(str(_sweep(tmp_path, [4, 5], name="second")), [])
    with WorkerPool(2) as pool:
        before = _pids(pool)
        submit = submitter(pool)
        outcomes = [run_sweep(s, tmp_path / "out", 2, submit=submit) for s in (first, second)]
        assert _pids(pool) == before and len(before) == 2 and os.getpid() not in before
    for outcome, sweep in zip(outcomes, (first, second), strict=True):
        assert outcome.ran == len(sweep.runs) and outcome.failed == 0
        assert set(read_records(outcome.folder / RECORDS_FILE)) == {r.run_id for r in sweep.runs}


def _raise_config_error(source: str) -> None:
    raise ConfigError(source, "plants.multibody.timestep_s", "must be positive")


def test_a_job_that_raises_raises_in_the_parent_with_its_class_and_attributes():
    with WorkerPool(2) as pool:
        pool.submit(Job("bad", _raise_config_error, ("file.toml",)))
        with pytest.raises(ConfigError) as raised:
            list(pool.results())
    assert (raised.value.source, raised.value.key) == ("file.toml", "plants.multibody.timestep_s")
    assert str(raised.value) == "file.toml: plants.multibody.timestep_s: must be positive"


def test_ctrl_c_during_a_pool_sweep_keeps_finished_runs_and_leaves_no_worker(tmp_path):
    psutil = pytest.importorskip("psutil")
    path = _sweep(tmp_path, list(range(400)), duration=13.5)
    path.write_text("save_timeseries = true\n" + path.read_text())
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "lkbench", "sweep", str(path), "--workers", "2", "--out",
         str(out)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    records = out / "sweeps" / "pool" / RECORDS_FILE
    deadline = time.monotonic() + 120
    while not (records.exists() and records.read_text().count("\n") >= 2):
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.05)
    workers = psutil.Process(process.pid).children(recursive=True)
    os.killpg(process.pid, signal.SIGINT)  # a Ctrl-C reaches the whole process group
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "interrupted: finished runs are kept" in err and "Traceback" not in err
    deadline = time.monotonic() + 5.0  # the resource tracker ends once its pipe closes
    while [p for p in workers if _alive(psutil, p)] and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p.cmdline() for p in workers if _alive(psutil, p)]
    kept = read_records(records)
    assert kept and all(r["status"] == "ok" for r in kept.values())
    assert not [p.name for p in (out / "timeseries").iterdir() if ".tmp" in p.name]


def _alive(psutil, process) -> bool:
    try:
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False
