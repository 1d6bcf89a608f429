"""The catalogue of bad inputs: each gives one line naming what is wrong, exit 2, no output.

Scenario files, sweep files, vehicle files, MJCF models, CLI arguments and controller
designs. Every case runs the real command line in-process.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from lkbench.vehicle.mjcf import vehicle_spec
from lkbench.vehicle.vehicle_file import VehicleFile

REPO = Path(__file__).resolve().parents[1]
GOOD_SCENARIO = (REPO / "scenarios" / "lane_change.toml").read_text()
GOOD_DLC = (REPO / "scenarios" / "iso3888_1.toml").read_text()
SWEEP = """
name = "bad_input_sweep"
scenario = "circle_300"
plant = "single_track"
controllers = ["cubic"]
seeds = [0, 1]
[set]
"duration_s" = 5.0
[[grid]]
"noise.yaw_deg" = [0.0, 0.5, 1.0]
"""


def replaced(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` replaced; a mutation that finds nothing to replace is a bug of
    the test, not a passing case."""
    assert old in text, old
    return text.replace(old, new)


NAMED_FILES = ("sedan_215_55R17.tir", "scene.xml", "sedan_chassis.toml",
               "sedan_front_suspension.toml", "sedan_rear_suspension.toml",
               "sedan_steering.toml")
"""The files the shipped vehicle file names (relative to itself)."""
GOOD_VEHICLE = (REPO / "vehicle_mjcf" / "vehicle.toml").read_text()
for _name in NAMED_FILES:
    GOOD_VEHICLE = replaced(GOOD_VEHICLE, f'"{_name}"', f'"{REPO / "vehicle_mjcf" / _name}"')
"""The shipped vehicle file, its tire, scene and subsystem files named absolutely (copies
go elsewhere)."""
GOOD_MJCF = vehicle_spec(VehicleFile()).to_xml()
"""The shipped car as one complete MJCF, as a user's own (the scene with the car in it)."""
GOOD_MJCF_VEHICLE = re.sub(
    r'scene = "[^"]*"\n\n\[subsystems\]\n(?:[a-z_]+ = "[^"]*"\n)+', 'mjcf = "sedan.xml"\n',
    GOOD_VEHICLE)
"""The shipped vehicle file for a complete MJCF ``sedan.xml`` instead of its subsystems."""
assert 'mjcf = "sedan.xml"' in GOOD_MJCF_VEHICLE and "\n[subsystems]" not in GOOD_MJCF_VEHICLE


def assert_clean_failure(result, message: str, out: Path) -> None:
    """Exit 2, exactly one line on stderr containing ``message``, no traceback, no output."""
    assert result.code == 2, (result.code, result.err)
    lines = result.err.strip().splitlines()
    assert len(lines) == 1, result.err
    assert lines[0].startswith("error: ")
    assert message in lines[0], lines[0]
    assert "Traceback" not in result.err
    assert not out.exists()


# --- scenario files -------------------------------------------------------------------

SCENARIO_FILES = [
    ("unknown top-level key", "colour = 'red'\n" + GOOD_SCENARIO, "colour: unknown key"),
    ("wrong type", replaced(GOOD_SCENARIO, "speed_m_s = 22.0", 'speed_m_s = "fast"'),
     "speed_m_s:"),
    ("zero speed", replaced(GOOD_SCENARIO, "speed_m_s = 22.0", "speed_m_s = 0.0"), "speed_m_s:"),
    ("negative speed", replaced(GOOD_SCENARIO, "speed_m_s = 22.0", "speed_m_s = -22.0"),
     "speed_m_s:"),
    ("infinite duration", replaced(GOOD_SCENARIO, "duration_s = 13.5", "duration_s = inf"),
     "duration_s: must be a finite number"),
    ("NaN speed", replaced(GOOD_SCENARIO, "speed_m_s = 22.0", "speed_m_s = nan"),
     "speed_m_s: must be a finite number"),
    ("negative noise", GOOD_SCENARIO + "\n[noise]\nposition_m = -0.01\n", "noise.position_m:"),
    ("negative added mass", GOOD_SCENARIO + "\n[perturbation]\nadded_mass_kg = -100.0\n",
     "perturbation.added_mass_kg:"),
    ("zero radius", replaced(GOOD_SCENARIO, '{ type = "line", length_m = 76.0 }',
                                          '{ type = "arc", length_m = 40.0, radius_m = 0.0 }'),
     "road.segments.0.arc.radius_m:"),
    ("unknown segment type", replaced(GOOD_SCENARIO, 'type = "line"', 'type = "spiral"'),
     "road.segments.0:"),
    ("unknown nested key", replaced(GOOD_SCENARIO, "rate_hz = 100.0", "rate_hz = 100.0\nfoo = 1"),
     "control.foo: unknown key"),
    ("missing required key", replaced(GOOD_SCENARIO, "speed_m_s = 22.0", ""),
     "speed_m_s: required key is missing"),
    ("malformed TOML", replaced(GOOD_SCENARIO, "[road]", "[road"), "malformed TOML"),
    ("zero lane step", GOOD_SCENARIO + "\n[lane_step]\ntime_s = 1.0\noffset_m = 0.0\n",
     "lane_step:"),
    ("shift without offset", replaced(GOOD_SCENARIO, '{ type = "line", length_m = 76.0 }',
                                                   '{ type = "shift", length_m = 30.0 }'),
     "road.segments.0.shift.offset_m: required key is missing"),
    ("road and double lane change", GOOD_SCENARIO + "\n[double_lane_change]\n",
     "give exactly one of [road] and [double_lane_change]"),
    ("negative lane offset", replaced(GOOD_DLC, "lane_offset_m = 3.5", "lane_offset_m = -3.5"),
     "double_lane_change.lane_offset_m:"),
    ("unknown double lane change key", replaced(GOOD_DLC, "exit_m = 50.0", "exit_m = 50.0\nw = 2"),
     "double_lane_change.w: unknown key"),
]


