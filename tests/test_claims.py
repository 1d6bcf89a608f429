"""The claim checker: synthetic tables with known verdicts, and the paper's own tables."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from lkbench.study.claims import (
    CLAIM_NOTES,
    CLAIMS,
    FLOORS,
    RULES,
    Outcome,
    Tables,
    evaluate_claims,
)
from lkbench.study.report import claims_section, paper_tables, write_results_doc

RESULTS_TABLES = Path(__file__).resolve().parents[1] / "results" / "tables"
R, NR, NE = Outcome.REPRODUCED, Outcome.NOT_REPRODUCED, Outcome.NOT_EVALUABLE


def judged(tables: Tables) -> dict:
    return {result.key: result for result in evaluate_claims(tables)}


def edited(tables: Tables, name: str, metric: str, value: float, **where: str) -> Tables:
    """A copy of ``tables`` with ``metric`` set to ``value`` in the rows matching ``where``."""
    copy = {key: frame.copy() for key, frame in tables.items()}
    frame = copy[name]
    mask = pd.Series(True, index=frame.index)
    for column, wanted in where.items():
        mask &= frame[column] == wanted
    assert mask.any(), where
    frame[metric] = frame[metric].astype(float)
    frame.loc[mask, metric] = value
    return copy


def series(tables: Tables, name: str, group: str, kind: str, controller: str, metric: str,
           values: list[float]) -> Tables:
    """Set one controller's ``metric`` over the levels of one perturbation, in table order."""
    frame = tables[name]
    levels = frame[(frame[group] == kind) & (frame["controller"] == controller)]["level"]
    assert len(levels) == len(values)
    for level, value in zip(levels, values, strict=True):
        tables = edited(tables, name, metric, value, **{group: kind, "level": level,
                                                         "controller": controller})
    return tables


@pytest.fixture(scope="module")
def paper() -> Tables:
    return paper_tables()


# The paper's own numbers -------------------------------------------------------------

# Findings, not failures: three sentences of the paper's text that its own tables do not
# support. Everything else the paper's numbers support, and the checker must say so.
PAPER_FINDINGS = {
    # Sec. 4.3 "the lateral offsets by the robust controllers are decreased" with mass:
    # the heading controller's offset rises again from +400 kg (0.0366 m) to +500 kg
    # (0.0458 m), 9.2 mm, six times the floor.
    "mass_robust_offsets_shrink": ("heading_hinf", "rises from +400 kg to +500 kg"),
    # Sec. 4.3 "With increasing stiffness ... lateral offsets are increased": the cubic
    # curve's offset falls, 0.7664 m at -20 % to 0.4656 m at +20 %.
    "stiffness_offsets_grow": ("cubic", "falls from -20 % to +20 %"),
    # Sec. 5 "the lateral offset by the proposed algorithm is smaller than that in other
    # look-ahead controllers despite ... the perturbation in mass and cornering stiffness":
    # the heading controller's is smaller at +400 kg (0.0366 < 0.0496 m) and at -20 %
    # stiffness (0.0357 < 0.0478 m).
    "smallest_offset_everywhere": ("vs heading_hinf", "mass +400 kg"),
}


def test_paper_tables_score_every_claim_their_numbers_support(paper):
    results = judged(paper)
    assert set(results) == {claim.key for claim in CLAIMS}
    for key, result in results.items():
        expected = NR if key in PAPER_FINDINGS else R
        assert result.outcome is expected, (key, result.reason)


@pytest.mark.parametrize("key", sorted(PAPER_FINDINGS))
def test_paper_findings_name_the_contradicting_numbers(paper, key):
    who, where = PAPER_FINDINGS[key]
    result = judged(paper)[key]
    failing = [p for p in result.parts if p.outcome is NR]
    assert len(failing) == 1
    assert failing[0].reason.startswith(who) and where in failing[0].reason
    # the other parts of the claim stand on the paper's numbers
    assert all(p.outcome is R for p in result.parts if p is not failing[0])


def test_paper_finding_on_stiffness_cubic_is_in_the_numbers(paper):
    """Independent of the checker: the paper's cubic offset falls with stiffness."""
    t3 = paper["table3"]
    cubic = t3[(t3["perturbation"] == "cornering_stiffness") & (t3["controller"] == "cubic")]
    assert cubic["y_e_mean_m"].is_monotonic_decreasing
    heading = t3[(t3["perturbation"] == "mass") & (t3["controller"] == "heading_hinf")]
    assert heading["y_e_mean_m"].iloc[-1] - heading["y_e_mean_m"].iloc[-2] > 0.009


