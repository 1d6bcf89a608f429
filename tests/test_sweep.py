"""Sweeps: expansion, validation, parallel = serial, and resume after a kill."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from lkbench.study.sweep import RECORDS_FILE, read_records, run_sweep
from lkbench.study.sweep_spec import grid_points, load_sweep

SWEEP = """
name = "noise_test"
scenario = "circle_300"
plant = "single_track"
controllers = ["cubic"]
seeds = [0, 1]
[set]
"duration_s" = 20.0
"metrics.steady_from_m" = 200.0
[[grid]]
"noise.yaw_deg" = [0.0, 0.5, 1.0]
[[grid]]
noise.position_m = [0.01, 0.02]
"""


def _write(tmp_path: Path, text: str = SWEEP) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def test_grid_is_the_union_of_products():
    points = grid_points([{"a": [1, 2], "b": {"c": [3, 4]}}, {"a": [1]}, {"d": [5]}], "f")
    assert points == [{"a": 1, "b.c": 3}, {"a": 1, "b.c": 4}, {"a": 2, "b.c": 3},
                      {"a": 2, "b.c": 4}, {"a": 1}, {"d": 5}]


def test_sweep_expands_points_controllers_and_seeds(tmp_path):
    sweep = load_sweep(str(_write(tmp_path)), ["cubic"])
    assert len(sweep.points) == 5
    assert len(sweep.runs) == 10
    assert len({run.run_id for run in sweep.runs}) == 10
    assert sweep.grid_keys == ["noise.yaw_deg", "noise.position_m"]
    assert sweep.runs[0].scenario_data["duration_s"] == 20.0


def test_parallel_pool_gives_the_serial_table(tmp_path):
    sweep = load_sweep(str(_write(tmp_path)), ["cubic"])
    serial = run_sweep(sweep, tmp_path / "serial", workers=1)
    pool = run_sweep(sweep, tmp_path / "pool", workers=2)
    assert serial.ran == pool.ran == 10 and serial.failed == 0
    a = pd.read_csv(serial.folder / "aggregate.csv")
    b = pd.read_csv(pool.folder / "aggregate.csv")
    pd.testing.assert_frame_equal(a, b)
    assert pd.read_parquet(pool.folder / "aggregate.parquet").shape == b.shape
    # noise moves the steering STD, different seeds give different realisations
    noisy = a[a["noise.yaw_deg"] == 1.0]
    assert noisy["delta_std_deg"].nunique() == 2
    assert (noisy["delta_std_deg"] > a[a["noise.yaw_deg"] == 0.0]["delta_std_deg"].max()).all()


def test_a_sweep_run_loads_no_plotting_library(tmp_path):
    """What a sweep's worker imports to run a run (a fresh interpreter: the start a cold
    pool pays per worker) leaves out matplotlib and scipy.special: a run draws nothing,
    and a road without a lane shift needs no elliptic integral."""
    script = (
        "import json, sys\n"
        "from pathlib import Path\n"
        "from lkbench.study.sweep import run_sweep\n"
        "from lkbench.study.sweep_spec import load_sweep\n"
        f"sweep = load_sweep({str(_write(tmp_path))!r}, ['cubic'])\n"
        f"assert run_sweep(sweep, Path({str(tmp_path / 'out')!r}), workers=1).ran == 10\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True)
    modules = set(json.loads(proc.stdout.splitlines()[-1]))
    assert "lkbench.sim.runner" in modules and "pyarrow" in modules  # it did run and store
    assert not {"matplotlib", "scipy.special"} & modules


def test_rerun_skips_what_is_done(tmp_path):
    sweep = load_sweep(str(_write(tmp_path)), ["cubic"])
    first = run_sweep(sweep, tmp_path, workers=1)
    again = run_sweep(sweep, tmp_path, workers=1)
    assert (first.ran, again.ran, again.skipped) == (10, 0, 10)
    lines = (first.folder / RECORDS_FILE).read_text().splitlines()
    assert len(lines) == 10


def test_torn_last_line_is_ignored_and_repaired(tmp_path):
    sweep = load_sweep(str(_write(tmp_path)), ["cubic"])
    outcome = run_sweep(sweep, tmp_path, workers=1)
    path = outcome.folder / RECORDS_FILE
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:4]) + "\n" + lines[4][:30])  # killed mid-write
    assert len(read_records(path)) == 4
    resumed = run_sweep(sweep, tmp_path, workers=1)
    assert resumed.ran == 6
    assert len(read_records(path)) == 10
    assert all(json.loads(line) for line in path.read_text().splitlines())


def test_killed_sweep_resumes_to_the_uninterrupted_table(tmp_path):
    sweep_file = _write(tmp_path)
    command = [sys.executable, "-m", "lkbench", "sweep", str(sweep_file), "--workers", "1"]
    records = tmp_path / "killed" / "sweeps" / "noise_test" / RECORDS_FILE
    proc = subprocess.Popen([*command, "--out", str(tmp_path / "killed")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if records.exists() and len(records.read_text().splitlines()) >= 3:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = len(read_records(records))
    assert 3 <= kept < 10, "the kill must land halfway"

    resumed = subprocess.run([*command, "--out", str(tmp_path / "killed")],
                             capture_output=True, text=True, check=True)
    assert f"{kept} already done, {10 - kept} run now" in resumed.stdout
    ids = [json.loads(line)["run_id"] for line in records.read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 10  # no run done twice

    subprocess.run([*command, "--out", str(tmp_path / "whole")], capture_output=True,
                   check=True)
    whole = tmp_path / "whole" / "sweeps" / "noise_test" / "aggregate.csv"
    pd.testing.assert_frame_equal(pd.read_csv(records.parent / "aggregate.csv"),
                                  pd.read_csv(whole))


def test_a_run_shared_by_two_sweeps_runs_once(tmp_path):
    from lkbench.study.sweep import run_local, run_sweeps

    first = _write(tmp_path, SWEEP)
    second = tmp_path / "other.toml"
    second.write_text(SWEEP.replace('name = "noise_test"', 'name = "other"').replace(
        '"noise.yaw_deg" = [0.0, 0.5, 1.0]', '"noise.yaw_deg" = [0.0, 2.0]'))
    a, b = load_sweep(str(first), ["cubic"]), load_sweep(str(second), ["cubic"])
    submitted = []

    def counting(runs, workers):
        submitted.extend(run.run_id for run in runs)
        return run_local(runs, workers)

    outcomes = run_sweeps([a, b], tmp_path / "out", workers=1, submit=counting)
    shared = {r.run_id for r in a.runs} & {r.run_id for r in b.runs}
    assert len(shared) == 6  # yaw 0.0 and both position levels, two seeds each
    assert len(submitted) == len(set(submitted)) == len(a.runs) + len(b.runs) - len(shared)
    for outcome, sweep in zip(outcomes, (a, b), strict=True):
        assert set(read_records(outcome.folder / RECORDS_FILE)) == {r.run_id for r in sweep.runs}


def test_a_run_alone_gives_bit_identical_metrics_to_the_same_run_in_a_pool(cli, tmp_path):
    sweep = load_sweep(str(_write(tmp_path)), ["cubic"])
    outcome = run_sweep(sweep, tmp_path / "pool", workers=2)
    records = read_records(outcome.folder / RECORDS_FILE)
    run = next(r for r in sweep.runs if r.point == {"noise.yaw_deg": 1.0} and r.seed == 1)
    alone = cli("run", "circle_300", "-c", "cubic", "--plant", "single_track", "--seed", "1",
                "--set", "duration_s=20.0", "--set", "metrics.steady_from_m=200.0",
                "--set", "noise.yaw_deg=1.0", "--json", "--out", str(tmp_path / "alone"))
    assert alone.code == 0, alone.err
    assert json.loads(alone.out) == records[run.run_id]["metrics"]
