"""Issue 14, classes 2 and 4: a plugin's failure of any kind is its run's failure with a
one-line reason (run, local and Dask sweeps, leaderboard), the sweep goes on, a real Ctrl-C
still interrupts; code named in a file is imported only when the user opted in, never
from the current directory.

The misbehaving plugins are in tests/plugins/misbehaving.py.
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

from lkbench.errors import LkbenchError, RunFailed
from lkbench.registry import CONTROLLERS, PLANTS, PLUGINS_ENV
from lkbench.study.sweep import RECORDS_FILE, run_sweep
from lkbench.study.sweep_spec import load_sweep
from lkbench.user_code import guarded

REPO = Path(__file__).resolve().parents[1]
BAD = "tests.plugins.misbehaving"
LKBENCH = Path(sys.executable).with_name("lkbench")


@pytest.fixture(autouse=True)
def plugins_not_allowed(monkeypatch):
    """No test starts with plugins allowed, and --allow-plugins (which sets the variable
    for the process) does not leak into the next test."""
    monkeypatch.setenv(PLUGINS_ENV, "0")


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


# --- class 2: lkbench run ----------------------------------------------------------------

RUN_FAILURES = [  # (attribute, what the one line says): exit 1, nothing written
    ("Raises", "update() at t=0.500 s raised ZeroDivisionError: float division by zero "
               "second line"),
    ("ExitsZero", "update() at t=0.500 s raised SystemExit: 0"),
    ("ExitsThree", "update() at t=0.500 s raised SystemExit: 3"),
    ("Interrupts", "update() at t=0.500 s raised KeyboardInterrupt"),
    ("ReturnsNone", "returned NoneType, not a real number [rad]"),
    ("ReturnsString", "returned '0.01', not a real number [rad]"),
    ("ReturnsArray", "returned ndarray, not a real number [rad]"),
    ("ReturnsComplex", "returned (0.01+0j), not a real number [rad]"),
    ("ReturnsNaN", "update() at t=0.500 s returned nan"),
    ("ReturnsBool", "returned bool, not a real number [rad]"),
    ("ResetExits", "reset() raised SystemExit: reset says goodbye"),
    ("failing_factory", "building it raised RuntimeError: no design for you"),
    ("factory_without_reset", "has no method reset() (a controller needs reset(), update())"),
]


@pytest.mark.parametrize(("attribute", "reason"), RUN_FAILURES, ids=[c[0] for c in RUN_FAILURES])
def test_a_failing_controller_is_its_runs_failure_in_one_line(cli, tmp_path, attribute, reason):
    out = tmp_path / "out"
    result = cli("run", "lane_change", "--plant", "single_track", "-c", f"{BAD}:{attribute}",
                 "--out", str(out))
    assert result.code == 1, result.err
    line = one_line(result.err)
    assert line.startswith(f"error: controller '{BAD}:{attribute}'")
    assert reason in line
    assert not out.exists()


def test_a_numpy_float_is_a_real_number(cli, tmp_path):
    result = cli("run", "lane_change", "--plant", "single_track", "-c",
                 f"{BAD}:ReturnsNumpyFloat", "--json", "--out", str(tmp_path))
    assert result.code == 0, result.err
    assert json.loads(result.out)["delta_max_deg"] > 0  # steered by the cubic law until 0.5 s


IMPORT_FAILURES = [  # plugins that do not import: bad input, found before any run, exit 2
    ("tests.plugins.broken_import:X",
     "cannot import 'tests.plugins.broken_import': it raised RuntimeError: this module is broken"),
    ("tests.plugins.exits_on_import:X",
     "cannot import 'tests.plugins.exits_on_import': it raised SystemExit: 0"),
]


@pytest.mark.parametrize(("name", "reason"), IMPORT_FAILURES, ids=[c[0] for c in IMPORT_FAILURES])
def test_a_plugin_that_cannot_be_loaded_is_one_line_with_exit_2(cli, tmp_path, name, reason):
    out = tmp_path / "out"
    result = cli("run", "lane_change", "--plant", "single_track", "-c", name, "--out", str(out))
    assert result.code == 2, result.err
    assert reason in one_line(result.err)
    assert not out.exists()


PLANT_FAILURES = [
    ("plant_step_raises", "plant 'bad_plant': step() raised SystemExit: 0"),
    ("plant_step_returns_none", "plant 'bad_plant': step() returned NoneType, not a "
                                "VehicleState"),
    ("plant_step_returns_complex_yaw", "plant 'bad_plant': step() returned yaw = 1j, not a "
                                       "real number"),
]


@pytest.mark.parametrize(("factory", "reason"), PLANT_FAILURES, ids=[c[0] for c in PLANT_FAILURES])
def test_a_failing_plugin_plant_is_its_runs_failure(cli, tmp_path, monkeypatch, factory, reason):
    from tests.plugins import misbehaving

    monkeypatch.setitem(PLANTS._loaded, "bad_plant", getattr(misbehaving, factory))
    out = tmp_path / "out"
    result = cli("run", "lane_change", "--plant", "bad_plant", "-c", "cubic", "--out", str(out))
    assert result.code == 1, result.err
    assert reason in one_line(result.err)
    assert not out.exists()


def test_in_the_default_comparison_the_others_still_count(cli, tmp_path, monkeypatch):
    from tests.plugins import misbehaving

    monkeypatch.setattr(CONTROLLERS, "_loaded", {"cubic": CONTROLLERS["cubic"],
                                                 "bad": misbehaving.ExitsZero})
    monkeypatch.setattr(CONTROLLERS, "_lazy", {})
    result = cli("run", "lane_change", "--plant", "single_track", "--out", str(tmp_path))
    assert result.code == 0, result.err
    assert "failed: controller 'bad': update() at t=0.500 s raised SystemExit: 0" in result.out
    assert (tmp_path / "lane_change" / "single_track" / "cubic" / "metrics.json").exists()
    assert not (tmp_path / "lane_change" / "single_track" / "bad").exists()


# --- the guard itself: a real Ctrl-C is not the plugin's ----------------------------------


def test_guard_converts_what_the_code_raises_but_not_a_real_sigint():
    with pytest.raises(RunFailed, match=r"^x raised KeyboardInterrupt$"), guarded("x", RunFailed):
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt), guarded("x", RunFailed):
        signal.raise_signal(signal.SIGINT)  # delivered to this process while inside
        time.sleep(1.0)  # the handler runs here at the latest
    with pytest.raises(LkbenchError, match=r"^x raised SystemExit: 4$") as caught, guarded("x"):
        sys.exit(4)
    assert type(caught.value) is LkbenchError
    with pytest.raises(RunFailed, match=r"^own message$"), guarded("x", LkbenchError):
        raise RunFailed("own message")  # an LkbenchError passes unchanged


def test_guard_cuts_long_messages_to_one_short_line():
    with pytest.raises(RunFailed) as caught, guarded("x", RunFailed):
        raise ValueError("a\n" * 1000)
    assert "\n" not in str(caught.value) and len(str(caught.value)) < 400


# --- class 2: sweeps ---------------------------------------------------------------------

FAILING = [f"{BAD}:ExitsZero", f"{BAD}:Interrupts", f"{BAD}:ReturnsNone",
           "tests.plugins.broken_import:X", "tests.plugins.exits_on_import:X",
           f"{BAD}:factory_without_reset", "no_such_module:X"]


def _sweep_file(tmp_path: Path, controllers: list[str], duration: float = 2.0,
                extra: str = "") -> Path:
    path = tmp_path / "plugins.toml"
    path.write_text(f"""
