"""Issue 14, sweeps: one sweep per output folder, workers that die with their sweep, links
at lkbench's own files not followed, unreadable records skipped, malformed golden files
in one line.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lkbench.outputs import OutputLock
from lkbench.study.sweep import RECORDS_FILE, read_records

SWEEP = """
name = "hardening"
scenario = "lane_change"
plant = "single_track"
controllers = ["cubic"]
seeds = [0, 1]
[set]
"duration_s" = 2.0
"""


def _sweep(tmp_path: Path, text: str = SWEEP) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def _refused(result, out: Path) -> None:
    assert result.code == 2, result.err
    lines = result.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.err
    assert lines[0].startswith(f"error: {out}: another lkbench sweep (process ")
    assert lines[0].endswith("is writing this output folder; wait for it to finish or choose "
                             "another output folder")


def test_a_second_sweep_on_the_same_output_is_refused(cli, tmp_path):
    out = tmp_path / "out"
    with OutputLock(out):  # what a running sweep holds
        _refused(cli("sweep", str(_sweep(tmp_path)), "--out", str(out)), out)
        assert not (out / "sweeps").exists()
    result = cli("sweep", str(_sweep(tmp_path)), "--out", str(out))  # released: runs
    assert result.code == 0 and "2 runs: 0 already done, 2 run now" in result.out


def test_a_killed_sweep_leaves_no_worker_and_no_lock(cli, tmp_path):
    """A real sweep in a subprocess with 2 workers: a second sweep is refused while it
    runs; after its SIGKILL every process it started is gone within 5 s."""
    psutil = pytest.importorskip("psutil")
    seeds = ", ".join(str(seed) for seed in range(200))
    path = _sweep(tmp_path, SWEEP.replace("seeds = [0, 1]", f"seeds = [{seeds}]")
                  .replace('"duration_s" = 2.0', '"duration_s" = 60.0'))
    out = tmp_path / "out"
    sweep = subprocess.Popen([sys.executable, "-m", "lkbench", "sweep", str(path),
                              "--workers", "2", "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    records = out / "sweeps" / "hardening" / RECORDS_FILE
    try:
        deadline = time.monotonic() + 60
        while not (records.exists() and records.read_bytes().count(b"\n") >= 1):
            assert sweep.poll() is None and time.monotonic() < deadline, "no run finished"
            time.sleep(0.05)
        started = psutil.Process(sweep.pid).children(recursive=True)
        workers = [p for p in started if "--multiprocessing-fork" in p.cmdline()]
        assert len(workers) == 2, [p.cmdline() for p in started]
        _refused(cli("sweep", str(path), "--out", str(out)), out)
    finally:
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
    deadline = time.monotonic() + 5.0
    alive = started
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _alive(psutil, p)]
        time.sleep(0.05)
    assert not alive, [p.cmdline() for p in alive]
    with OutputLock(out):  # the kill released the lock
        pass


def _alive(psutil, process) -> bool:
    try:
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_workers_are_told_to_die_with_their_parent():
    """The initializer as a worker runs it: a child whose parent is killed ends too."""
    code = ("import os, time, subprocess, sys\n"
            "child = subprocess.Popen([sys.executable, '-c', 'import os, time; from "
            "lkbench.study.workers import die_with_parent; die_with_parent(os.getppid()); "
            "print(os.getpid(), flush=True); time.sleep(60)'], stdout=subprocess.PIPE)\n"
            "print(child.stdout.readline().decode().strip(), flush=True)\n"
            "time.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE)
    child_pid = int(parent.stdout.readline())
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 5.0
    while _pid_alive(child_pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _pid_alive(child_pid)


def _pid_alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as file:
            return file.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_full_disk_stops_a_sweep_in_one_line_and_the_next_one_resumes(cli, tmp_path):
    """A file-size limit (``ulimit -f``) of 1500 bytes: the third record cannot be written
    in full. The sweep stops with exit 1 and one line; the next sweep keeps the records
    that were written whole and runs the rest."""
    path = _sweep(tmp_path, SWEEP.replace("seeds = [0, 1]", "seeds = [0, 1, 2, 3, 4, 5]"))
    out = tmp_path / "out"
    script = ("import resource, sys\n"
              "from lkbench.cli import main\n"
              "resource.setrlimit(resource.RLIMIT_FSIZE, (1500, resource.getrlimit("
              "resource.RLIMIT_FSIZE)[1]))\n"
              f"sys.argv = ['lkbench', 'sweep', {str(path)!r}, '--workers', '1', '--out', "
              f"{str(out)!r}]\n"
              "main()\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    records = out / "sweeps" / "hardening" / RECORDS_FILE
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip() == f"error: {records}: cannot write (File too large)"
    kept = len(read_records(records))
    assert 0 < kept < 6
    result = cli("sweep", str(path), "--out", str(out))
    assert result.code == 0 and result.err == ""
    assert f"6 runs: {kept} already done, {6 - kept} run now, 0 failed" in result.out


def test_a_time_series_the_disk_refuses_stops_the_sweep_instead_of_failing_the_run(
        cli, tmp_path):
    """The run itself is fine: recording it as failed would keep it failed on resume."""
    path = _sweep(tmp_path, "save_timeseries = true\n" + SWEEP)
    out = tmp_path / "out"
    script = ("import resource, sys\n"
              "from lkbench.cli import main\n"
              "resource.setrlimit(resource.RLIMIT_FSIZE, (1500, resource.getrlimit("
              "resource.RLIMIT_FSIZE)[1]))\n"
              f"sys.argv = ['lkbench', 'sweep', {str(path)!r}, '--workers', '2', '--out', "
              f"{str(out)!r}]\n"
              "main()\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 1, done.stderr
    line = done.stderr.strip()
    assert line.startswith(f"error: {out / 'timeseries'}/") and ".parquet: cannot write (" in line
    assert line.endswith("File too large)") and len(done.stderr.strip().splitlines()) == 1
    assert read_records(out / "sweeps" / "hardening" / RECORDS_FILE) == {}
    assert [p.name for p in (out / "timeseries").iterdir()] == []  # no temporary file
    result = cli("sweep", str(path), "--out", str(out))
    assert "2 runs: 0 already done, 2 run now, 0 failed" in result.out, result.err


# --- lkbench's own files are not followed through links ----------------------------------


def test_a_link_at_runs_jsonl_is_refused_and_its_target_kept(cli, tmp_path):
    out = tmp_path / "out"
    folder = out / "sweeps" / "hardening"
    folder.mkdir(parents=True)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (folder / RECORDS_FILE).symlink_to(victim)
    result = cli("sweep", str(_sweep(tmp_path)), "--out", str(out))
    assert result.code == 2
    assert result.err.strip() == (f"error: {folder / RECORDS_FILE}: is a symbolic link; "
                                  "lkbench does not write through links inside its output "
                                  "folder (remove it)")
    assert victim.read_text() == "precious\n"


@pytest.mark.parametrize("name", ["aggregate.csv", "aggregate.parquet"])
def test_a_link_at_an_aggregate_file_is_refused_before_any_run(cli, tmp_path, name):
    out = tmp_path / "out"
    folder = out / "sweeps" / "hardening"
    folder.mkdir(parents=True)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (folder / name).symlink_to(victim)
    result = cli("sweep", str(_sweep(tmp_path)), "--out", str(out))
    assert result.code == 2
    assert result.err.strip().startswith(f"error: {folder / name}: is a symbolic link")
    assert victim.read_text() == "precious\n"
    assert not (folder / RECORDS_FILE).exists()  # refused before any run


def test_temporary_names_are_unpredictable_so_a_planted_link_is_never_written(cli, tmp_path):
    """The old fixed staging name ``.aggregate.csv.tmp``: a link planted there is left alone."""
    out = tmp_path / "out"
    folder = out / "sweeps" / "hardening"
    folder.mkdir(parents=True)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (folder / ".aggregate.csv.tmp").symlink_to(victim)
    assert cli("sweep", str(_sweep(tmp_path)), "--out", str(out)).code == 0
    assert victim.read_text() == "precious\n"
    hidden = {p.name for p in folder.iterdir() if p.name.startswith(".")}
    assert hidden == {".aggregate.csv.tmp"}  # no temporary file of this sweep is left


# --- records that are not records ----------------------------------------------------------

NOT_RECORDS = [
    '{"status": "ok", "metrics": {}}',          # no run_id
    '{"run_id": 7, "status": "ok"}',             # run_id not a string
    '[1, 2, 3]',                                 # not an object
    '{"run_id": "abc", "status": "maybe", "error": "", "metrics": {}, "plant": null}',
]


def test_lines_that_are_not_records_are_skipped_and_reported(cli, tmp_path):
    path, out = _sweep(tmp_path), tmp_path / "out"
    assert cli("sweep", str(path), "--out", str(out)).code == 0
    records = out / "sweeps" / "hardening" / RECORDS_FILE
    lines = records.read_bytes().splitlines()
    first = json.loads(lines[0])
    del first["run_id"]  # the record of seed 0 loses its run_id: seed 0 must run again
    bad = [json.dumps(first).encode(), *(line.encode() for line in NOT_RECORDS), b"\xff\xfe"]
    records.write_bytes(b"\n".join([*bad, lines[1]]) + b"\n")
    result = cli("sweep", str(path), "--out", str(out))
    assert result.code == 0, result.err
    assert "2 runs: 1 already done, 1 run now, 0 failed" in result.out
    assert result.err.strip() == (f"warning: {records}: {len(bad)} line(s) that are not "
                                  "records of lkbench were ignored; their runs were done again")
    assert len(read_records(records)) == 2


# --- golden files ---------------------------------------------------------------------------

GOLDEN = [
    ("not JSON", "{", "not a golden metrics file (Expecting property name"),
    ("not UTF-8", b"\xff\xfe{}", "not a golden metrics file ("),
    ("a list", "[]", "not a golden metrics file (expected an object of tables, got list)"),
    ("rows not a list", '{"table1": 3}', "table1: expected a list of rows (objects)"),
    ("a row not an object", '{"table1": [1]}', "table1: expected a list of rows (objects)"),
    ("a nested value", '{"table1": [{"controller": "cubic", "t_s_s": [1]}]}',
     "table1.0.t_s_s: expected a number, a string or null, got list"),
    ("missing", None, "file not found (run lkbench reproduce --update-golden)"),
    ("a folder", "FOLDER", "cannot read file (Is a directory)"),
]


@pytest.mark.parametrize(("content", "message"), [c[1:] for c in GOLDEN],
                         ids=[c[0] for c in GOLDEN])
def test_a_malformed_golden_file_is_one_line(cli, tmp_path, content, message):
    golden = tmp_path / "metrics.json"
    if content == "FOLDER":
        golden.mkdir()
    elif isinstance(content, bytes):
        golden.write_bytes(content)
    elif content is not None:
        golden.write_text(content)
    result = cli("check", "--only", "table1", "--golden", str(golden))
    assert result.code == 2, result.err
    lines = result.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {golden}: "), result.err
    assert message in lines[0]
    assert "Traceback" not in result.err and os.listdir(tmp_path) in ([], ["metrics.json"])