def test_paper_y_e_means_are_all_positive(paper):
    """Why y_e mean is compared by magnitude: the paper's offsets carry no sign."""
    for name in ("table3", "table4"):
        assert (paper[name]["y_e_mean_m"] > 0).all()


# Noise floors ---------------------------------------------------------------------------

def test_measured_noise_level_trend_is_not_evaluable_not_a_trend(paper):
    """The cubic δ STD of the noise-free runs, 3.3e-6° → 1.46e-6° over stiffness, once
    passed as "steers less": it is below the 0.001° floor everywhere."""
    tables = series(paper, "table3", "perturbation", "cornering_stiffness", "cubic",
                    "delta_std_deg", [3.31e-6, 1.91e-6, 1.73e-6, 1.51e-6, 1.46e-6])
    result = judged(tables)["stiffness_steering_decreases"]
    assert result.outcome is NE
    cubic = next(p for p in result.parts if p.reason.startswith("cubic"))
    assert cubic.outcome is NE and "below the noise floor" in cubic.reason
    assert "3.31e-06" in cubic.reason and "1.46e-06" in cubic.reason


def test_comparison_of_two_noise_cells_is_not_evaluable_not_a_tie(paper):
    """Noise-free circle runs: |y_e mean| of 0.3 mm against 0.8 mm, both under the 1 mm
    floor, once came out "tied" (not reproduced); the run has no offset to compare."""
    tables = edited(paper, "table2", "y_e_mean_m", 3e-4, controller="proposed_hinf")
    tables = edited(tables, "table2", "y_e_mean_m", -8e-4, controller="heading_hinf")
    result = judged(tables)["circle_smallest_offset"]
    assert result.outcome is NE
    heading = next(p for p in result.parts if "heading_hinf" in p.reason)
    assert heading.outcome is NE and "both below the noise floor 0.001 m" in heading.reason
    assert "proposed_hinf 0.0003, heading_hinf 0.0008 m" in heading.reason
    cubic = next(p for p in result.parts if "cubic" in p.reason)
    assert cubic.outcome is R  # 0.3 mm against the cubic 0.5859 m is still a comparison


def test_noise_cells_in_one_row_do_not_sink_the_other_rows(paper):
    tables = edited(paper, "table4", "y_e_mean_m", 2e-4, noise="yaw", level="±1 deg",
                    controller="proposed_hinf")
    tables = edited(tables, "table4", "y_e_mean_m", 5e-4, noise="yaw", level="±1 deg",
                    controller="heading_hinf")
    result = judged(tables)["smallest_offset_everywhere"]
    heading = next(p for p in result.parts if "vs heading_hinf" in p.reason)
    assert heading.outcome is NR  # the paper's own +400 kg and -20 % rows still fail
    assert "smaller in 14 of 17 rows, no value in 1" in heading.reason


def test_one_cell_above_the_floor_makes_the_comparison(paper):
    """0.9e-3 against 1.1e-3 deg: one cell is above the floor, so the pair is a tie."""
    tables = edited(paper, "table1", "delta_max_deg", 9e-4, controller="proposed_hinf")
    tables = edited(tables, "table1", "delta_max_deg", 1.1e-3, controller="heading_hinf")
    result = judged(tables)["lane_change_steers_most"]
    assert result.outcome is NR and "tied, proposed_hinf 0.0009 ≈ heading_hinf 0.0011" in (
        result.reason)


def test_near_zero_mean_is_judged_against_the_absolute_floor(paper):
    """The rules' example: a 0.1 mm rise of a 3.4 mm |y_e mean| (3 %) is a tie, so an
    otherwise falling offset still shrinks; a relative-only 2 % test would refute it."""
    assert "a 0.1 mm move of a 3.4 mm y_e mean is a tie" in " ".join(RULES.split())
    tables = series(paper, "table3", "perturbation", "mass", "proposed_hinf", "y_e_mean_m",
                    [-0.0034, -0.0035, -0.0030, -0.0022, -0.0016, -0.0011])
    result = judged(tables)["mass_robust_offsets_shrink"]
    proposed = next(p for p in result.parts if p.reason.startswith("proposed_hinf"))
    assert proposed.outcome is R, proposed.reason
    tables = series(paper, "table3", "perturbation", "mass", "proposed_hinf", "y_e_mean_m",
                    [-0.0034, -0.0046, -0.0030, -0.0022, -0.0016, -0.0011])
    proposed = next(p for p in judged(tables)["mass_robust_offsets_shrink"].parts
                    if p.reason.startswith("proposed_hinf"))
    assert proposed.outcome is NR and "rises from nominal to +100 kg" in proposed.reason