name = "plugins"
scenario = "lane_change"
plant = "single_track"
controllers = {json.dumps(controllers)}
[set]
duration_s = {duration}
{extra}""")
    return path


def _statuses(folder: Path) -> dict[str, tuple[str, str]]:
    lines = (folder / RECORDS_FILE).read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert len(records) == len({r["run_id"] for r in records})  # one record per run
    return {r["controller"]: (r["status"], r["error"]) for r in records}


@pytest.mark.parametrize("workers", [1, 2])
def test_in_a_sweep_each_failing_plugin_is_one_failed_run_and_the_rest_complete(
        cli, tmp_path, workers):
    path = _sweep_file(tmp_path, ["cubic", *FAILING])
    out = tmp_path / "out"
    result = cli("sweep", str(path), "--out", str(out), "--workers", str(workers),
                 "--allow-plugins")
    assert result.code == 0, result.err
    assert f"{1 + len(FAILING)} runs: 0 already done, {1 + len(FAILING)} run now, " \
           f"{len(FAILING)} failed" in result.out
    statuses = _statuses(out / "sweeps" / "plugins")
    assert statuses.pop("cubic") == ("ok", "")
    assert set(statuses) == set(FAILING)
    for name, (status, error) in statuses.items():
        assert status == "failed" and "\n" not in error and name in error, (name, error)
    assert "raised SystemExit: 0" in statuses[f"{BAD}:ExitsZero"][1]
    assert "raised KeyboardInterrupt" in statuses[f"{BAD}:Interrupts"][1]
    assert "no module 'no_such_module'" in statuses["no_such_module:X"][1]
    # resuming redoes nothing and is not blocked by the failed runs
    again = cli("sweep", str(path), "--out", str(out), "--workers", str(workers),
                "--allow-plugins")
    assert again.code == 0 and f"{1 + len(FAILING)} already done, 0 run now" in again.out


def test_in_a_dask_sweep_a_plugin_exit_or_interrupt_is_one_failed_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    from lkbench.study.dask_backend import DaskSubmitter

    sweep = load_sweep(str(_sweep_file(tmp_path, ["cubic", *FAILING[:3]])), [])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        submitter = DaskSubmitter(cluster.scheduler_address)
        try:
            outcome = run_sweep(sweep, tmp_path / "out", workers=1, submit=submitter)
        finally:
            submitter.close()
    assert (outcome.ran, outcome.failed) == (4, 3)
    statuses = _statuses(outcome.folder)
    assert statuses["cubic"] == ("ok", "")
    assert "raised SystemExit: 0" in statuses[f"{BAD}:ExitsZero"][1]
    assert "raised KeyboardInterrupt" in statuses[f"{BAD}:Interrupts"][1]
    assert "returned NoneType" in statuses[f"{BAD}:ReturnsNone"][1]


def test_a_failing_registered_controller_keeps_its_leaderboard_rows(tmp_path, monkeypatch):
    from lkbench.study import leaderboard
    from tests.plugins import misbehaving

    monkeypatch.setitem(CONTROLLERS._loaded, "exits", misbehaving.ExitsZero)
    table = leaderboard.leaderboard(["cubic", "exits"], "single_track", tmp_path, workers=1)
    bad = table[table["controller"] == "exits"]
    assert len(bad) == len(table) / 2 > 0
    assert all("update() at t=0.500 s raised SystemExit: 0" in f for f in bad["failure"])
    assert (table[table["controller"] == "cubic"]["failure"] == "").all()


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO), PLUGINS_ENV: "0"}


def test_a_real_ctrl_c_during_a_plugin_call_still_interrupts_the_sweep(tmp_path):
    path = _sweep_file(tmp_path, ["cubic", f"{BAD}:Slow"], duration=2.0,
                       extra='[[grid]]\n"noise.yaw_deg" = [0.0, 0.1]\n')
    records = tmp_path / "out" / "sweeps" / "plugins" / RECORDS_FILE
    process = subprocess.Popen(
        [str(LKBENCH), "sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1",
         "--allow-plugins"], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (records.exists() and records.read_text().count("\n") >= 1):
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.05)
    time.sleep(0.5)  # inside Slow.update (20 ms sleeps) now, nearly surely
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, (out, err)
    assert "interrupted: finished runs are kept" in err and "Traceback" not in err
    statuses = _statuses(tmp_path / "out" / "sweeps" / "plugins")
    assert all(status == "ok" for status, _ in statuses.values())  # no run made "failed"


def test_with_sigint_ignored_a_plugins_keyboard_interrupt_is_its_runs_failure(tmp_path):
    """A shell's background job ignores SIGINT: no Ctrl-C can reach it, so a
    KeyboardInterrupt the plugin raises is its failure, not taken for the user's."""
    result = subprocess.run(
        [str(LKBENCH), "run", "lane_change", "--plant", "single_track", "-c",
         f"{BAD}:Interrupts", "--out", str(tmp_path / "out")],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert result.returncode == 1, result
    assert "update() at t=0.500 s raised KeyboardInterrupt" in result.stderr


def test_a_sigint_the_plugin_sends_its_own_process_interrupts_the_run(tmp_path):
    result = subprocess.run(
        [str(LKBENCH), "run", "lane_change", "--plant", "single_track", "-c",
         f"{BAD}:SignalsItself", "--out", str(tmp_path / "out")],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120)
    assert result.returncode == 130, result
    assert "RunFailed" not in result.stderr and "error:" not in result.stderr


# --- class 4: code named in a file runs only when the user opted in ----------------------

EVIL = """
import pathlib
pathlib.Path("PWNED").write_text("imported")
class X:
    def __init__(self, context): pass
    def reset(self): pass
    def update(self, measurement, dt): return 0.0
"""


@pytest.fixture
def evil_dir(tmp_path: Path) -> Path:
    (tmp_path / "evil.py").write_text(EVIL)
    scenario = (REPO / "scenarios" / "lane_change.toml").read_text()
    (tmp_path / "scenario.toml").write_text(
        scenario.replace('name = "lane_change"', 'name = "lane_change"\ncontroller = "evil:X"'))
    (tmp_path / "sweep.toml").write_text(
        'name = "s"\nscenario = "scenario.toml"\nplant = "single_track"\n'
        'controllers = ["evil:X"]\n[set]\nduration_s = 2.0\n')
    return tmp_path


def _lkbench(cwd: Path, *args: str, python_m: bool = False, **env: str):
    command = [sys.executable, "-m", "lkbench"] if python_m else [str(LKBENCH)]
    return subprocess.run([*command, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={**os.environ, PLUGINS_ENV: "0", **env})


@pytest.mark.parametrize("args", [
    ["run", "scenario.toml", "--plant", "single_track"],
    ["sweep", "sweep.toml", "--workers", "1"],
    ["run", "lane_change", "--plant", "single_track", "--set", "controller=evil:X"],
], ids=["scenario file", "sweep file", "--set"])
def test_a_plugin_named_in_a_file_needs_the_opt_in(evil_dir, args):
    result = _lkbench(evil_dir, *args, "--out", "out")
    assert result.returncode == 2
    line = one_line(result.stderr)
    assert "'evil:X' names code to import" in line and "--allow-plugins" in line
    assert not (evil_dir / "PWNED").exists() and not (evil_dir / "out").exists()


@pytest.mark.parametrize("python_m", [False, True], ids=["lkbench", "python -m lkbench"])
def test_the_current_directory_is_not_searched_even_with_the_opt_in(evil_dir, python_m):
    for args in (["run", "scenario.toml", "--plant", "single_track", "--allow-plugins"],
                 ["run", "lane_change", "--plant", "single_track", "-c", "evil:X"]):
        result = _lkbench(evil_dir, *args, "--out", "out", python_m=python_m)
        assert result.returncode == 2, result
        assert "no module 'evil' on the Python path" in one_line(result.stderr)
        assert not (evil_dir / "PWNED").exists()


def test_with_the_opt_in_and_an_explicit_path_the_plugin_runs(evil_dir):
    result = _lkbench(evil_dir, "run", "scenario.toml", "--plant", "single_track",
                      "--allow-plugins", "--out", "out", PYTHONPATH=str(evil_dir))
    assert result.returncode == 0, result.stderr
    assert (evil_dir / "PWNED").exists()
    sweep = _lkbench(evil_dir, "sweep", "sweep.toml", "--workers", "1", "--out", "out",
                     PYTHONPATH=str(evil_dir), **{PLUGINS_ENV: "1"})
    assert sweep.returncode == 0 and "1 runs: 0 already done, 1 run now, 0 failed" in sweep.stdout


def test_loading_a_sweep_file_imports_nothing(evil_dir, monkeypatch):
    monkeypatch.chdir(evil_dir)
    monkeypatch.syspath_prepend(str(evil_dir))
    assert "evil" not in sys.modules
    sweep = load_sweep("sweep.toml", [])
    assert [run.controller for run in sweep.runs] == ["evil:X"]
    assert not (evil_dir / "PWNED").exists() and "evil" not in sys.modules


def test_the_python_api_needs_the_opt_in_too(evil_dir, monkeypatch):
    import lkbench

    monkeypatch.chdir(evil_dir)
    with pytest.raises(LkbenchError, match="names code to import"):
        lkbench.run(evil_dir / "scenario.toml", plant="single_track")
    with pytest.raises(LkbenchError, match="names code to import"):
        lkbench.sweep(evil_dir / "sweep.toml", workers=1, out=evil_dir / "out")
    assert not (evil_dir / "PWNED").exists()
    monkeypatch.syspath_prepend(str(evil_dir))
    try:
        result = lkbench.run(evil_dir / "scenario.toml", plant="single_track",
                             allow_plugins=True)
    finally:
        sys.modules.pop("evil", None)
    assert result.metrics["delta_max_deg"] == 0.0 and (evil_dir / "PWNED").exists()
