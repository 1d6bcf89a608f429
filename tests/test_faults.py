"""Fault tolerance: dying workers are retried, diverging runs are recorded as failed."""

import json
from pathlib import Path

from lkbench.study.sweep import MAX_ATTEMPTS, RECORDS_FILE, read_records, run_sweep
from lkbench.study.sweep_spec import load_sweep

REPO = Path(__file__).resolve().parents[1]


def _sweep(tmp_path: Path, controller: str, seeds: str = "[0, 1, 2, 3]",
           duration_s: float = 3.0) -> Path:
    path = tmp_path / "faults.toml"
    path.write_text(f'''
name = "faults"
scenario = "lane_change"
plant = "single_track"
controllers = ["{controller}"]
seeds = {seeds}
[set]
"duration_s" = {duration_s}
"noise.yaw_deg" = 0.5
[set.controllers."{controller}"]
marker = "{tmp_path / 'crashed'}"
''')
    return path


def test_a_dying_worker_is_retried_and_every_run_recorded_once(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    sweep = load_sweep(str(_sweep(tmp_path, "tests.plugins.crashing:CrashOnce")), [])
    outcome = run_sweep(sweep, tmp_path / "out", workers=2)
    assert (tmp_path / "crashed").exists()  # a worker did die
    assert outcome.ran == 4 and outcome.failed == 0
    lines = (outcome.folder / RECORDS_FILE).read_text().splitlines()
    ids = [json.loads(line)["run_id"] for line in lines]
    assert sorted(ids) == sorted(r.run_id for r in sweep.runs)


def test_a_run_that_always_kills_its_worker_fails_after_bounded_attempts(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    sweep = load_sweep(str(_sweep(tmp_path, "tests.plugins.crashing:AlwaysCrash", "[0]")), [])
    outcome = run_sweep(sweep, tmp_path / "out", workers=2)
    (record,) = read_records(outcome.folder / RECORDS_FILE).values()
    assert record["status"] == "failed"
    assert record["error"] == f"worker process died {MAX_ATTEMPTS} times running it"


def test_a_diverging_run_is_recorded_with_its_reason(tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    # long enough for the lane shift of lane_change (from 3.45 s) to take the car away
    sweep = load_sweep(str(_sweep(tmp_path, "tests.plugins.crashing:Diverge", "[0, 1]", 8.0)),
                       [])
    outcome = run_sweep(sweep, tmp_path / "out", workers=1)
    assert outcome.failed == 2
    for record in read_records(outcome.folder / RECORDS_FILE).values():
        assert record["status"] == "failed"
        assert "diverged: the CG is" in record["error"]
        assert "max_lane_offset_m" in record["error"]


def test_cli_reports_a_diverging_run_in_one_line_with_exit_1(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)
    result = cli("run", "lane_change", "--plant", "single_track", "-c",
                 "tests.plugins.crashing:Diverge", "--out", str(tmp_path / "out"))
    assert result.code == 1
    assert len(result.err.strip().splitlines()) == 1
    assert "diverged" in result.err
    assert not (tmp_path / "out").exists()
