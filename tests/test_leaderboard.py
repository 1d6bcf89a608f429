"""lkbench leaderboard: every registered controller on every scenario, failures kept."""

import pandas as pd

from lkbench.control.lqr import LqrOptions
from lkbench.registry import CONTROLLERS
from lkbench.scenario.config import load_scenario, scenario_names


def test_leaderboard_has_a_row_per_scenario_and_controller(cli, tmp_path):
    result = cli("leaderboard", "--plant", "single_track", "--workers", "1",
                 "--out", str(tmp_path))
    assert result.code == 0, result.err
    table = pd.read_csv(tmp_path / "leaderboard.csv", keep_default_na=False)
    assert len(table) == len(scenario_names()) * len(CONTROLLERS)
    assert set(table["controller"]) == set(CONTROLLERS)
    assert set(table["scenario"]) == set(scenario_names())
    failed = table[table["failure"] != ""]
    ok = table[table["failure"] == ""]
    # the paper's three controllers run on the paper's scenarios
    paper = failed["controller"].isin(["cubic", "heading_hinf", "proposed_hinf"])
    assert failed[paper & failed["scenario"].isin(["lane_change", "circle_300"])].empty
    assert all("diverged" in reason for reason in failed["failure"])
    assert (ok["delta_max_deg"].astype(float) > 0).all()
    markdown = (tmp_path / "leaderboard.md").read_text()
    assert markdown.count("\n") == len(table) + 2
    # the parameters each controller ran with: the paper's read at the scenario's L, the
    # baselines at their own preview
    lane_change = load_scenario("lane_change").spec
    cells = table[table["scenario"] == "lane_change"].set_index("controller")["parameters"]
    used = {name: set(cell.split("; ")) for name, cell in cells.items()}
    assert used["cubic"] == {f"preview_distance_m={lane_change.control.preview_distance_m:g}"}
    lqr_preview = lane_change.speed_m_s * LqrOptions().preview_time_s
    assert {f"preview_distance_m={lqr_preview:.4g}", "r_steer_1_rad2=200"} <= used["lqr"]
    assert "preview_distance_m=0" in used["stanley"]
    assert "| parameters |" in markdown.splitlines()[0]
