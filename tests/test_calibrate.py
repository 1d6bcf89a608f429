"""``lkbench calibrate``: the fit recovers settings the model itself generated, the circle
matches an independent steady-state solution, the yaw-noise δ STD an independent closed
form, the evidence rule its own definition, the data are found in an installed layout, and
the command writes an honest table."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq
from scipy.stats import chi2

from lkbench.scenario.config import SCENARIO_DIR
from lkbench.scenario.road import RoadPoint
from lkbench.sim.metrics import (
    MetricSettings,
    RoadShift,
    compute_metrics,
    reach_time,
    settling_time,
)
from lkbench.study.calibrate import (
    CIRCLE_METRIC,
    NUMERICAL_FLOOR_DEG,
    SIGNIFICANCE,
    TOLERANCE,
    TRACKING_METRICS,
    Evidence,
    GroupFit,
    HypothesisFit,
    LaneChangeCase,
    PaperNumber,
    Score,
    SearchSpace,
    evaluator_for,
    fit_group,
    fit_lane_change,
    lane_change_base,
    lane_change_data,
    paper_numbers,
    target_numbers,
    verdict,
)
from lkbench.study.report import (
    calibration_section,
    hypotheses_lines,
    read_calibration,
    readings_lines,
)
from lkbench.validation import read_toml, tomllib
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, load_vehicle_params

REPO = Path(__file__).resolve().parents[1]
RADIUS_M = 300.0
SPEED = 22.0


@pytest.fixture(scope="module")
def evaluator():
    return evaluator_for("single_track")


# --- the metric readings the calibration chooses between (docs/metrics.md) -------------

def test_reach_is_the_first_entry_into_the_band_and_settle_the_last_exit():
    t = np.arange(0, 10, 0.001)
    decay = -3.5 * np.exp(-t / 0.5)
    assert reach_time(t, decay, 0.0, 0.07) == pytest.approx(0.5 * math.log(50), abs=2e-3)
    ringing = -3.5 * np.exp(-t / 2.0) * np.cos(3.0 * t)  # crosses the band many times
    first = t[np.nonzero(np.abs(ringing) <= 0.07)[0][0]]
    assert reach_time(t, ringing, 0.0, 0.07) == first
    assert first < 1.0 < settling_time(t, ringing, 0.0, 0.07)
    assert math.isnan(reach_time(t, np.ones_like(t), 0.0, 0.07))


def _shift_frame(overshoot: float) -> pd.DataFrame:
    """A CG at 22 m/s on the centre line up to x = 50 m, then pulled 3.5 m left towards
    a lane shift over x = 50..80 m: it lags the road by up to 1.2 m, passes the new lane
    by ``overshoot`` [m] and comes back to it."""
    t = np.arange(0, 10, 0.01)
    x = 22.0 * t
    xi = np.clip((x - 50.0) / 30.0, 0.0, 1.0)
    road = 1.75 * (1.0 - np.cos(np.pi * xi))
    lag = np.clip((x - 50.0) / 60.0, 0.0, None)
    y = 3.5 * (1.0 - np.exp(-3.0 * lag)) + overshoot * np.sin(np.pi * np.clip(lag - 0.5, 0, 1))
    return pd.DataFrame({
        "time_s": t, "x_m": x, "y_m": y, "lane_offset_m": y - road, "lane_station_m": x,
        "lane_curvature_1_m": np.where((x > 50.0) & (x < 80.0), 0.01, 0.0),
        "steer_applied_rad": np.zeros_like(t), "yaw_rate_rad_s": np.zeros_like(t),
        "ay_m_s2": np.zeros_like(t)})


@pytest.mark.parametrize("overshoot", [0.0, 0.3])
def test_road_shift_readings_are_measured_from_the_new_lane(overshoot):
    frame = _shift_frame(overshoot)
    shift = RoadShift(50.0, 3.5, RoadPoint(80.0, 80.0, 3.5, 0.0, 0.0))
    after = frame["time_s"] >= frame["time_s"][frame["x_m"] >= 50.0].iloc[0]
    new_lane = frame["y_m"] - 3.5
    got = {(y, t): compute_metrics(frame, MetricSettings(road_shift=shift, y_e_max=y, t_s=t))
           for y in ("overshoot", "tracking_error") for t in ("settle", "reach")}
    event = frame["time_s"][after].iloc[0]
    assert got["overshoot", "settle"]["y_e_max_m"] == pytest.approx(
        max(0.0, new_lane[after].max()), abs=1e-12)
    assert got["tracking_error", "reach"]["y_e_max_m"] == pytest.approx(
        frame["lane_offset_m"][after].abs().max())
    inside = frame["time_s"][after & (new_lane.abs() <= 0.07)]
    assert got["overshoot", "reach"]["t_s_s"] == pytest.approx(inside.iloc[0] - event)
    outside = frame["time_s"][after & (new_lane.abs() > 0.07)]
    assert got["overshoot", "settle"]["t_s_s"] == pytest.approx(outside.iloc[-1] + 0.01 - event)
    if overshoot:
        assert got["overshoot", "reach"]["t_s_s"] < got["overshoot", "settle"]["t_s_s"]
    # the default reading on a lane change is the overshoot
    assert compute_metrics(frame, MetricSettings(road_shift=shift)) == got["overshoot", "settle"]


@pytest.mark.parametrize(("scenario", "key", "value"), [
    ("circle_300", "metrics.t_s", "reach"),
    ("circle_300", "metrics.y_e_max", "overshoot"),
])
def test_lane_change_readings_need_a_lane_change(cli, tmp_path, scenario, key, value):
    result = cli("run", scenario, "-c", "cubic", "--plant", "single_track",
                 "--set", f"{key}={value}", "--out", str(tmp_path))
    assert result.code == 2
    line = result.err.strip()
    assert "\n" not in line and "Traceback" not in line
    assert line.startswith(f"error: {SCENARIO_DIR / scenario}.toml (with --set): {key}: ")
    assert "needs a lane change" in line


def test_recovers_preview_and_shift_length_of_a_synthetic_lane_shift(evaluator):
    readings = ("tracking_error", "reach")
    truth = LaneChangeCase("shift", 44.3, 35.6)  # off the grid and off its half-steps
    target = evaluator.lane_change(truth)[readings]
    space = SearchSpace(preview_m=(42.0, 46.0), shift_m=(34.0, 38.0), preview_step_m=2.0,
                        shift_step_m=2.0, refine_evals=40)
    fit = fit_lane_change(evaluator, Evidence(target_numbers(target)), space, "shift", readings)
    assert fit.case.preview_m == pytest.approx(44.3, abs=0.11)  # one lattice step
    assert fit.case.shift_m == pytest.approx(35.6, abs=0.11)
    assert fit.objective < 5e-3  # chi^2 at 15 % tolerance: relative residuals of ~0.2 %


def test_recovers_preview_and_readings_of_a_synthetic_step(evaluator):
    truth, readings = LaneChangeCase("step", 32.0), ("overshoot", "settle")
    target = evaluator.lane_change(truth)[readings]
    space = SearchSpace(preview_m=(20.0, 60.0), preview_step_m=10.0, refine_evals=20)
    fits = {pair: fit_lane_change(evaluator, Evidence(target_numbers(target)), space, "step",
                                  pair)
            for pair in (readings, ("tracking_error", "reach"))}
    best = min(fits.values(), key=lambda f: f.objective)
    assert best.readings == readings
    assert best.case.preview_m == pytest.approx(32.0, abs=0.11)
    assert fits[("tracking_error", "reach")].objective > 1.0  # y_e max = 3.5 m, not 0.3 m


def _steady_offset_exact(preview_m: float) -> float:
    """Steady circle offset [m] of the CG (outward > 0) under the cubic law, solved from
    geometry alone: the linear single-track steady state on the CG's circle must steer
    as much as Eq. (18) asks for, with the sensors' exact definitions of Y_e and psi_e
    (docs/model.md) on a circle of RADIUS_M. Independent of the road, sensor and
    simulation code."""
    p = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    wb, u, length = p.wheelbase, SPEED, preview_m
    slip = p.b - p.a * p.mass * u * u / (2.0 * p.cornering_stiffness_rear * wb)  # v/gamma

    def mismatch(offset: float) -> float:
        radius = RADIUS_M + offset
        yaw_rate = u / radius
        for _ in range(30):  # the CG moves on its circle at sqrt(u^2 + v^2)
            yaw_rate = math.hypot(u, slip * yaw_rate) / radius
        beta = math.atan2(slip * yaw_rate, u)
        needed = yaw_rate * (wb + p.understeer_gradient * u * u) / u
        cx, cy = -radius * math.sin(beta), radius * math.cos(beta)  # centre, vehicle axes
        dx, dy = length - cx, -cy
        psi_e = math.atan2(dy, dx) + math.pi / 2.0
        y_e = (math.hypot(dx, dy) - RADIUS_M) / math.cos(psi_e)
        law = math.atan(2.0 * wb * (3.0 * y_e - length * math.tan(psi_e)) / length**2)
        return law - needed

    return brentq(mismatch, -5.0, 5.0, xtol=1e-12)


def _steady_offset_small_angle(preview_m: float) -> float:
    """The same to first order in 1/R: (K u^2 L^2 / (2l) - 2 L v/gamma) / (3 R)."""
    p = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    wb, u, length = p.wheelbase, SPEED, preview_m
    slip = p.b - p.a * p.mass * u * u / (2.0 * p.cornering_stiffness_rear * wb)
    return (p.understeer_gradient * u * u * length**2 / (2.0 * wb) - 2.0 * length * slip) / (
        3.0 * RADIUS_M)


def test_circle_offset_matches_the_steady_state_and_the_fit_inverts_it(evaluator):
    for preview in (20.0, 40.0):
        simulated = evaluator.circle(preview)
        assert simulated == pytest.approx(_steady_offset_exact(preview), rel=1e-3)
    # the first-order closed form is close at short preview, its error grows like (L/R)^2
    assert evaluator.circle(20.0) == pytest.approx(_steady_offset_small_angle(20.0), rel=0.01)
    paper = {n.metric: n.paper for n in paper_numbers() if n.table == "circle"}
    space = SearchSpace(preview_m=(35.0, 40.0), circle_step_m=5.0, circle_refine_evals=15)
    fit = fit_group(evaluator, Evidence(paper_numbers()), space, ("circle",))
    exact = brentq(lambda length: _steady_offset_exact(length) - paper[CIRCLE_METRIC], 15, 80)
    assert fit.preview_m == pytest.approx(exact, abs=0.1)
    (y_e,) = [s for s in fit.scores if s.number.evaluable]
    assert abs(y_e.residual) < 0.005


def test_scenarios_use_the_committed_fit():
    table = pd.read_csv(REPO / "results" / "tables" / "calibration.csv").set_index("item")
    value = table["value"]
    shift = value["lane_change.shift_length_m"]
    case = LaneChangeCase(value["lane_change.form"],
                          float(value["lane_change.preview_distance_m"]),
                          None if pd.isna(shift) else float(shift))
    readings = (value["lane_change.metrics.y_e_max"], value["lane_change.metrics.t_s"])
    base = lane_change_base()
    assert lane_change_data(base, case, readings) == base
    circle = read_toml(SCENARIO_DIR / "circle_300.toml")
    assert circle["control"]["preview_distance_m"] == float(
        value["circle_300.preview_distance_m"])


def test_cli_writes_a_table_that_reproduces_its_own_numbers(cli, tmp_path, evaluator):
    result = cli("calibrate", "--out", str(tmp_path), "--grid-step", "20", "--refine-evals",
                 "0", "--circle-grid-step", "40", "--circle-refine-evals", "0")
    assert result.code == 0, result.err
    table = pd.read_csv(tmp_path / "tables" / "calibration.csv").set_index("item")
    candidates = pd.read_csv(tmp_path / "tables" / "calibration_candidates.csv")
    assert len(candidates) == 8
    assert table.loc["plant", "value"] == "single_track"
    paper = {n.metric: n.paper for n in paper_numbers() if n.table == "table1"}
    metrics = {m: float(table.loc[f"table1.{m}", "value"]) for m in TRACKING_METRICS}
    for name, model in metrics.items():
        assert table.loc[f"table1.{name}", "residual"] == pytest.approx(
            model / paper[name] - 1.0, rel=1e-5)
    assert float(table.loc["objective.table1", "value"]) == pytest.approx(
        min(candidates["objective"]), rel=1e-5)
    # the reported model values are those of a fresh run at the reported settings
    shift = table.loc["lane_change.shift_length_m", "value"]
    case = LaneChangeCase(table.loc["lane_change.form", "value"],
                          float(table.loc["lane_change.preview_distance_m", "value"]),
                          None if pd.isna(shift) else float(shift))
    readings = (table.loc["lane_change.metrics.y_e_max", "value"],
                table.loc["lane_change.metrics.t_s", "value"])
    fresh = evaluator.lane_change(case)[readings]
    for name, model in metrics.items():
        assert fresh[name] == pytest.approx(model, rel=1e-5)
    # every number and hypothesis row follows the rule's definitions (docs/model.md)
    evidence = pd.read_csv(tmp_path / "tables" / "calibration_evidence.csv")
    tolerance = float(table.loc["rule.tolerance", "value"])
    effect = np.where(evidence["ratio"], (evidence["paper"] - 1).abs(), evidence["paper"].abs())
    sigma = np.sqrt(evidence["half_unit"]**2 + evidence["seed_sd"]**2 + (tolerance * effect)**2)
    # the CSV keeps 6 digits: a ratio's effect |paper - 1| and a ratio's model - paper keep
    # fewer (sigma to ~3e-4 relative, z to ~0.01)
    np.testing.assert_allclose(evidence["sigma"], sigma, rtol=2e-3)
    np.testing.assert_allclose(evidence["z"], (evidence["model"] - evidence["paper"]) / sigma,
                               rtol=2e-3, atol=0.01)
    for name, rows in evidence.groupby("hypothesis"):
        used = rows[rows["evaluable"]]
        assert float(table.loc[f"hypothesis.{name}.chi_square", "value"]) == pytest.approx(
            (used["z"]**2).sum(), rel=2e-3)
        dof = int(table.loc[f"hypothesis.{name}.dof", "value"])
        assert float(table.loc[f"hypothesis.{name}.p_value", "value"]) == pytest.approx(
            chi2.sf((used["z"]**2).sum(), dof), rel=1e-2, abs=1e-12)
    # each group answers to its own tables only; Table 4's group repeats the circle row
    assert all(row.table in row.group.split("+") for row in evidence.itertuples())
    counts = evidence.groupby("hypothesis").size()
    assert dict(counts) == {"shared": 33, "per_scenario": 33, "per_table": 35, "scenarios": 33}


def test_paper_numbers_are_every_cubic_number_of_the_tables():
    numbers = {n.key: n for n in paper_numbers()}
    tables = {name: pd.read_csv(REPO / "results" / "paper" / f"{name}.csv")
              for name in ("table1", "table3", "table4")}
    cubic = {name: t[t["controller"] == "cubic"] for name, t in tables.items()}
    non_nominal = sum(int((t["level"] != "nominal").sum()) for n, t in cubic.items()
                      if n != "table1")
    assert len(numbers) == 5 + 2 + 2 * non_nominal == 33
    assert numbers["table1.t_s_s"].paper == 2.60 and numbers["table1.t_s_s"].half_unit == 0.005
    stiff = numbers["table3.cornering_stiffness_-20_%.y_e_mean_m"]
    assert stiff.ratio and stiff.paper == pytest.approx(0.7664 / 0.5859, rel=1e-12)
    assert stiff.half_unit == pytest.approx(  # 0.7664 +- 5e-5 over 0.5859 +- 5e-5
        stiff.paper * math.hypot(5e-5 / 0.7664, 5e-5 / 0.5859), rel=1e-9)
    yaw = numbers["table4.yaw_±1_deg.delta_std_deg"]
    assert (yaw.ratio, yaw.paper, yaw.half_unit, yaw.evaluable) == (False, 0.1199, 5e-5, True)
    assert not numbers["table3.mass_+500_kg.delta_std_deg"].evaluable
    assert not numbers["circle.nominal.delta_std_deg"].evaluable
    assert sum(n.evaluable for n in numbers.values()) == 33 - 1 - 9


def _score(paper: float, model: float, ratio: bool = False) -> Score:
    number = PaperNumber("table1", "m", "", ratio, paper, 0.0)
    return Score(number, model, 0.0, 0.0).rescored(0.15)


def test_the_rule_scores_and_its_critical_tolerance_has_the_closed_form():
    assert _score(2.0, 2.3).z == pytest.approx(0.3 / (0.15 * 2.0))
    assert _score(1.3, 1.4, ratio=True).z == pytest.approx(0.1 / (0.15 * 0.3))  # the effect
    scores = [_score(1.0, 1.3), _score(2.0, 1.5), _score(4.0, 4.2), _score(1.0, 1.0)]
    fit = HypothesisFit("h", [GroupFit(("table1",), 40.0, None, None, scores)])
    assert (fit.lengths, fit.evaluable, fit.dof) == (1, 4, 3)
    # with sigma = rho * effect, chi^2 scales as 1/rho^2: rho* = rho sqrt(chi^2 / chi2_crit)
    critical = 0.15 * math.sqrt(fit.chi_square / chi2.ppf(1 - SIGNIFICANCE, 3))
    assert fit.critical_tolerance() == pytest.approx(critical, abs=2e-4)
    assert fit.supported == (critical <= 0.15)
    assert fit.worst.model == 1.3  # z = 0.3 / 0.15 = 2, against 0.5 / 0.3 = 1.67


def test_yaw_noise_delta_std_matches_the_closed_form_and_the_fit_inverts_it(evaluator):
    """Yaw noise e (uniform +-a) moves the measured preview point sideways by L e, so
    Eq. (18) steers 2l(3 L e - L e)/L^2 = 4 l e / L: delta STD = 4 l (a / sqrt 3) / L
    (below the steering rate limit, the vehicle too slow to answer 100 Hz noise)."""
    wheelbase = load_vehicle_params(DEFAULT_VEHICLE_FILE).wheelbase
    closed = 4.0 * wheelbase * (1.0 / math.sqrt(3.0)) / 54.0
    runs = evaluator.circle_cell(54.0, "yaw ±1 deg")
    assert np.mean([m["delta_std_deg"] for m in runs]) == pytest.approx(closed, rel=0.02)
    assert evaluator.circle_cell(54.0, "nominal")[0]["delta_std_deg"] < NUMERICAL_FLOOR_DEG
    # the fit of L to the yaw +-1 deg row alone: the closed form, with the paper's
    # noise-free 0.0150 deg in quadrature, needs L = 4 l a / (sqrt 3 sqrt(0.1199^2 - 0.015^2))
    numbers = [n for n in paper_numbers()
               if n.key in ("table4.yaw_±1_deg.delta_std_deg", "circle.nominal.delta_std_deg")]
    space = SearchSpace(preview_m=(50.0, 56.0), circle_step_m=3.0, circle_refine_evals=6)
    fit = fit_group(evaluator, Evidence(numbers), space, ("circle", "table4"))
    expected = 4.0 * wheelbase / math.sqrt(3.0) / math.sqrt(0.1199**2 - 0.015**2)
    assert fit.preview_m == pytest.approx(expected, abs=1.0)


def test_the_data_are_found_in_an_installed_layout(tmp_path):
    """A wheel's layout (the data folders inside lkbench/data/, no checkout around it),
    imported from another directory: the calibration finds the paper's tables, the
    sweeps and scenarios there (issue 23: it looked for <checkout>/results/paper)."""
    setuptools = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    site = tmp_path / "site"
    shutil.copytree(REPO / "lkbench", site / "lkbench",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for package, folder in setuptools["package-dir"].items():
        shutil.copytree(REPO / folder, site / package.replace(".", "/"),
                        ignore=shutil.ignore_patterns("__pycache__"))
    code = (f"import sys, json; sys.path.insert(0, {str(site)!r}); import lkbench; "
            "from lkbench.study import calibrate as c; "
            "cells = c.circle_cells(); print(json.dumps({'package': lkbench.__file__, "
            "'numbers': len(c.paper_numbers()), 'cells': len(cells), "
            "'sources': sorted({v.source for v in cells.values()}), "
            "'lane_change': c.lane_change_base()['name']}))")
    work = tmp_path / "elsewhere"
    work.mkdir()
    done = subprocess.run([sys.executable, "-c", code], cwd=work, capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    assert found["package"].startswith(str(site))
    assert (found["numbers"], found["cells"], found["lane_change"]) == (33, 14, "lane_change")
    assert all(source.startswith(str(site)) for source in found["sources"])


def test_committed_readings_read_the_fitted_run_by_the_paper_words(evaluator):
    tables = REPO / "results" / "tables"
    value = pd.read_csv(tables / "calibration.csv").set_index("item")["value"]
    readings = pd.read_csv(tables / "calibration_readings.csv").set_index("metric")
    shift = value["lane_change.shift_length_m"]
    case = LaneChangeCase(value["lane_change.form"],
                          float(value["lane_change.preview_distance_m"]),
                          None if pd.isna(shift) else float(shift))
    fitted = (value["lane_change.metrics.y_e_max"], value["lane_change.metrics.t_s"])
    runs = evaluator.lane_change(case)
    by_words = {"y_e_max_m": ("overshoot", fitted[1]), "t_s_s": (fitted[0], "settle")}
    for metric, pair in by_words.items():
        row = readings.loc[metric]
        assert row["fitted"] == pytest.approx(runs[fitted][metric], rel=1e-5)
        assert row["fitted_run_by_word"] == pytest.approx(runs[pair][metric], rel=1e-5)
        assert bool(row["agrees"]) == (fitted[0 if metric == "y_e_max_m" else 1]
                                       == row["word_reading"])


def test_the_verdict_takes_more_lengths_only_for_a_significant_gain():
    def fit(name: str, lengths: int, chi_square: float) -> HypothesisFit:
        """A fit of ``lengths`` L values (no shift) on 20 numbers of z^2 summing to
        ``chi_square``."""
        number = PaperNumber("circle", "y_e_mean_m", "nominal", False, 1.0, 0.0)
        z = math.sqrt(chi_square / 20.0)
        scores = [Score(number, 1.0 + 0.15 * z, 0.0, 0.15)] * 20
        groups = [GroupFit(("circle",), 40.0, None, None, scores if i == 0 else [])
                  for i in range(lengths)]
        return HypothesisFit(name, groups)

    gain = chi2.ppf(1 - SIGNIFICANCE, 1)  # 3.84 for one more length
    assert verdict([fit("one", 1, 20.0), fit("two", 2, 20.0 - gain + 0.1)]).name == "one"
    assert verdict([fit("one", 1, 20.0), fit("two", 2, 20.0 - gain - 0.1)]).name == "two"
    assert verdict([fit("one", 1, 60.0), fit("two", 2, 25.0)]).name == "two"  # one rejected
    assert verdict([fit("one", 1, 60.0)]) is None


def test_docs_show_the_committed_calibration():
    tables = read_calibration(REPO / "results" / "tables")
    model = (REPO / "docs" / "model.md").read_text(encoding="utf-8")
    results = (REPO / "docs" / "results.md").read_text(encoding="utf-8")
    assert calibration_section(tables) in results
    for line in [*hypotheses_lines(tables["calibration"]),
                 *readings_lines(tables["calibration_readings"])]:
        assert line in model
    value = tables["calibration"].set_index("item")["value"]
    assert f"The default fit takes {value['runs']} runs" in model
    assert f"**Verdict: `{value['verdict']}`**" in model


def test_the_tolerance_covers_the_spread_of_lkbench_s_two_plants():
    """rho bounds how far lkbench's multibody plant (the project's Tables 1-2) and its
    single-track plant (the calibration) differ at the scenarios' settings."""
    tables = REPO / "results" / "tables"
    value = pd.read_csv(tables / "calibration.csv").set_index("item")["value"]
    multibody = {**pd.read_csv(tables / "table1.csv").set_index("controller").loc["cubic"],
                 CIRCLE_METRIC: pd.read_csv(tables / "table2.csv").set_index(
                     "controller").loc["cubic", CIRCLE_METRIC]}
    single = {m: float(value[f"table1.{m}"]) for m in TRACKING_METRICS}
    single[CIRCLE_METRIC] = float(value[f"circle.{CIRCLE_METRIC}"])
    spread = {m: abs(float(multibody[m]) / single[m] - 1.0) for m in single}
    assert 0.5 * TOLERANCE < max(spread.values()) <= TOLERANCE, spread
