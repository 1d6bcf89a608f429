"""The leaderboard on several plants: ranks per plant and Kendall's tau-b between them."""

from __future__ import annotations

import math
from itertools import combinations

import pandas as pd
import pytest

from lkbench.registry import PLANTS
from lkbench.study import leaderboard
from lkbench.vehicle.single_track import make_single_track


def _rows(scenario: str, plant: str, **columns: list) -> pd.DataFrame:
    n = len(next(iter(columns.values())))
    base = {"scenario": [scenario] * n, "plant": [plant] * n, "failure": [""] * n,
            "gates_passed": [math.nan] * n, "min_clearance_m": [math.nan] * n,
            "controller": [f"c{i}" for i in range(n)]}
    return pd.DataFrame(base | columns)


def test_tau_of_hand_counted_rankings():
    # one swapped pair of 4: 5 concordant, 1 discordant -> (5 - 1) / 6
    assert leaderboard.kendall_tau(pd.Series([1, 2, 3, 4]), pd.Series([1, 2, 4, 3])) == \
        pytest.approx(4 / 6)
    # one tied pair in y: tau-b = (C - D) / sqrt((n0 - 0)(n0 - 1)) = 5 / sqrt(6 * 5)
    assert leaderboard.kendall_tau(pd.Series([1, 2, 3, 4]), pd.Series([1, 1, 3, 4])) == \
        pytest.approx(5 / math.sqrt(30))
    assert leaderboard.kendall_tau(pd.Series([1, 2, 3]), pd.Series([3, 2, 1])) == -1.0
    assert math.isnan(leaderboard.kendall_tau(pd.Series([1, 2]), pd.Series([1.5, 1.5])))


def test_places_share_ties_and_put_failures_last():
    places = leaderboard.places(pd.Series([0.3, 0.1, math.nan, 0.1, math.nan]))
    assert list(places) == [3.0, 1.5, 4.5, 1.5, 4.5]


def test_gated_courses_rank_gates_before_clearance():
    table = _rows("gated", "p", y_e_max_m=[0.1, 0.2, 0.3, 0.4],
                  gates_passed=[1.0, 3.0, 3.0, 2.0], min_clearance_m=[0.5, -0.1, 0.2, 0.9])
    table.loc[0, "failure"] = "diverged"
    assert list(leaderboard.rank(table)["rank"]) == [4.0, 2.0, 1.0, 3.0]


def test_agreement_of_two_plants_by_hand():
    a = _rows("s1", "a", y_e_max_m=[0.1, 0.2, 0.3, 0.4])  # ranks 1 2 3 4
    b = _rows("s1", "b", y_e_max_m=[0.1, 0.2, 0.4, 0.3])  # ranks 1 2 4 3
    a2 = _rows("s2", "a", y_e_max_m=[0.4, 0.3, 0.2, 0.1])  # ranks 4 3 2 1
    b2 = _rows("s2", "b", y_e_max_m=[0.4, 0.3, 0.2, 0.1])
    table = leaderboard.rank(pd.concat([a, b, a2, b2], ignore_index=True))
    agreement = leaderboard.rank_agreement(table, ["a", "b"]).set_index("scenario")
    assert agreement.loc["s1", "kendall_tau"] == pytest.approx(4 / 6)
    assert agreement.loc["s2", "kendall_tau"] == pytest.approx(1.0)
    # mean ranks: a 2.5 2.5 2.5 2.5 (all tied) -> tau undefined
    assert math.isnan(agreement.loc["mean rank", "kendall_tau"])
    assert set(agreement["controllers"]) == {4}


def test_several_plants_write_ranks_and_agreement(tmp_path, monkeypatch):
    """A fast configuration: lane_change, three controllers, the single-track plant and a
    copy of it with 30 % less cornering stiffness (registered in this process)."""
    def soft(context):
        from dataclasses import replace

        return make_single_track(replace(context, perturbation=replace(
            context.perturbation, cornering_stiffness_scale=0.7)))

    monkeypatch.setitem(PLANTS._loaded, "soft_tires", soft)
    plants = ["single_track", "soft_tires"]
    controllers = ["cubic", "pure_pursuit", "stanley"]
    table, agreement = leaderboard.leaderboard_plants(
        controllers, plants, tmp_path / "cache", workers=1, scenarios=["lane_change"])
    assert len(table) == len(plants) * len(controllers)
    for plant, group in table.groupby("plant"):
        assert sorted(group["rank"]) == [1.0, 2.0, 3.0], plant
        best = group.sort_values("y_e_max_m")["controller"].iloc[0]
        assert group.set_index("controller").loc[best, "rank"] == 1.0
    ranks = table.pivot(index="controller", columns="plant", values="rank")
    pairs = list(combinations(controllers, 2))
    concordant = sum((ranks.loc[i, plants[0]] - ranks.loc[j, plants[0]])
                     * (ranks.loc[i, plants[1]] - ranks.loc[j, plants[1]]) > 0 for i, j in pairs)
    tau = (2 * concordant - len(pairs)) / len(pairs)  # no ties among 3 distinct errors
    assert list(agreement["scenario"]) == ["lane_change", "mean rank"]
    assert agreement["kendall_tau"].tolist() == pytest.approx([tau, tau])

    paths = leaderboard.write(table, tmp_path / "out", agreement)
    assert [p.name for p in paths] == ["leaderboard.csv", "ranks.csv", "rank_agreement.csv",
                                       "leaderboard.md"]
    written = pd.read_csv(tmp_path / "out" / "rank_agreement.csv")
    assert written["kendall_tau"].tolist() == pytest.approx([tau, tau])
    rank_csv = pd.read_csv(tmp_path / "out" / "ranks.csv")
    assert list(rank_csv.columns) == ["scenario", "controller", *plants]
    assert len(rank_csv) == 2 * len(controllers)  # lane_change + the mean rank
    text = (tmp_path / "out" / "leaderboard.md").read_text()
    assert "## Ranks per plant" in text and "## Rank agreement (Kendall's tau-b)" in text
