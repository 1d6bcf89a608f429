"""Issue 14, property test: random mutations of scenario and sweep files and of ``--set``
strings always end in exit 0, 1 or 2, never in a traceback, and write nothing outside
``--out``.

Each example runs the real command line in-process, in a fresh folder: ``in/`` holds the
files, the working directory is ``cwd/``, the output goes to ``out/``. Afterwards every
file under the example's folder must be an input (unchanged) or under ``out/``, and none
of the absolute paths the mutations may name exists.

Budget: ``EXAMPLES`` examples per test (3 tests), no deadline per example (one run can
take a second when a mutation lengthens it), the single-track plant, runs of 0.6 s of
simulated time: ~30 s in all on one core. ``HYPOTHESIS_PROFILE=thorough`` runs 10x more.
"""

from __future__ import annotations

import contextlib
import copy
import io
import os
import shutil
import sys
import traceback
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from lkbench.cli import main
from lkbench.registry import PLUGINS_ENV

EXAMPLES = 60
settings.register_profile("default", max_examples=EXAMPLES, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.function_scoped_fixture])
settings.register_profile("thorough", max_examples=10 * EXAMPLES, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.function_scoped_fixture])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

ESCAPES = (f"/tmp/lkbench-fuzz-escape-{os.getpid()}", "../escape", "../../escape", "..", "/",
           ".", "", "a/../../../escape")
"""Path-like strings a mutation may put anywhere (names, files, keys); the absolute one is
this process's own, so that parallel test processes never clear or see each other's."""
NASTY_TEXT = (*ESCAPES, "x" * 300, "nul\x00byte", "ünïcode", "tab\there", "new\nline",
              "$(touch pwned)", "`id`", "C:\\windows", "evil:X", "os:system", "cubic",
              "single_track", "lane_change", "-", "--out", "nan", "inf", "1e309", "0x10")
NUMBERS = (0, 1, -1, 2, 3, 7, 100, 10**6, 10**12, 2**63, -(2**63), 0.0, -0.0, 1e-300, -1e-300,
           0.5, 0.01, 1e-9, 22.0, 1e9, 1e300, -1e300, float("nan"), float("inf"),
           float("-inf"))
KEYS = ("name", "description", "duration_s", "speed_m_s", "seed", "max_lane_offset_m", "plant",
        "controller", "vehicle_file", "road", "road.segments", "road.start_heading_deg",
        "road.segments.0", "road.segments.0.length_m", "road.segments.0.type", "lane_step",
        "lane_step.time_s", "lane_step.offset_m", "control", "control.rate_hz",
        "control.preview_distance_m", "control.max_steer_deg", "control.max_steer_rate_deg_s",
        "noise.position_m", "noise.yaw_deg", "perturbation.added_mass_kg",
        "perturbation.cornering_stiffness_scale", "metrics.settling_band_m",
        "metrics.steady_from_m", "plants", "plants.single_track.max_step_s",
        "plants.single_track.tire_law", "plants.single_track.min_speed_m_s",
        "controllers.cubic", "controllers.cubic.gain", "double_lane_change",
        "double_lane_change.lane_offset_m", "unknown_key", "a.b.c.d")
SWEEP_KEYS = ("name", "description", "scenario", "plant", "controllers", "save_timeseries",
              "seeds", "set", "set.duration_s", "set.noise.yaw_deg", "grid", "grid.0",
              "grid.0.noise.yaw_deg", "grid.0.duration_s", "grid.0.name", "grid.0.seed",
              "extra")

SCENARIO: dict[str, Any] = {
    "name": "fuzz", "duration_s": 0.6, "speed_m_s": 22.0,
    "road": {"segments": [{"type": "line", "length_m": 100.0}]},
    "lane_step": {"time_s": 0.3, "offset_m": 1.0},
    "control": {"rate_hz": 100.0, "preview_distance_m": 20.0},
}
SWEEP: dict[str, Any] = {
    "name": "fuzz_sweep", "scenario": "scenario.toml", "plant": "single_track",
    "controllers": ["cubic"], "seeds": [0], "set": {"duration_s": 0.6},
    "grid": [{"noise.yaw_deg": [0.0, 0.5]}],
}

scalars = st.one_of(st.sampled_from(NUMBERS), st.booleans(), st.sampled_from(NASTY_TEXT),
                    st.text(max_size=12), st.integers(), st.floats())
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(st.sampled_from(("a", "type", "length_m",
                                                                   "x")), inner, max_size=3)),
    max_leaves=6)


def _mutate(data: dict[str, Any], path: str, action: str, value: Any) -> None:
    """Set, delete or replace with a table the value at the dotted ``path`` (list indices
    are digits), creating tables on the way; a part that cannot be walked stops it."""
    node: Any = data
    parts = path.split(".")
    for part in parts[:-1]:
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict):
            node = node.setdefault(part, {})
        else:
            return
    last = parts[-1]
    if isinstance(node, list) and last.isdigit() and int(last) < len(node):
        node[int(last)] = value
    elif isinstance(node, dict):
        if action == "delete":
            node.pop(last, None)
        else:
            node[last] = value


