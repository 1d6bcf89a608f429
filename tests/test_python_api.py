"""The Python API at ``import lkbench``, the registry's notebook behaviour and the example."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import lkbench
from lkbench.errors import LkbenchError
from lkbench.registry import CONTROLLERS, RegistryWarning, register_controller
from lkbench.sim.guard import build_controller

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "python_api.py"


def test_run_returns_timeseries_metrics_config_and_a_figure(tmp_path):
    result = lkbench.run("lane_change", controller="cubic", plant="single_track",
                         overrides={"duration_s": 4.0}, seed=2, out=tmp_path)
    assert len(result.timeseries) == 400
    assert set(result.metrics) == {"delta_max_deg", "t_s_s", "y_e_max_m",
                                   "yaw_rate_max_deg_s", "a_y_max_m_s2", "a_y_over_mu_g_max",
                                   "friction_exceeded_fraction"}
    assert result.config["duration_s"] == 4.0 and result.config["seed"] == 2
    assert result.plot().axes  # a matplotlib Figure with its panels
    written = tmp_path / "lane_change" / "single_track" / "cubic" / "metrics.json"
    assert json.loads(written.read_text())["delta_max_deg"] == pytest.approx(
        result.metrics["delta_max_deg"])


def test_run_matches_the_cli(cli, tmp_path):
    from_cli = cli("run", "circle_300", "-c", "cubic", "--plant", "single_track", "--json",
                   "--set", "noise.yaw_deg=1.0", "--seed", "4", "--out", str(tmp_path))
    from_api = lkbench.run("circle_300", controller="cubic", plant="single_track",
                           overrides={"noise.yaw_deg": 1.0}, seed=4)
    assert json.loads(from_cli.out) == pytest.approx(from_api.metrics)


def test_bad_input_raises_one_line_errors():
    with pytest.raises(LkbenchError, match="unknown controller 'nope'"):
        lkbench.run("lane_change", controller="nope", plant="single_track")
    with pytest.raises(LkbenchError, match=r"noise\.yaw_deg"):
        lkbench.load_scenario("lane_change", {"noise.yaw_deg": "loud"})


def test_design_reports_a_verified_norm():
    report = lkbench.design("proposed_hinf")
    assert report["closed_loop_stable"]
    assert report["closed_loop_hinf_norm"] <= report["gamma"] * (1 + 1e-3)


class _Holder:
    def __init__(self, context):
        self.context = context

    def reset(self) -> None:
        pass

    def update(self, measurement, dt):
        return 0.0


def test_registering_a_name_again_warns_and_replaces():
    register_controller("test_notebook_cell")(_Holder)
    with pytest.warns(RegistryWarning, match="test_notebook_cell"):
        register_controller("test_notebook_cell")(lambda context: _Holder(context))
    assert CONTROLLERS["test_notebook_cell"] is not _Holder
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        factory = CONTROLLERS["test_notebook_cell"]
        register_controller("test_notebook_cell")(factory)  # the same factory: no warning


def test_a_controller_without_update_is_refused_before_any_run():
    class NoUpdate:
        def __init__(self, context):
            pass

        def reset(self) -> None:
            pass

    register_controller("test_no_update")(NoUpdate)
    scenario = lkbench.load_scenario("lane_change")
    from lkbench.study.design import scenario_context

    with pytest.raises(LkbenchError, match=r"'test_no_update' has no method update\(\)"):
        build_controller("test_no_update", scenario_context(scenario, "test_no_update"))


def test_a_plugin_class_without_update_is_refused_when_it_loads(cli, tmp_path, monkeypatch):
    (tmp_path / "half_plugin.py").write_text(
        "class Half:\n    def __init__(self, context):\n        pass\n"
        "    def reset(self):\n        pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))  # PYTHONPATH: lkbench does not look in the cwd
    result = cli("run", "lane_change", "--plant", "single_track", "-c", "half_plugin:Half",
                 "--out", str(tmp_path / "out"))
    assert result.code == 2
    assert result.err.strip().splitlines() == [
        "error: controller 'half_plugin:Half' has no method update() (a controller needs "
        "reset(), update())"]
    assert not (tmp_path / "out").exists()


def test_the_example_runs_from_an_empty_directory(tmp_path):
    done = subprocess.run([sys.executable, str(EXAMPLE), str(tmp_path / "out")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert [line.split()[0] for line in lines[:3]] == ["cubic", "lqr", "preview_p"]
    assert (tmp_path / "out" / "python_api_comparison.png").read_bytes()[:4] == b"\x89PNG"