def test_change_within_the_floor_is_no_trend(paper):
    tables = series(paper, "table3", "perturbation", "mass", "cubic", "delta_std_deg",
                    [0.0150, 0.0151, 0.0151, 0.0152, 0.0152, 0.0153])
    result = judged(tables)["mass_cubic_steers_more"]
    assert result.outcome is NR
    assert "no trend" in result.reason and "0.015 → 0.0151" in result.reason


def test_a_step_against_the_trend_beyond_the_floor_refutes_it(paper):
    tables = series(paper, "table3", "perturbation", "mass", "cubic", "y_e_mean_m",
                    [0.58, 0.62, 0.60, 0.70, 0.75, 0.80])
    result = judged(tables)["mass_cubic_offset_grows"]
    assert result.outcome is NR and "falls from +100 kg to +200 kg" in result.reason


def test_seed_scatter_widens_the_floor(paper):
    """Means over three seeds: a rise inside twice the standard error is no trend."""
    t4 = paper["table4"].assign(delta_std_deg_sd=0.0, y_e_mean_m_sd=0.0, seeds=1)
    rows = (t4["noise"] == "yaw") & (t4["level"] != "nominal") & (t4["controller"] == "cubic")
    t4.loc[rows, "delta_std_deg"] = [0.030, 0.040]
    quiet = {**paper, "table4": t4}
    assert judged(quiet)["yaw_noise_raises_steering"].outcome is R
    t4 = t4.copy()
    t4.loc[rows, ["delta_std_deg_sd", "seeds"]] = [0.03, 3]
    noisy = {**paper, "table4": t4}
    result = judged(noisy)["yaw_noise_raises_steering"]
    assert result.outcome is NR and "cubic" in result.reason and "no trend" in result.reason


# Failed controllers -----------------------------------------------------------------------

def failed(tables: Tables, controller: str) -> Tables:
    """The controller's rows empty in every table, as a diverged run leaves them."""
    copy = {}
    for name, frame in tables.items():
        frame = frame.copy()
        metrics = [c for c in frame.columns if c in FLOORS]
        frame[metrics] = frame[metrics].astype(float)
        frame.loc[frame["controller"] == controller, metrics] = math.nan
        copy[name] = frame
    return copy


def test_failed_rival_is_neither_a_win_nor_a_loss(paper):
    results = judged(failed(paper, "heading_hinf"))
    for key in ("lane_change_settles_fastest", "lane_change_steers_most",
                "circle_smallest_offset"):
        result = results[key]
        assert result.outcome is NE, key
        outcomes = {p.outcome for p in result.parts}
        assert outcomes == {R, NE}, key  # the cubic comparison still made and holding
        assert "no value for heading_hinf" in result.reason


def test_failed_rival_does_not_rescue_a_lost_comparison(paper):
    tables = edited(failed(paper, "heading_hinf"), "table1", "t_s_s", 3.0,
                    controller="proposed_hinf")
    assert judged(tables)["lane_change_settles_fastest"].outcome is NR


def test_failed_controller_only_sinks_its_own_parts(paper):
    results = judged(failed(paper, "heading_hinf"))
    for key in ("mass_cubic_steers_more", "mass_cubic_offset_grows"):
        assert results[key].outcome is R, key  # claims without the heading controller
    mass = results["mass_robust_offsets_shrink"]
    by_who = {p.reason.split()[0]: p.outcome for p in mass.parts}
    assert by_who == {"heading_hinf": NE, "proposed_hinf": R}
    assert mass.outcome is NE
    # on the paper's numbers the cubic part of this claim fails; that stays visible
    assert results["stiffness_offsets_grow"].outcome is NR