@pytest.mark.parametrize(("text", "message"), [c[1:] for c in SCENARIO_FILES],
                         ids=[c[0] for c in SCENARIO_FILES])
def test_bad_scenario_file(cli, tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    result = cli("run", str(path), "-c", "cubic", "--plant", "single_track", "--out", str(out))
    assert_clean_failure(result, f"{path}: {message}" if ":" in message else message, out)


# --- sweep files ----------------------------------------------------------------------

SWEEP_FILES = [
    ("unknown key", "colour = 1\n" + SWEEP, "colour: unknown key"),
    ("negative grid value",
     SWEEP.replace('"noise.yaw_deg" = [0.0, 0.5, 1.0]', '"noise.yaw_deg" = [0.0, -1.0]'),
     "grid.noise.yaw_deg:"),
    ("grid value not a list",
     SWEEP.replace('"noise.yaw_deg" = [0.0, 0.5, 1.0]', '"noise.yaw_deg" = 1.0'),
     "grid.0.noise.yaw_deg: must be a non-empty list"),
    ("bad fixed override", SWEEP.replace('"duration_s" = 5.0', '"duration_s" = -1.0'),
     "set.duration_s:"),
    ("unknown grid key", SWEEP.replace('"noise.yaw_deg"', '"noise.colour"'),
     "grid.noise.colour: unknown key"),
    ("unknown base scenario", SWEEP.replace('scenario = "circle_300"', 'scenario = "nowhere"'),
     "scenario: unknown scenario 'nowhere'"),
    ("negative seed", SWEEP.replace("seeds = [0, 1]", "seeds = [-1]"), "seeds.0:"),
    ("unknown controller", SWEEP.replace('controllers = ["cubic"]', 'controllers = ["nope"]'),
     "unknown controller 'nope'"),
]


@pytest.mark.parametrize(("text", "message"), [c[1:] for c in SWEEP_FILES],
                         ids=[c[0] for c in SWEEP_FILES])
def test_bad_sweep_file(cli, tmp_path, text, message):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert_clean_failure(cli("sweep", str(path), "--out", str(out)), message, out)


# --- vehicle files and MJCF -----------------------------------------------------------


def _vehicle(tmp_path: Path, vehicle_text: str, mjcf_text: str | None = None) -> Path:
    mjcf = tmp_path / "model.xml"
    mjcf.write_text(GOOD_MJCF if mjcf_text is None else mjcf_text)
    path = tmp_path / "vehicle.toml"
    path.write_text(vehicle_text.replace('mjcf = "sedan.xml"', f'mjcf = "{mjcf.name}"'))
    return path


VEHICLE_FILES = [
    ("negative tire stiffness",
     re.sub(r"lky_front = [0-9.]+", "lky_front = -1.0", GOOD_VEHICLE),
     None, "vehicle.toml: tire.lky_front:"),
    ("unknown vehicle key", GOOD_VEHICLE + "\n[body]\nmass_kg = 1500.0\n", None,
     "vehicle.toml: body: unknown key"),
    ("NaN friction", re.sub(r"friction_scale = [0-9.]+", "friction_scale = nan",
                            GOOD_VEHICLE), None,
     "tire.friction_scale: must be a finite number"),
    ("MJCF and subsystems", 'mjcf = "sedan.xml"\n' + GOOD_VEHICLE, None,
     "vehicle.toml: mjcf: give either mjcf (a complete MJCF) or [subsystems] and scene"),
    ("no scene", re.sub(r'scene = "[^"]*"', "", GOOD_VEHICLE), None,
     "vehicle.toml: scene: required key is missing (or give mjcf, a complete MJCF)"),
    ("missing subsystem file", re.sub(r'chassis = "[^"]*"', 'chassis = "absent.toml"',
                                      GOOD_VEHICLE), None,
     "vehicle.toml: subsystems.chassis: "),
    ("the former bushing table", GOOD_VEHICLE + "\n[bushing]\nstiffness_x_n_m = 5.0e5\n", None,
     "vehicle.toml: bushing: the bushings are in the [bushing] tables of the suspension"),
    ("unknown subsystem",
     GOOD_VEHICLE.replace("[subsystems]\n", '[subsystems]\nengine = "v8.toml"\n'), None,
     "vehicle.toml: subsystems.engine: unknown key"),
    ("missing MJCF file", GOOD_MJCF_VEHICLE.replace('mjcf = "sedan.xml"', 'mjcf = "absent.xml"'),
     None, "absent.xml"),
    ("malformed MJCF", GOOD_MJCF_VEHICLE, "<mujoco><worldbody><body>",
     "model.xml: XML parse error"),
    ("negative body mass in MJCF", GOOD_MJCF_VEHICLE,
     re.sub(r'mass="[0-9.]+"', 'mass="-5"', GOOD_MJCF, count=1),
     "model.xml: Error: mass and inertia of moving bodies must be larger than mjMINVAL"),
]


@pytest.mark.parametrize(("vehicle_text", "mjcf_text", "message"),
                         [c[1:] for c in VEHICLE_FILES], ids=[c[0] for c in VEHICLE_FILES])
def test_bad_vehicle_file_or_mjcf(cli, tmp_path, vehicle_text, mjcf_text, message):
    vehicle = _vehicle(tmp_path, vehicle_text, mjcf_text)
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                 "--set", f'vehicle_file="{vehicle}"', "--out", str(out))
    assert_clean_failure(result, message, out)


