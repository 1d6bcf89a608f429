"""Issue 14, misconfiguration: option tables of no known controller or plant, duplicates
in sweeps, grids over the sweep's own keys, empty grids, sweeps too large to run, and
every bounded number of the scenario schema (docs/limits.md) - each one line, exit 2.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from lkbench.scenario.config import MAX_SEED, load_scenario, scenario_names
from lkbench.study.sweep_spec import MAX_RUNS, load_sweep
from tests.test_bad_inputs import GOOD_DLC, GOOD_SCENARIO, assert_clean_failure

RUN = ("-c", "cubic", "--plant", "single_track")
SWEEP = """
name = "config_sweep"
scenario = "lane_change"
plant = "single_track"
controllers = ["cubic"]
seeds = [0, 1]
[set]
"duration_s" = 2.0
[[grid]]
"noise.yaw_deg" = [0.0, 0.5]
"""


# --- option tables that name nothing -------------------------------------------------------

OPTION_TABLES = [
    ("controller typo", "\n[controllers.cubc]\ngain = 1.0\n",
     'controllers.cubc: options of an unknown controller (known: cubic, heading_hinf, '
     'heading_paper_fit, lqr, '
     'proposed_hinf, pure_pursuit, stanley, or a plugin MODULE:ATTRIBUTE)'),
    ("plant typo", "\n[plants.multibdy]\ntimestep_s = 0.001\n",
     "plants.multibdy: options of an unknown plant (known: commonroad_mb, multibody, "
     "single_track)"),
    ("half a plugin name", '\n[controllers."pkg:"]\ngain = 1.0\n',
     'controllers."pkg:": options of an unknown controller'),
]


@pytest.mark.parametrize(("table", "message"), [c[1:] for c in OPTION_TABLES],
                         ids=[c[0] for c in OPTION_TABLES])
def test_an_option_table_of_no_known_name_is_refused(cli, tmp_path, table, message):
    path = tmp_path / "typo.toml"
    path.write_text(GOOD_SCENARIO + table)
    out = tmp_path / "out"
    assert_clean_failure(cli("run", str(path), *RUN, "--out", str(out)), f"{path}: {message}",
                         out)


def test_an_option_table_set_by_a_sweep_is_checked_too(cli, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP + '[set.plants.single_trak]\n"max_step_s" = 0.001\n')
    out = tmp_path / "out"
    assert_clean_failure(cli("sweep", str(path), "--out", str(out)),
                         "plants.single_trak: options of an unknown plant", out)


def test_option_tables_of_known_names_and_plugins_are_accepted(tmp_path):
    path = tmp_path / "options.toml"
    path.write_text(GOOD_SCENARIO + '\n[controllers.lqr]\n[plants.single_track]\n'
                    'max_step_s = 0.002\n[controllers."my_package.module:Controller"]\n'
                    'gain = 1.0\n')
    scenario = load_scenario(str(path))
    from lkbench.registry import check_option_tables

    check_option_tables(scenario)  # the plugin table is not imported, only its form checked


# --- sweeps: duplicates, the sweep's own keys, empty grids ----------------------------------

SWEEPS = [
    ("seed twice", SWEEP.replace("seeds = [0, 1]", "seeds = [0, 1, 0]"),
     "seeds: 0 is listed twice"),
    ("controller twice", SWEEP.replace('controllers = ["cubic"]', 'controllers = ["cubic", '
                                       '"lqr", "cubic"]'), "controllers: 'cubic' is listed twice"),
    ("grid value twice", SWEEP.replace("[0.0, 0.5]", "[0.0, 0.5, 0.5]"),
     "grid.0.noise.yaw_deg: 0.5 is listed twice"),
    ("two points make one run", SWEEP + '[[grid]]\n"noise.yaw_deg" = [0.5]\n',
     "grid: points 1 (noise.yaw_deg = 0.5) and 2 (noise.yaw_deg = 0.5) make the same runs"),
    ("grid point equal to the base", SWEEP.replace('"noise.yaw_deg" = [0.0, 0.5]',
                                                   '"noise.yaw_deg" = [0.0]\n[[grid]]'),
     "grid: points 0 (noise.yaw_deg = 0.0) and 1 (the base scenario) make the same runs"),
    ("grid over seed", SWEEP + '[[grid]]\nseed = [1, 2]\n',
     "grid.1.seed: set the run's seed with the sweep's own key seeds = [...]"),
    ("grid over controller", SWEEP + '[[grid]]\ncontroller = ["lqr"]\n',
     "grid.1.controller: set the run's controller with the sweep's own key controllers"),
    ("set seed", SWEEP.replace('"duration_s" = 2.0', '"duration_s" = 2.0\nseed = 3'),
     "set.seed: set the run's seed with the sweep's own key seeds = [...]"),
    ("empty grid", "grid = []\n" + SWEEP.replace('[[grid]]\n"noise.yaw_deg" = [0.0, 0.5]\n', ""),
     "grid: List should have at least 1 item"),
    ("no seeds", SWEEP.replace("seeds = [0, 1]", "seeds = []"),
     "seeds: List should have at least 1 item"),
    ("no controllers", SWEEP.replace('controllers = ["cubic"]', "controllers = []"),
     "controllers: List should have at least 1 item"),
    ("seed too large", SWEEP.replace("seeds = [0, 1]", f"seeds = [{MAX_SEED}, -5]"),
     "seeds.1: Input should be greater than or equal to 0"),
]


@pytest.mark.parametrize(("text", "message"), [c[1:] for c in SWEEPS], ids=[c[0] for c in SWEEPS])
def test_a_misconfigured_sweep_is_one_line(cli, tmp_path, text, message):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert_clean_failure(cli("sweep", str(path), "--out", str(out)), f"{path}: {message}", out)


def test_seed_in_the_overrides_of_a_sweep_is_refused(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    from lkbench.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^--set: --set\.seed: set the run's seed"):
        load_sweep(str(path), ["cubic"], ["seed=4"])


def test_a_million_points_are_refused_at_once(cli, tmp_path, monkeypatch):
    """Counted, not expanded: no point is built (counted by its validation, not timed)."""
    import lkbench.study.sweep_spec as sweep_spec

    built = []
    validate_point = sweep_spec._validate_point
    monkeypatch.setattr(sweep_spec, "_validate_point",
                        lambda *args: built.append(1) or validate_point(*args))
    values = ", ".join(f"{0.001 * i:.3f}" for i in range(1000))
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.replace('"noise.yaw_deg" = [0.0, 0.5]',
                                  f'"noise.yaw_deg" = [{values}]\n'
                                  f'"noise.position_m" = [{values}]'))
    out = tmp_path / "out"
    result = cli("sweep", str(path), "--out", str(out))
    assert built == []
    assert_clean_failure(result, f"{path}: grid: 1000000 points x 2 runs each (controllers x "
                         f"seeds) make 2000000 runs; at most {MAX_RUNS:,} in one sweep", out)


def test_twenty_thousand_points_expand_in_linear_time(tmp_path):
    """Before: a list search per point (quadratic), 11 s for 20 000 points. The CPU time of
    20 000 points over that of 5 000, in this process: 4 if linear, 16 if quadratic (no
    clock bound: the machine may be loaded)."""
    def cpu_seconds(masses: int) -> float:
        values = ", ".join(f"{0.01 * i:.2f}" for i in range(200))
        path = tmp_path / f"sweep_{masses}.toml"
        path.write_text(SWEEP.replace("seeds = [0, 1]", "seeds = [0]").replace(
            '"noise.yaw_deg" = [0.0, 0.5]', f'"noise.yaw_deg" = [{values}]\n'
            '"perturbation.added_mass_kg" = ['
            + ", ".join(f"{i}.0" for i in range(masses)) + "]"))
        start = time.process_time()
        sweep = load_sweep(str(path), ["cubic"])
        elapsed = time.process_time() - start
        assert len(sweep.runs) == len({run.run_id for run in sweep.runs}) == 200 * masses
        return elapsed

    ratio = cpu_seconds(100) / cpu_seconds(25)
    assert ratio < 8.0, ratio


# --- bounded numbers --------------------------------------------------------------------

BOUNDS = [
    ("duration 1e9 s", "duration_s=1e9", "duration_s: Input should be less than or equal to 3600"),
    ("rate 10 MHz", "control.rate_hz=1e7",
     "control.rate_hz: Input should be less than or equal to 10000"),
    ("rate 1e-300 Hz", "control.rate_hz=1e-300",
     "control.rate_hz: Input should be greater than or equal to 1"),
    ("speed 1e-300", "speed_m_s=1e-300", "speed_m_s: Input should be greater than or equal to 1"),
    ("speed 1000", "speed_m_s=1000.0", "speed_m_s: Input should be less than or equal to 70"),
    ("preview 1e-300", "control.preview_distance_m=1e-300",
     "control.preview_distance_m: Input should be greater than or equal to 1"),
    ("preview 1 km", "control.preview_distance_m=1000.0",
     "control.preview_distance_m: Input should be less than or equal to 200"),
    ("steer 90 deg", "control.max_steer_deg=90.0",
     "control.max_steer_deg: Input should be less than or equal to 45"),
    ("steer rate 1e9", "control.max_steer_rate_deg_s=1e9",
     "control.max_steer_rate_deg_s: Input should be less than or equal to 1000"),
    ("position noise 1 km", "noise.position_m=1000.0",
     "noise.position_m: Input should be less than or equal to 10"),
    ("yaw noise 1000 deg", "noise.yaw_deg=1000.0",
     "noise.yaw_deg: Input should be less than or equal to 180"),
    ("lane offset 1e300", "max_lane_offset_m=1e300",
     "max_lane_offset_m: Input should be less than or equal to 100"),
    ("lane step 1e300", "lane_step.offset_m=1e300",
     "lane_step.offset_m: Input should be less than or equal to 100"),
    ("start far away", "road.start_x_m=1e300",
     "road.start_x_m: Input should be less than or equal to 10000"),
    ("heading 1e9 deg", "road.start_heading_deg=1e9",
     "road.start_heading_deg: Input should be less than or equal to 360"),
    ("segment 1e9 m", 'road.segments=[{type="line", length_m=1e9}]',
     "road.segments.0.line.length_m: Input should be less than or equal to 100000"),
    ("road 150 km", 'road.segments=[{type="line", length_m=80000.0}, '
     '{type="line", length_m=70000.0}]',
     "road: the segments are 150000 m long in all; at most 100000 m"),
    ("radius 1e-300", 'road.segments=[{type="arc", length_m=10.0, radius_m=1e-300}]',
     "road.segments.0.arc.radius_m: Input should be greater than or equal to 1"),
    ("curvature 1e300", 'road.segments=[{type="clothoid", length_m=10.0, '
     'curvature_start_1_m=0.0, curvature_end_1_m=1e300}]',
     "road.segments.0.clothoid.curvature_end_1_m: Input should be less than or equal to 1"),
    ("shift 1e300", 'road.segments=[{type="shift", length_m=10.0, offset_m=-1e300}]',
     "road.segments.0.shift.offset_m: Input should be greater than or equal to -100"),
    ("seed 2**63", f"seed={MAX_SEED}1", "seed:"),
]


@pytest.mark.parametrize(("override", "message"), [c[1:] for c in BOUNDS],
                         ids=[c[0] for c in BOUNDS])
def test_a_number_out_of_its_bound_is_one_line(cli, tmp_path, override, message):
    out = tmp_path / "out"
    # the lane change is a road shift: a lane-step bound needs a lane step to bound
    step = ("--set", "lane_step.time_s=1.0") if override.startswith("lane_step.") else ()
    result = cli("run", "lane_change", *RUN, *step, "--set", override, "--out", str(out))
    assert_clean_failure(result, f"lane_change.toml (with --set): {message}", out)


def test_more_than_a_million_control_periods_are_refused(cli, tmp_path):
    out = tmp_path / "out"
    result = cli("run", "lane_change", *RUN, "--set", "duration_s=1200.0", "--set",
                 "control.rate_hz=1000.0", "--out", str(out))
    assert_clean_failure(result, "lane_change.toml (with --set): duration_s * control.rate_hz "
                         "is 1.2e+06 control periods; at most 1,000,000", out)


@pytest.mark.parametrize(("key", "value"), [("lane_offset_m", "1e300"), ("approach_m", "1e9"),
                                            ("exit_m", "1e9")])
def test_double_lane_change_lengths_are_bounded(cli, tmp_path, key, value):
    path = tmp_path / "dlc.toml"
    path.write_text(re.sub(rf"^{key} = .*$", f"{key} = {value}", GOOD_DLC, count=1,
                           flags=re.MULTILINE))
    out = tmp_path / "out"
    assert_clean_failure(cli("run", str(path), *RUN, "--out", str(out)),
                         f"{path}: double_lane_change.{key}: Input should be less than", out)


@pytest.mark.parametrize("seed", ["-1", str(2**64)])
def test_a_seed_on_the_command_line_is_bounded(cli, tmp_path, seed):
    out = tmp_path / "out"
    result = cli("run", "lane_change", *RUN, "--seed", seed, "--out", str(out))
    assert_clean_failure(result, f"error: --seed: must be between 0 and {MAX_SEED} (got {seed})",
                         out)


def test_the_shipped_scenarios_are_within_the_bounds():
    for name in scenario_names():
        load_scenario(name)
    for path in (Path(__file__).resolve().parents[1] / "scenarios" / "sweeps").glob("*.toml"):
        load_sweep(str(path), ["cubic"])