mutations = st.lists(st.tuples(st.sampled_from(KEYS), st.sampled_from(("set", "delete")), values),
                     min_size=1, max_size=3)
sweep_mutations = st.lists(
    st.tuples(st.sampled_from(SWEEP_KEYS), st.sampled_from(("set", "delete")), values),
    min_size=1, max_size=3)
text_edits = st.lists(st.tuples(st.floats(0, 1), st.sampled_from(
    ("[", "]", "=", '"', "\n", "{", "}", ",", "\\", "\x00", "\xff", "#", "[[grid]]\n", "'''"))),
    max_size=2)
overrides = st.lists(st.tuples(st.sampled_from(KEYS), st.one_of(
    st.sampled_from(("1", "-1", "0", "nan", "inf", "1e9", "1e-300", '"x"', "[1, 2]", "{a = 1}",
                     "true", "", "=", "[[", '"evil:X"', '"../x"', f'"{ESCAPES[0]}"',
                     "'single_track'", '"cubic"')), st.text(max_size=10))), max_size=3)


def _dump(data: dict[str, Any], edits: list[tuple[float, str]]) -> bytes:
    """``data`` as TOML (or, if TOML cannot hold it, its repr), with raw text ``edits``
    inserted at relative positions: malformed files too."""
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError):
        text = repr(data)
    for where, snippet in edits:
        cut = round(where * len(text))
        text = text[:cut] + snippet + text[cut:]
    return text.encode("utf-8", errors="surrogateescape")


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*")
            if p.is_file() and not p.is_symlink()}


def _run(root: Path, files: dict[str, bytes], args: list[str], monkeypatch) -> None:
    """Run ``lkbench *args`` in ``root`` and check the properties."""
    for escape in (Path(ESCAPES[0]), root.parent / "escape"):  # only this test's own names
        shutil.rmtree(escape, ignore_errors=True)
    shutil.rmtree(root, ignore_errors=True)
    (root / "in").mkdir(parents=True)
    (root / "cwd").mkdir()
    for name, content in files.items():
        (root / "in" / name).write_bytes(content)
    before = _snapshot(root)
    monkeypatch.chdir(root / "cwd")
    monkeypatch.setattr(sys, "argv", ["lkbench", *args])
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:  # a traceback: the property is broken
        pytest.fail(f"lkbench {args} raised:\n{traceback.format_exc()}")
    stderr = err.getvalue()
    event(f"exit {code}")
    assert code in (0, 1, 2), (code, args, stderr)
    assert "Traceback" not in stderr and "Traceback" not in out.getvalue(), stderr
    if code:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (args, stderr)
    after = _snapshot(root)
    for name, content in before.items():
        assert after.get(name) == content, f"{name} changed: lkbench {args}"
    stray = [name for name in after if name not in before and not name.startswith("out/")]
    assert not stray, f"written outside --out: {stray}: lkbench {args}"
    assert not Path(ESCAPES[0]).exists(), f"{ESCAPES[0]} written: lkbench {args}"
    assert not (root.parent / "escape").exists(), f"../escape written: lkbench {args}"


@pytest.fixture
def workspace(tmp_path_factory, monkeypatch):
    monkeypatch.setenv(PLUGINS_ENV, "0")
    return tmp_path_factory.mktemp("fuzz") / "case"


RUN = ["-c", "cubic", "--plant", "single_track", "--out", "../out"]


@given(mutations, text_edits)
def test_mutated_scenario_files(workspace, monkeypatch, changes, edits):
    data = copy.deepcopy(SCENARIO)
    for path, action, value in changes:
        _mutate(data, path, action, value)
    _run(workspace, {"scenario.toml": _dump(data, edits)}, ["run", "../in/scenario.toml", *RUN],
         monkeypatch)


@given(sweep_mutations, text_edits)
def test_mutated_sweep_files(workspace, monkeypatch, changes, edits):
    data = copy.deepcopy(SWEEP)
    for path, action, value in changes:
        _mutate(data, path, action, value)
    files = {"scenario.toml": _dump(SCENARIO, []), "sweep.toml": _dump(data, edits)}
    _run(workspace, files, ["sweep", "../in/sweep.toml", "--workers", "1", "--out", "../out"],
         monkeypatch)


@given(overrides)
def test_set_strings(workspace, monkeypatch, pairs):
    sets = [f"--set={key}={value}" for key, value in pairs]
    _run(workspace, {"scenario.toml": _dump(SCENARIO, [])},
         ["run", "../in/scenario.toml", *sets, *RUN], monkeypatch)
