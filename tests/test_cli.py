"""The CLI end to end, and bad inputs: one line naming file and key, exit code 2, no output."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import tomli_w

from lkbench.validation import read_toml

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_run_writes_config_timeseries_metrics_and_figure(cli, tmp_path):
    result = cli("run", "lane_change", "--plant", "single_track", "--controller", "cubic",
                 "--out", str(tmp_path), "--json")
    assert result.code == 0, result.err
    metrics = json.loads(result.out)
    folder = tmp_path / "lane_change" / "single_track" / "cubic"
    assert json.loads((folder / "metrics.json").read_text()) == metrics
    assert set(metrics) == {"delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s",
                            "a_y_max_m_s2", "a_y_over_mu_g_max", "friction_exceeded_fraction"}
    config = read_toml(folder / "config.toml")
    assert config["plant"] == "single_track" and config["controller"] == "cubic"
    assert config["control"]["rate_hz"] == 100.0  # defaults are resolved
    series = pd.read_csv(folder / "timeseries.csv")
    assert len(series) == round(config["duration_s"] * config["control"]["rate_hz"])
    assert {"time_s", "x_m", "y_m", "yaw_rad", "steer_rad", "ay_m_s2",
            "meas_preview_offset_m"} <= set(series.columns)
    assert (folder / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the lane change settles in the new lane
    assert metrics["t_s_s"] is not None and metrics["t_s_s"] < 5.0
    assert abs(series["lane_offset_m"].iloc[-1]) < 0.07
    assert series["y_m"].iloc[-1] == pytest.approx(3.5, abs=0.07)


def test_resolved_config_reproduces_the_run(cli, tmp_path):
    first = cli("run", "circle_300", "-c", "cubic", "--plant", "single_track", "--json",
                "--set", "noise.yaw_deg=1.0", "--seed", "5", "--out", str(tmp_path / "a"))
    resolved = tmp_path / "a" / "circle_300" / "single_track" / "cubic" / "config.toml"
    second = cli("run", str(resolved), "--json", "--out", str(tmp_path / "b"))
    assert first.code == second.code == 0
    assert json.loads(first.out) == json.loads(second.out)


def test_resolved_config_keeps_a_relative_vehicle_file_reachable(cli, tmp_path):
    """A scenario naming its vehicle file relative to itself: the run directory's
    config.toml must still find it (absolute path), wherever that directory is."""
    vehicle_dir = SCENARIOS.parent / "vehicle_mjcf"
    scenario = tmp_path / "scenarios" / "short.toml"
    scenario.parent.mkdir()
    data = read_toml(SCENARIOS / "lane_change.toml") | {
        "name": "short", "duration_s": 2.0,
        "vehicle_file": str(Path("..") / "vehicle" / "vehicle.toml")}
    (tmp_path / "vehicle").mkdir()
    for name in ("vehicle.toml", "scene.xml", "sedan_215_55R17.tir", "sedan_chassis.toml",
                 "sedan_front_suspension.toml", "sedan_rear_suspension.toml",
                 "sedan_steering.toml"):
        (tmp_path / "vehicle" / name).write_text((vehicle_dir / name).read_text())
    scenario.write_text(tomli_w.dumps(data))
    first = cli("run", str(scenario), "-c", "cubic", "--plant", "single_track", "--json",
                "--out", str(tmp_path / "a"))
    resolved = tmp_path / "a" / "short" / "single_track" / "cubic" / "config.toml"
    assert Path(read_toml(resolved)["vehicle_file"]) == (tmp_path / "vehicle" / "vehicle.toml")
    second = cli("run", str(resolved), "--json", "--out", str(tmp_path / "b"))
    assert first.code == second.code == 0, second.err
    assert json.loads(first.out) == json.loads(second.out)


def test_set_overrides_and_seed_change_results(cli, tmp_path):
    base = cli("run", "circle_300", "-c", "cubic", "--plant", "single_track", "--json",
               "--set", "noise.position_m=0.02", "--out", str(tmp_path))
    other = cli("run", "circle_300", "-c", "cubic", "--plant", "single_track", "--json",
                "--set", "noise.position_m=0.02", "--seed", "9", "--out", str(tmp_path))
    assert json.loads(base.out) != json.loads(other.out)


@pytest.fixture
def diverging_controller():
    """A registered controller that steers the wrong way (removed after the test)."""
    from lkbench.registry import CONTROLLERS, register_controller
    from tests.plugins.crashing import Diverge

    register_controller("test_diverge")(Diverge)
    yield "test_diverge"
    CONTROLLERS.unregister("test_diverge")


def test_table_lists_every_registered_controller_by_default(cli, tmp_path, diverging_controller):
    from lkbench.registry import CONTROLLERS

    result = cli("run", "lane_change", "--plant", "single_track", "--out", str(tmp_path))
    # the default comparison completes although one controller diverges: the failure is a
    # column of the table and a line, exit 0; every built-in controller completes
    assert result.code == 0, result.err
    failed = [line for line in result.out.splitlines() if line.startswith("failed: ")]
    assert len(failed) == 1 and f"{diverging_controller} on single_track diverged" in failed[0]
    for name in CONTROLLERS:
        assert name in result.out
        written = (tmp_path / "lane_change" / "single_track" / name / "metrics.json").exists()
        reported = any(f" {name} on single_track diverged" in line for line in failed)
        assert written != reported, name


def test_list_names_scenarios_plants_controllers(cli):
    result = cli("list")
    assert result.code == 0
    assert "lane_change" in result.out and "single_track" in result.out and "cubic" in result.out


NUMERICAL_STACK = {"matplotlib", "pandas", "scipy", "numpy", "mujoco"}
"""What a command imports only when it simulates, tabulates or draws."""


def _cli_in_fresh_process(*args: str) -> tuple[str, set[str]]:
    """Stdout of ``lkbench ARGS`` run in a new interpreter, and the top-level packages it
    imported (by ``sys.modules``)."""
    script = (
        "import json, sys\n"
        f"sys.argv = ['lkbench', *{list(args)!r}]\n"
        "import lkbench.cli\n"
        "if len(sys.argv) > 1:\n"
        "    try:\n"
        "        lkbench.cli.main()\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code in (0, None), exc.code\n"
        "print(json.dumps(sorted({name.split('.')[0] for name in sys.modules})))\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True)
    *output, modules = proc.stdout.splitlines()
    return "\n".join(output), set(json.loads(modules))


def test_importing_the_cli_imports_no_numerical_stack():
    _, modules = _cli_in_fresh_process()
    assert "lkbench" in modules and "typer" in modules
    assert not modules & NUMERICAL_STACK, sorted(modules & NUMERICAL_STACK)


@pytest.mark.parametrize("args", [("--help",), ("list",), ("--version",)])
def test_help_list_and_version_import_no_numerical_stack(args):
    out, modules = _cli_in_fresh_process(*args)
    assert out.strip()  # the command did print its text
    assert not modules & NUMERICAL_STACK, sorted(modules & NUMERICAL_STACK)


def test_console_script_entry_point(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "lkbench", "run", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]
    assert "unknown scenario 'nope'" in proc.stderr


def test_several_controllers_also_write_a_comparison_figure(cli, tmp_path):
    result = cli("run", "lane_change", "--plant", "single_track", "-c", "cubic", "-c", "lqr",
                 "--set", "duration_s=3.0", "--out", str(tmp_path))
    assert result.code == 0, result.err
    folder = tmp_path / "lane_change" / "single_track"
    assert (folder / "comparison.png").read_bytes()[:4] == b"\x89PNG"
    assert {p.name for p in folder.iterdir()} == {"cubic", "lqr", "comparison.png"}


def test_a_figure_that_leaves_a_failed_run_out_says_so():
    from lkbench.registry import display_name
    from lkbench.scenario.config import load_scenario
    from lkbench.sim.loop import resolve_setup
    from lkbench.sim.runner import comparison_figure, run_one

    scenario = load_scenario("lane_change", ["duration_s=2.0"])
    result = run_one(scenario, resolve_setup(scenario, "cubic", "single_track", None))
    figure = comparison_figure([result], ["heading_hinf"])
    title = figure.get_suptitle()
    assert display_name("cubic") in title
    assert "not shown (run failed): Heading angle" in title
    legend = figure.axes[0].get_legend().get_texts()
    assert "Cubic curve" in [text.get_text() for text in legend]


def test_runs_on_two_plants_do_not_overwrite_each_other(cli, tmp_path):
    for plant in ("single_track", "multibody"):
        result = cli("run", "lane_change", "--plant", plant, "-c", "cubic",
                     "--set", "duration_s=1.5", "--out", str(tmp_path))
        assert result.code == 0, result.err
    for plant in ("single_track", "multibody"):
        config = read_toml(tmp_path / "lane_change" / plant / "cubic" / "config.toml")
        assert config["plant"] == plant


def test_version(cli):
    from lkbench import __version__

    result = cli("--version")
    assert result.code == 0 and result.out.strip() == f"lkbench {__version__}"