def test_failed_proposed_controller_loses_nothing_and_wins_nothing(paper):
    results = judged(failed(paper, "proposed_hinf"))
    for key in ("lane_change_settles_fastest", "lane_change_steers_most",
                "circle_smallest_offset", "smallest_offset_everywhere"):
        assert results[key].outcome is NE, key


def test_inf_and_none_are_no_value(paper):
    for value in (math.inf, None):
        tables = {k: v.copy() for k, v in paper.items()}
        t1 = tables["table1"].astype({"t_s_s": object})
        t1.loc[t1["controller"] == "cubic", "t_s_s"] = value
        tables["table1"] = t1
        result = judged(tables)["lane_change_settles_fastest"]
        assert result.outcome is NE and "no value for cubic" in result.reason


def test_one_nan_cell_only_its_trend_is_not_evaluable(paper):
    tables = edited(paper, "table3", "y_e_mean_m", math.nan, perturbation="mass",
                    level="+300 kg", controller="cubic")
    results = judged(tables)
    grows = results["mass_cubic_offset_grows"]
    assert grows.outcome is NE and "+300 kg" in grows.reason
    assert results["mass_cubic_steers_more"].outcome is R
    assert results["stiffness_offsets_grow"].outcome is NR  # the paper's own finding stays
    everywhere = results["smallest_offset_everywhere"]
    assert "no value in 1" in everywhere.reason  # one row of 17 against the cubic


def test_nan_cell_does_not_hide_a_contradiction(paper):
    tables = series(paper, "table3", "perturbation", "mass", "cubic", "y_e_mean_m",
                    [0.58, 0.62, math.nan, 0.55, 0.75, 0.80])
    result = judged(tables)["mass_cubic_offset_grows"]
    assert result.outcome is NR and "falls" in result.reason


# Ties and signs ---------------------------------------------------------------------------

def test_tie_is_not_a_win_even_for_the_first_listed(paper):
    t1 = paper["table1"].copy()
    first = t1["controller"] == "proposed_hinf"
    t1 = pd.concat([t1[first], t1[~first]])
    t1.loc[:, "t_s_s"] = 2.5
    result = judged({**paper, "table1": t1})["lane_change_settles_fastest"]
    assert result.outcome is NR and "tied" in result.reason


def test_tie_within_the_floor(paper):
    """2.60 s against 2.61 s: one control period apart, inside 0.02 s + 1 %."""
    tables = edited(paper, "table1", "t_s_s", 2.61, controller="proposed_hinf")
    tables = edited(tables, "table1", "t_s_s", 2.60, controller="cubic")
    result = judged(tables)["lane_change_settles_fastest"]
    assert result.outcome is NR
    assert "tied, proposed_hinf 2.61 ≈ cubic 2.6 s" in result.reason


def test_controller_inside_the_curve_is_not_hidden_by_its_sign(paper):
    tables = edited(paper, "table2", "y_e_mean_m", -0.30, controller="proposed_hinf")
    result = judged(tables)["circle_smallest_offset"]
    assert result.outcome is NR and "proposed_hinf 0.3 > heading_hinf 0.2332" in result.reason
    tables = edited(paper, "table3", "y_e_mean_m", -0.30, controller="proposed_hinf",
                    perturbation="mass", level="+200 kg")
    result = judged(tables)["smallest_offset_everywhere"]
    assert result.outcome is NR and "mass +200 kg" in result.reason


def test_offset_trend_is_judged_by_magnitude(paper):
    """An offset moving inward past the lane centre (−0.05 → +0.05 m outward-positive)
    rises in sign but does not shrink in magnitude."""
    tables = series(paper, "table3", "perturbation", "mass", "proposed_hinf", "y_e_mean_m",
                    [-0.10, -0.08, -0.06, -0.04, -0.02, 0.0])
    result = judged(tables)["mass_robust_offsets_shrink"]
    assert any(p.outcome is R and p.reason.startswith("proposed_hinf") for p in result.parts)
    tables = series(paper, "table3", "perturbation", "mass", "proposed_hinf", "y_e_mean_m",
                    [-0.05, -0.03, -0.01, 0.01, 0.03, 0.05])
    result = judged(tables)["mass_robust_offsets_shrink"]
    proposed = next(p for p in result.parts if p.reason.startswith("proposed_hinf"))
    assert proposed.outcome is NR