# --- CLI arguments --------------------------------------------------------------------

CLI_ARGS = [
    (["run", "no_such_scenario"], "unknown scenario 'no_such_scenario'"),
    (["run", "missing/file.toml"], "missing/file.toml: file not found"),
    (["run", "lane_change", "-c", "nope"], "unknown controller 'nope'"),
    (["run", "lane_change", "--plant", "nope", "-c", "cubic"], "unknown plant 'nope'"),
    (["run", "lane_change", "--set", "speed_m_s"], "--set: speed_m_s: expected KEY.SUB=VALUE"),
    (["run", "lane_change", "--set", "speed_m_s=-3"], "(with --set): speed_m_s:"),
    (["run", "lane_change", "--set", "control.rate_hz=fast"], "control.rate_hz:"),
    (["run", "lane_change", "--set", "noise.yaw_deg=-1"], "noise.yaw_deg:"),
    (["run", "lane_change", "--set", "speed_m_s.x=1"], "speed_m_s"),
    (["run", "lane_change", "--set", "plants.single_track.max_step_s=0", "--plant",
      "single_track", "-c", "cubic"],
     "lane_change.toml (with --set): plants.single_track.max_step_s:"),
    (["sweep", "no_such_sweep"], "unknown sweep 'no_such_sweep'"),
    (["sweep", "paper_mass", "--scheduler", "localhost"],
     "--scheduler 'localhost': expected an address like tcp://HOST:PORT"),
]


# --- controller designs --------------------------------------------------------------

DESIGNS = [
    (["design", "cubic"], "'cubic' is not an H∞ controller"),
    (["design", "proposed_hinf", "--set", "controllers.proposed_hinf.backoff=2"],
     "controllers.proposed_hinf.backoff: Input should be less than or equal to 1"),
    (["design", "proposed_hinf", "--set", "controllers.proposed_hinf.offset_point=nose"],
     "controllers.proposed_hinf.offset_point: Input should be 'cg' or 'preview'"),
    (["design", "heading_hinf", "--set", "controllers.heading_hinf.colour=1"],
     "controllers.heading_hinf.colour: unknown key"),
]


@pytest.mark.parametrize(("args", "message"), CLI_ARGS + DESIGNS,
                         ids=[" ".join(a[0]) for a in CLI_ARGS + DESIGNS])
def test_bad_arguments_and_design_requests(cli, tmp_path, args, message):
    out = tmp_path / "out"
    assert_clean_failure(cli(*args, "--out", str(out)), message, out)


def test_infeasible_weights_fail_the_design_in_one_line(cli, tmp_path, monkeypatch):
    """An unstable performance weight: its mode is out of the controller's reach."""
    import control as ct

    from lkbench.control import hinf, weights

    monkeypatch.setattr(weights, "paper_offset_weight", lambda: ct.tf([10.0, 0.1], [1.0, -0.1]))
    hinf.clear_design_caches()
    out = tmp_path / "out"
    try:
        result = cli("design", "proposed_hinf", "--out", str(out))
    finally:
        hinf.clear_design_caches()
    assert_clean_failure(result, "H-infinity synthesis failed (undetectable)", out)


def test_catalogue_has_at_least_twenty_cases():
    cases = SCENARIO_FILES + SWEEP_FILES + VEHICLE_FILES + CLI_ARGS + DESIGNS
    assert len(cases) + 1 >= 20
