"""Issue 14, classes 3 and 5: inputs that used to end in a traceback or a silently wrong
result. Each bad input is one line ``error: FILE: KEY: what is wrong``, exit 2, nothing
written; the results that were silently wrong are now right (checked against an
independent computation).
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from lkbench.validation import MAX_FILE_BYTES
from tests.test_bad_inputs import (
    GOOD_MJCF,
    GOOD_MJCF_VEHICLE,
    GOOD_SCENARIO,
    GOOD_VEHICLE,
    assert_clean_failure,
)

REPO = Path(__file__).resolve().parents[1]
LANE_STEP = REPO / "tests" / "lane_step_20m.toml"
"""A scenario with a lane step (at 1.0 s of 8 s): the shipped lane change is a road shift."""
DEEP = 3000
SWEEP = """
name = "inputs"
scenario = "lane_change"
plant = "single_track"
controllers = ["cubic"]
[set]
duration_s = 2.0
"""


def _run(cli, path: Path, out: Path, *extra: str):
    return cli("run", str(path), "-c", "cubic", "--plant", "single_track", "--out", str(out),
               *extra)


# --- class 5: files that are not what they claim -------------------------------------------

def test_non_utf8_files_are_one_line(cli, tmp_path):
    scenario = tmp_path / "latin1.toml"
    scenario.write_bytes(GOOD_SCENARIO.replace("lane_change", "lane_ch\xe4nge").encode("latin-1"))
    assert_clean_failure(_run(cli, scenario, tmp_path / "out"),
                         f"{scenario}: not UTF-8 text (byte 0xe4 at offset", tmp_path / "out")
    sweep = tmp_path / "sweep.toml"
    sweep.write_bytes(b"\xff\xfe" + SWEEP.encode("utf-16-le"))
    assert_clean_failure(cli("sweep", str(sweep), "--out", str(tmp_path / "out")),
                         f"{sweep}: not UTF-8 text (byte 0xff at offset 0)", tmp_path / "out")
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_bytes(GOOD_VEHICLE.replace("Mid-size", "Mid-size \xe9").encode("latin-1"))
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", f'vehicle_file="{vehicle}"', "--out", str(tmp_path / "out")),
                         f"{vehicle}: not UTF-8 text", tmp_path / "out")


DEEP_TEXTS = [
    ("arrays", f"x = {'[' * DEEP}{']' * DEEP}\n"),
    ("inline tables", f"x = {'{a = ' * DEEP}1{'}' * DEEP}\n"),
    ("dotted key", f"{'.'.join(['a'] * DEEP)} = 1\n"),
    ("table headers", f"[{'.'.join(['t'] * DEEP)}]\n"),
    ("33 levels, parsed fine", f"x = {'[' * 33}{']' * 33}\n"),
]


@pytest.mark.parametrize("text", [t for _, t in DEEP_TEXTS], ids=[n for n, _ in DEEP_TEXTS])
def test_deep_nesting_in_a_file_is_one_line(cli, tmp_path, text):
    path = tmp_path / "deep.toml"
    path.write_text(GOOD_SCENARIO + text)
    assert_clean_failure(_run(cli, path, tmp_path / "out"),
                         f"{path}: nested deeper than 32 levels", tmp_path / "out")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP.replace("[set]", text + "[set]"))
    assert_clean_failure(cli("sweep", str(sweep), "--out", str(tmp_path / "out")),
                         f"{sweep}: nested deeper than 32 levels", tmp_path / "out")


@pytest.mark.parametrize("override", [
    f"plants.single_track.{'.'.join(['a'] * DEEP)}=1",
    f"noise.position_m={'[' * DEEP}{']' * DEEP}",
    f"controllers.cubic.x={'{a = ' * DEEP}1{'}' * DEEP}",
], ids=["key", "array value", "table value"])
def test_deep_nesting_in_set_is_one_short_line(cli, tmp_path, override):
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                 "--set", override, "--out", str(tmp_path / "out"))
    assert_clean_failure(result, "nested deeper than 32 levels", tmp_path / "out")
    assert len(result.err) < 200


def test_deep_keys_in_a_sweep_grid_are_one_line(cli, tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP + f'[[grid]]\n"{".".join(["a"] * DEEP)}" = [1]\n')
    result = cli("sweep", str(sweep), "--out", str(tmp_path / "out"))
    assert_clean_failure(result, "unknown key", tmp_path / "out")


SPECIAL_FILES = [("/dev/zero", "not a regular file"), ("/dev/null", "not a regular file"),
                 (".", "not a regular file")]


@pytest.mark.parametrize(("name", "message"), SPECIAL_FILES, ids=[n for n, _ in SPECIAL_FILES])
def test_a_device_or_folder_as_a_file_is_one_line(cli, tmp_path, name, message):
    path = Path(name) if name.startswith("/") else tmp_path
    out = tmp_path / "out"
    assert_clean_failure(cli("run", str(path), "--out", str(out)), message, out)
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                             "--set", f'vehicle_file="{path}"', "--out", str(out)), message, out)
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_text(GOOD_MJCF_VEHICLE.replace('mjcf = "sedan.xml"', f'mjcf = "{path}"'))
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", f'vehicle_file="{vehicle}"', "--out", str(out)),
                         f"{vehicle}: mjcf: {path}: {message}", out)


def test_a_fifo_is_refused_without_blocking(cli, tmp_path):
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    assert_clean_failure(cli("run", str(fifo), "--out", str(tmp_path / "out")),
                         f"{fifo}: not a regular file", tmp_path / "out")


def test_a_file_larger_than_the_bound_is_refused_unread(cli, tmp_path):
    path = tmp_path / "huge.toml"
    with path.open("wb") as file:  # sparse: no disk space used
        file.truncate(MAX_FILE_BYTES + 1)
    assert_clean_failure(_run(cli, path, tmp_path / "out"),
                         f"{path}: file of {MAX_FILE_BYTES + 1} bytes is larger than "
                         f"{MAX_FILE_BYTES} bytes", tmp_path / "out")


# --- class 5: MJCF files without what lkbench reads --------------------------------------

def _with_mjcf(tmp_path: Path, mjcf: str) -> Path:
    (tmp_path / "model.xml").write_text(mjcf)
    vehicle = tmp_path / "vehicle.toml"
    vehicle.write_text(GOOD_MJCF_VEHICLE.replace('mjcf = "sedan.xml"', 'mjcf = "model.xml"'))
    return vehicle


ENTITIES = ('<!DOCTYPE lolz [<!ENTITY lol "lol">'
            + "".join(f'<!ENTITY lol{i} "{(f"&lol{i - 1};" if i > 1 else "&lol;") * 10}">'
                      for i in range(1, 10)) + "]>\n")
MJCF_CASES = [
    ("renamed chassis", GOOD_MJCF.replace('name="chassis"', 'name="body"'),
     "no body named chassis"),
    ("renamed wheel", GOOD_MJCF.replace('name="wheel_rr"', 'name="wheel_4"'),
     "no body named wheel_rr"),
    ("renamed spin joint", GOOD_MJCF.replace('name="wheel_fl_spin"', 'name="spin1"'),
     "no joint named wheel_fl_spin"),
    ("no rack drive", GOOD_MJCF.replace('name="rack_drive"', 'name="rack"', 1),
     "no equality named rack_drive"),
    ("no drive actuator", GOOD_MJCF.replace('name="drive_rl"', 'name="motor"'),
     "no actuator named drive_rl"),
    ("entity expansion", GOOD_MJCF.replace("<mujoco", ENTITIES + "<mujoco", 1).replace(
        'name="chassis"', 'name="&lol9;"'), "has a <!DOCTYPE> (XML entities are not accepted)"),
    ("external entity", GOOD_MJCF.replace(
        "<mujoco", '<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>\n<mujoco', 1),
     "has a <!DOCTYPE>"),
]


@pytest.mark.parametrize(("mjcf", "message"), [c[1:] for c in MJCF_CASES],
                         ids=[c[0] for c in MJCF_CASES])
@pytest.mark.parametrize("plant", ["multibody", "single_track"])
def test_an_mjcf_without_the_elements_lkbench_reads_is_one_line(cli, tmp_path, mjcf, message,
                                                                plant):
    assert mjcf != GOOD_MJCF
    vehicle = _with_mjcf(tmp_path, mjcf)
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", plant,
                 "--set", f'vehicle_file="{vehicle}"', "--out", str(out))
    assert_clean_failure(result, message, out)


def test_a_chassis_that_is_not_free_is_one_line(cli, tmp_path):
    mjcf = re.sub(r'<joint name="chassis"[^>]*type="free"/>',
                  '<joint name="chassis" type="slide" axis="1 0 0"/>', GOOD_MJCF)
    assert mjcf != GOOD_MJCF
    vehicle = _with_mjcf(tmp_path, mjcf)
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                 "--set", f'vehicle_file="{vehicle}"', "--out", str(tmp_path / "out"))
    assert_clean_failure(result, "joint chassis is not a free joint", tmp_path / "out")


# --- class 3: a lane step at or after the end ------------------------------------------------

@pytest.mark.parametrize("time_s", [8.0, 9.0, 100.0])
def test_a_lane_step_at_or_after_the_end_is_refused(cli, tmp_path, time_s):
    path = tmp_path / "late.toml"
    text = LANE_STEP.read_text()
    assert "time_s = 1.0" in text
    path.write_text(text.replace("time_s = 1.0", f"time_s = {time_s}"))
    assert_clean_failure(_run(cli, path, tmp_path / "out"),
                         f"{path}: lane_step.time_s: must be less than duration_s = 8 s "
                         f"(got {time_s:g})", tmp_path / "out")


def test_a_lane_step_after_the_last_sample_gives_undefined_metrics(cli, tmp_path):
    """7.995 s lies between the last sample (7.99 s) and the end (8 s): nothing to judge."""
    result = cli("run", str(LANE_STEP), "-c", "cubic", "--plant", "single_track", "--json",
                 "--set", "lane_step.time_s=7.995", "--out", str(tmp_path))
    assert result.code == 0, result.err
    metrics = json.loads(result.out)
    assert metrics["t_s_s"] is None and metrics["y_e_max_m"] is None
    assert metrics["delta_max_deg"] == 0.0  # the car never had a reason to steer


def test_in_a_sweep_a_late_lane_step_is_a_completed_run(cli, tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP.replace("duration_s = 2.0", "duration_s = 1.005")  # step at 1.0
                     .replace('scenario = "lane_change"', f'scenario = "{LANE_STEP}"'))
    result = cli("sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "1")
    assert result.code == 0 and "1 run now, 0 failed" in result.out, result.out + result.err
    (line,) = (tmp_path / "out" / "sweeps" / "inputs" / "runs.jsonl").read_text().splitlines()
    record = json.loads(line)
    assert record["status"] == "ok" and record["metrics"]["delta_max_deg"] == 0.0


# --- class 3: a road that crosses itself ---------------------------------------------------

CROSSING = """
name = "crossing"
duration_s = 22.0
speed_m_s = 15.0
[road]  # east 100 m, a 270 deg left turn of radius 30 m, then south across the first line
segments = [
  { type = "line", length_m = 100.0 },
  { type = "arc", length_m = 141.3716694115407, radius_m = 30.0, turn = "left" },
  { type = "line", length_m = 150.0 },
]
[control]
preview_distance_m = 10.0
[lane_step]
time_s = 16.0
offset_m = 0.5
"""


def test_lane_tracking_stays_on_its_branch_where_the_road_crosses_itself(tmp_path):
    import lkbench

    path = tmp_path / "crossing.toml"
    path.write_text(CROSSING)
    result = lkbench.run(path, controller="cubic", plant="single_track")
    frame = result.timeseries
    steps = np.diff(frame["lane_station_m"].to_numpy())
    dt, speed = 0.01, 15.0
    assert np.all(np.abs(steps - speed * dt) < 0.05 * speed * dt)  # no jump to the other branch
    # on the last line (southwards from (70, 30)) the offset is x - 70, east being left;
    # the target lane lies 0.5 m further left from t = 16 s
    south = frame["lane_station_m"] > 100.0 + 141.3716694115407
    expected = frame["x_m"] - 70.0 - np.where(frame["time_s"] >= 16.0, 0.5, 0.0)
    assert south.sum() > 300
    assert np.max(np.abs(frame["lane_offset_m"][south] - expected[south])) < 1e-6
    crossing = south & (frame["y_m"].abs() < 2.0)  # the samples around the crossing itself
    assert crossing.sum() > 10
    assert math.isfinite(result.metrics["t_s_s"]) and result.metrics["t_s_s"] < 2.0


def test_a_global_projection_near_the_crossing_does_see_the_other_branch(tmp_path):
    """The check above can fail: the nearest point of the whole road is on the first line."""
    from lkbench.scenario.config import load_scenario
    from lkbench.scenario.road import RoadTracker

    path = tmp_path / "crossing.toml"
    path.write_text(CROSSING)
    road = load_scenario(str(path)).build_road()
    assert road.project(70.3, 0.1, 271.3).point.s == pytest.approx(70.3)
    tracker = RoadTracker(road)
    tracker.project(70.3, 1.0)  # first projection: global, the south branch is nearest
    assert tracker.project(70.3, 0.1).point.s == pytest.approx(100.0 + 141.372 + 29.9, abs=0.01)