def test_noise_shift_beyond_tolerance(paper):
    tables = edited(paper, "table4", "y_e_mean_m", 0.1027 - 0.02, noise="yaw",
                    level="±2 deg", controller="proposed_hinf")
    result = judged(tables)["noise_leaves_offset"]
    assert result.outcome is NR and "proposed_hinf shift 0.02 m at yaw ±2 deg beyond" in (
        result.reason)


def test_noise_shift_within_twice_its_standard_error_is_robust(paper):
    """A 2 cm shift of a mean over three seeds whose SD is 3 cm (SE 1.7 cm): within
    0.01 m + 2 SE, so not a shift; with one seed it is."""
    tables = edited(paper, "table4", "y_e_mean_m", 0.1027 - 0.02, noise="yaw",
                    level="±2 deg", controller="proposed_hinf")
    t4 = tables["table4"].assign(y_e_mean_m_sd=0.0, seeds=1)
    row = (t4["noise"] == "yaw") & (t4["level"] == "±2 deg") & (
        t4["controller"] == "proposed_hinf")
    t4.loc[row, ["y_e_mean_m_sd", "seeds"]] = [0.03, 3]
    result = judged({**tables, "table4": t4})["noise_leaves_offset"]
    assert result.outcome is R, result.reason
    assert "proposed_hinf shift 0.02" not in result.reason  # not its closest level


# Shape and rendering ------------------------------------------------------------------------

def test_missing_table_is_not_evaluable_with_its_name(paper):
    tables = {k: v for k, v in paper.items() if k != "table2"}
    result = judged(tables)["circle_smallest_offset"]
    assert result.outcome is NE and "no table2" in result.reason
    assert judged(tables)["lane_change_settles_fastest"].outcome is R


def test_only_the_papers_controllers_compete(paper):
    plugin = pd.DataFrame([{"controller": "plugin", "t_s_s": 0.1}])
    tables = {**paper, "table1": pd.concat([paper["table1"], plugin], ignore_index=True)}
    assert judged(tables)["lane_change_settles_fastest"].outcome is R
    without = paper["table1"][paper["table1"]["controller"] != "cubic"]
    result = judged({**paper, "table1": without})["lane_change_settles_fastest"]
    assert result.outcome is NE and "no value for cubic (no row)" in result.reason


def test_checker_reads_the_projects_table_files():
    """The shape lkbench.study.tables writes (status, _sd, seeds columns) is understood."""
    tables = {n: pd.read_csv(RESULTS_TABLES / f"{n}.csv")
              for n in ("table1", "table2", "table3", "table4")}
    for result in evaluate_claims(tables):
        assert "cannot be evaluated" not in result.reason, result


def test_notes_belong_to_claims():
    keys = [claim.key for claim in CLAIMS]
    assert len(keys) == len(set(keys))
    assert set(CLAIM_NOTES) <= set(keys)


def test_claims_section_gives_the_three_counts(paper):
    text = claims_section(failed(paper, "heading_hinf"), {}, paper)
    results = evaluate_claims(failed(paper, "heading_hinf"))
    counts = {o: sum(r.outcome is o for r in results) for o in Outcome}
    assert (f"Score: {len(results)} claims: {counts[R]} reproduced, {counts[NR]} not "
            f"reproduced, {counts[NE]} not evaluable.") in text
    assert f"paper's own Tables 1, 3, 4 (Table 2 from their nominal rows): {len(CLAIMS)} " \
           f"claims: {len(CLAIMS) - 3} reproduced, 3 not reproduced, 0 not evaluable." in text
    assert text.count("on the paper's own numbers: not reproduced") == len(PAPER_FINDINGS)
    for metric in FLOORS:
        assert f"| `{metric}` |" in text


def test_results_doc_renders_the_claims_of_the_project_tables(tmp_path):
    tables = {n: pd.read_csv(RESULTS_TABLES / f"{n}.csv")
              for n in ("table1", "table2", "table3", "table4")}
    path = tmp_path / "results.md"
    write_results_doc(tables, path, "header", CLAIM_NOTES)
    text = path.read_text(encoding="utf-8")
    results = evaluate_claims(tables)
    for result in results:
        assert f"- **{result.outcome.value}**: {result.text} — {result.reason}" in text
    assert f"**Score: {len(results)} claims: " in text
