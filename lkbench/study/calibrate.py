"""Calibration of what the paper leaves open, on its cubic-curve rows (``lkbench calibrate``).

The paper gives no preview distance L, does not say how its 3.5 m lane change is posed,
and does not define "y_e max" or "t_s". The cubic-curve law (``lkbench.control.cubic``)
has no parameter but L, so the paper's cubic rows calibrate these:

- the circle: L from the nominal y_e mean of Tables 3/4 (the only cubic number of the
  circle; Table 2 has no body in the available text);
- the lane change: its form -- a step of the reference at ``STEP_TIME_S`` (``step``) or a
  half-cosine lane shift of the road of fitted length (``shift``) -- its L, and the
  readings of y_e max (``overshoot`` or ``tracking_error``) and t_s (``settle`` or
  ``reach``, docs/metrics.md), from Table 1's five cubic metrics;
- for comparison, one L shared by both scenarios.

Objective: the sum of squared relative residuals r = model / paper - 1 over the fitted
metrics (an undefined metric makes it infinite). Search, for each discrete choice: a
coarse grid over L [m] (and the shift length [m]), then a coarse-to-fine pattern search
from the best grid point. Fitted lengths are rounded to ``RESOLUTION_M`` and the model is
evaluated there, so a scenario file with the rounded values reproduces the reported
numbers. Everything is deterministic.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from lkbench.errors import LkbenchError, RunFailed
from lkbench.scenario.config import SCENARIO_DIR, Scenario, load_scenario, scenario_from_dict
from lkbench.sim.loop import RunSetup, simulate
from lkbench.sim.metrics import TRACKING_METRICS, compute_metrics, settings_for
from lkbench.validation import read_toml

PAPER_DIR = SCENARIO_DIR.parent / "results" / "paper"
LANE_CHANGE_M = 3.5
"""Width of the paper's lane change to the left [m] (Sec. 4.2)."""
STEP_TIME_S = 1.0
"""Step form: the reference steps at this time [s]. Shift form: the preview point
reaches the start of the shift at this time (the straight before it is L + u * 1 s)."""
TAIL_S = 10.0
"""Run length after the event (the step, or the CG entering the shift) [s]."""
RESOLUTION_M = 0.1
"""Fitted lengths are rounded to this [m]."""
FORMS = ("step", "shift")
Y_E_READINGS = ("overshoot", "tracking_error")
T_S_READINGS = ("settle", "reach")
CIRCLE_METRIC = "y_e_mean_m"
ACCEPTANCE = 0.25
"""A Table 1 metric "agrees" within this relative residual [-]."""

Readings = tuple[str, str]
"""(y_e max reading, t_s reading)."""
Metrics = dict[str, float]


@dataclass(frozen=True)
class SearchSpace:
    """The family searched: bounds [m] and coarse-grid steps [m] of L and of the shift
    length, the discrete choices, and the model evaluations of each local refinement."""

    preview_m: tuple[float, float] = (15.0, 80.0)
    shift_m: tuple[float, float] = (10.0, 100.0)
    preview_step_m: float = 5.0
    shift_step_m: float = 10.0
    refine_evals: int = 60
    forms: tuple[str, ...] = FORMS
    y_e_readings: tuple[str, ...] = Y_E_READINGS
    t_s_readings: tuple[str, ...] = T_S_READINGS


@dataclass(frozen=True)
class LaneChangeCase:
    """One lane change of the family: its form, L [m] and shift length [m] (shift only)."""

    form: str
    preview_m: float
    shift_m: float | None = None


@dataclass(frozen=True)
class Candidate:
    """The best lane change for one discrete choice, at rounded lengths."""

    case: LaneChangeCase
    readings: Readings
    objective: float
    metrics: Metrics


@dataclass(frozen=True)
class CircleFit:
    """The circle's L [m] and the model's y_e mean [m] there."""

    preview_m: float
    objective: float
    y_e_mean_m: float


@dataclass(frozen=True)
class SharedFit:
    """One L [m] for both scenarios (the winning lane-change choice): Table 1 plus circle."""

    case: LaneChangeCase
    objective: float
    metrics: Metrics
    y_e_mean_m: float


@dataclass(frozen=True)
class Calibration:
    """The fit: the winning lane change, every candidate, the circle, the shared-L fit."""

    plant: str
    paper: Metrics
    best: Candidate
    candidates: list[Candidate]
    circle: CircleFit
    shared: SharedFit
    runs: int
    failed_runs: int


def paper_targets(paper_dir: Path = PAPER_DIR) -> Metrics:
    """The paper's cubic-curve numbers: Table 1 and the nominal circle y_e mean [m]."""
    table1 = pd.read_csv(paper_dir / "table1.csv").set_index("controller")
    table3 = pd.read_csv(paper_dir / "table3.csv")
    nominal = table3[(table3["controller"] == "cubic") & (table3["level"] == "nominal")]
    targets = {name: float(table1.loc["cubic", name]) for name in TRACKING_METRICS}
    targets[CIRCLE_METRIC] = float(nominal[CIRCLE_METRIC].iloc[0])
    return targets


def relative_residuals(model: Mapping[str, float], paper: Mapping[str, float],
                       names: tuple[str, ...]) -> Metrics:
    """r = model / paper - 1 per metric; an undefined model value gives inf."""
    out = {}
    for name in names:
        value = model.get(name, math.nan)
        out[name] = value / paper[name] - 1.0 if math.isfinite(value) else math.inf
    return out


def objective(residuals: Mapping[str, float]) -> float:
    """Sum of squared relative residuals [-]."""
    return float(sum(r * r for r in residuals.values()))


def run_duration(event_s: float) -> float:
    """Run length [s]: ``TAIL_S`` after the event, rounded up to 0.1 s."""
    return math.ceil(round((event_s + TAIL_S) * 10.0, 6)) / 10.0


def lane_change_data(base: dict[str, Any], case: LaneChangeCase,
                     readings: Readings | None = None) -> dict[str, Any]:
    """The scenario data of ``case``: ``base`` (the lane_change scenario) with its road,
    lane step, duration, L and, if given, metric readings replaced."""
    data = copy.deepcopy(base)
    data.pop("lane_step", None)
    speed = float(data["speed_m_s"])
    data.setdefault("control", {})["preview_distance_m"] = case.preview_m
    metrics = data.setdefault("metrics", {})
    for key in ("y_e_max", "t_s"):
        metrics.pop(key, None)
    if readings is not None:
        metrics["y_e_max"], metrics["t_s"] = readings
    tail_m = round(speed * TAIL_S, 6)
    if case.form == "step":
        data["lane_step"] = {"time_s": STEP_TIME_S, "offset_m": LANE_CHANGE_M}
        data["road"] = {"segments": [{"type": "line", "length_m": tail_m + speed}]}
        data["duration_s"] = run_duration(STEP_TIME_S)
        return data
    assert case.shift_m is not None
    lead = round(case.preview_m + speed * STEP_TIME_S, 6)
    data["road"] = {"segments": [
        {"type": "line", "length_m": lead},
        {"type": "shift", "length_m": case.shift_m, "offset_m": LANE_CHANGE_M},
        {"type": "line", "length_m": tail_m},
    ]}
    data["duration_s"] = run_duration(lead / speed)
    return data


@dataclass
class Evaluator:
    """The cubic law on ``plant``, memoised: lane-change metrics for every reading pair,
    circle y_e mean [m]. ``runs`` counts the simulations, ``failed`` those that diverged
    (they have no metrics, so their objective is infinite)."""

    lane_change_base: dict[str, Any]
    circle_base: Scenario
    plant: str
    runs: int = 0
    failed: int = 0
    _lane_changes: dict[tuple[str, float, float | None], dict[Readings, Metrics]] = field(
        default_factory=dict)
    _circles: dict[float, float] = field(default_factory=dict)

    def lane_change(self, case: LaneChangeCase) -> dict[Readings, Metrics]:
        key = (case.form, round(case.preview_m, 9),
               None if case.shift_m is None else round(case.shift_m, 9))
        if key not in self._lane_changes:
            scenario = scenario_from_dict(lane_change_data(self.lane_change_base, case),
                                          "calibration lane change", SCENARIO_DIR)
            frame = self._simulate(scenario)
            settings = settings_for(scenario)
            self._lane_changes[key] = {
                (y, t): {} if frame is None else
                compute_metrics(frame, replace(settings, y_e_max=y, t_s=t))
                for y in Y_E_READINGS for t in T_S_READINGS}
        return self._lane_changes[key]

    def circle(self, preview_m: float) -> float:
        key = round(preview_m, 9)
        if key not in self._circles:
            data = self.circle_base.to_dict()
            data["control"]["preview_distance_m"] = preview_m
            scenario = scenario_from_dict(data, self.circle_base.source, SCENARIO_DIR)
            frame = self._simulate(scenario)
            self._circles[key] = (math.nan if frame is None else
                                  compute_metrics(frame, settings_for(scenario))[CIRCLE_METRIC])
        return self._circles[key]

    def _simulate(self, scenario: Scenario) -> pd.DataFrame | None:
        """The run's time series; None if it diverged."""
        self.runs += 1
        try:
            return simulate(scenario, RunSetup(self.plant, "cubic", scenario.spec.seed))
        except RunFailed:
            self.failed += 1
            return None


def lane_change_base() -> dict[str, Any]:
    """The data of scenarios/lane_change.toml, whose vehicle, speed and control the
    family's lane changes share."""
    return read_toml(Path(load_scenario("lane_change").source))


def evaluator_for(plant: str) -> Evaluator:
    """An evaluator on ``plant`` for the scenarios ``lane_change`` and ``circle_300``."""
    return Evaluator(lane_change_base(), load_scenario("circle_300"), plant)


def axis(bounds: tuple[float, float], step: float) -> np.ndarray:
    """Grid points from bounds[0] in ``step`` [m], up to and including bounds[1]."""
    count = math.floor(round((bounds[1] - bounds[0]) / step, 9)) + 1
    return bounds[0] + step * np.arange(count)


def minimise(f: Callable[[np.ndarray], float], axes: list[np.ndarray],
             bounds: list[tuple[float, float]], max_evals: int) -> np.ndarray:
    """The minimiser of ``f``: the best point of the grid ``axes``, refined by a pattern
    search of at most ``max_evals`` evaluations (0: the grid point)."""
    grid = [np.array(point, dtype=float) for point in itertools.product(*axes)]
    values = [f(point) for point in grid]
    if not math.isfinite(min(values)):
        raise LkbenchError("calibrate: no point of the coarse grid gives every metric (all "
                           "runs diverged or never settled); try a finer --grid-step")
    best = grid[int(np.argmin(values))]
    steps = np.array([0.5 * (ax[1] - ax[0]) if len(ax) > 1 else 1.0 for ax in axes])
    return pattern_search(f, best, min(values), steps, bounds, max_evals)


def pattern_search(f: Callable[[np.ndarray], float], x: np.ndarray, fx: float,
                   steps: np.ndarray, bounds: list[tuple[float, float]],
                   max_evals: int) -> np.ndarray:
    """Coarse-to-fine local search on the lattice of ``RESOLUTION_M`` from ``x`` (where
    f = ``fx``): move to the best of the neighbours one step [m] away along any axes
    (the 3^n - 1 points of the stencil, held inside ``bounds``) while one is better, else
    halve the steps (in whole lattice units); stop when no neighbour one lattice unit
    away is better, or once ``max_evals`` evaluations have been made."""
    units = np.maximum(1, np.round(steps / RESOLUTION_M)).astype(int)
    lower, upper = np.array(bounds).T
    evals = 0
    while evals < max_evals:
        neighbours = []
        for signs in itertools.product((-1, 0, 1), repeat=len(x)):
            point = np.clip(np.round(x + np.array(signs) * units * RESOLUTION_M, 6),
                            lower, upper)
            if np.any(point != x):
                neighbours.append(point)
        values = [f(point) for point in neighbours]
        evals += len(values)
        if values and min(values) < fx:
            x, fx = neighbours[int(np.argmin(values))], min(values)
        elif units.max() == 1:
            break
        else:
            units = np.maximum(1, units // 2)
    return x


def _rounded(value: float) -> float:
    return round(round(value / RESOLUTION_M) * RESOLUTION_M, 6)


def _case(form: str, x: np.ndarray) -> LaneChangeCase:
    shift = _rounded(float(x[1])) if form == "shift" else None
    return LaneChangeCase(form, _rounded(float(x[0])), shift)


def _continuous_case(form: str, x: np.ndarray) -> LaneChangeCase:
    return LaneChangeCase(form, float(x[0]), float(x[1]) if form == "shift" else None)


def _axes(form: str, space: SearchSpace) -> tuple[list[np.ndarray], list[tuple[float, float]]]:
    axes = [axis(space.preview_m, space.preview_step_m)]
    bounds = [space.preview_m]
    if form == "shift":
        axes.append(axis(space.shift_m, space.shift_step_m))
        bounds.append(space.shift_m)
    return axes, bounds


def fit_lane_change(evaluator: Evaluator, paper: Metrics, space: SearchSpace,
                    form: str, readings: Readings) -> Candidate:
    """The best L (and shift length) of one form and reading pair against Table 1."""

    def table1_objective(case: LaneChangeCase) -> float:
        model = evaluator.lane_change(case)[readings]
        return objective(relative_residuals(model, paper, TRACKING_METRICS))

    axes, bounds = _axes(form, space)
    x = minimise(lambda p: table1_objective(_continuous_case(form, p)), axes, bounds,
                 space.refine_evals)
    case = _case(form, x)
    return Candidate(case, readings, table1_objective(case), evaluator.lane_change(case)[readings])


def fit_circle(evaluator: Evaluator, paper: Metrics, space: SearchSpace) -> CircleFit:
    """The L [m] whose circle y_e mean matches the paper's."""

    def circle_objective(preview_m: float) -> float:
        return objective(relative_residuals({CIRCLE_METRIC: evaluator.circle(preview_m)},
                                            paper, (CIRCLE_METRIC,)))

    x = minimise(lambda p: circle_objective(float(p[0])),
                 [axis(space.preview_m, space.preview_step_m)], [space.preview_m],
                 space.refine_evals)
    preview = _rounded(float(x[0]))
    return CircleFit(preview, circle_objective(preview), evaluator.circle(preview))


def fit_shared(evaluator: Evaluator, paper: Metrics, space: SearchSpace,
               best: Candidate) -> SharedFit:
    """One L for both scenarios, with ``best``'s form and readings: the sum of the
    Table 1 and circle objectives."""
    form = best.case.form

    def joint(case: LaneChangeCase) -> float:
        model = dict(evaluator.lane_change(case)[best.readings])
        model[CIRCLE_METRIC] = evaluator.circle(case.preview_m)
        return objective(relative_residuals(model, paper, (*TRACKING_METRICS, CIRCLE_METRIC)))

    axes, bounds = _axes(form, space)
    x = minimise(lambda p: joint(_continuous_case(form, p)), axes, bounds, space.refine_evals)
    case = _case(form, x)
    return SharedFit(case, joint(case), evaluator.lane_change(case)[best.readings],
                     evaluator.circle(case.preview_m))


def calibrate(plant: str = "single_track", space: SearchSpace | None = None,
              paper: Metrics | None = None) -> Calibration:
    """Fit the open definitions to the paper's cubic rows (``paper``: default the
    paper's tables; a synthetic target for tests) on ``plant``."""
    space = space or SearchSpace()
    targets = paper if paper is not None else paper_targets()
    evaluator = evaluator_for(plant)
    candidates = [fit_lane_change(evaluator, targets, space, form, (y, t))
                  for form in space.forms for y in space.y_e_readings for t in space.t_s_readings]
    best = min(candidates, key=lambda c: c.objective)
    circle = fit_circle(evaluator, targets, space)
    shared = fit_shared(evaluator, targets, space, best)
    return Calibration(plant, targets, best, candidates, circle, shared, evaluator.runs,
                       evaluator.failed)


def within(residuals: Mapping[str, float]) -> int:
    """How many residuals lie within ``ACCEPTANCE``."""
    return sum(abs(r) <= ACCEPTANCE for r in residuals.values())


def calibration_table(cal: Calibration) -> pd.DataFrame:
    """calibration.csv: rows (item, kind, value, paper, residual); kind is ``setting``,
    ``metric`` (value = the model's), ``objective`` or ``shared`` (the one-L fit)."""
    best, circle, shared = cal.best, cal.circle, cal.shared
    rows: list[tuple[str, str, object, float | None, float | None]] = [
        ("plant", "setting", cal.plant, None, None),
        ("lane_change.form", "setting", best.case.form, None, None),
        ("lane_change.shift_length_m", "setting", best.case.shift_m, None, None),
        ("lane_change.preview_distance_m", "setting", best.case.preview_m, None, None),
        ("lane_change.metrics.y_e_max", "setting", best.readings[0], None, None),
        ("lane_change.metrics.t_s", "setting", best.readings[1], None, None),
        ("circle_300.preview_distance_m", "setting", circle.preview_m, None, None),
    ]
    res = relative_residuals(best.metrics, cal.paper, TRACKING_METRICS)
    rows += [(f"table1.{m}", "metric", best.metrics[m], cal.paper[m], res[m])
             for m in TRACKING_METRICS]
    circle_res = circle.y_e_mean_m / cal.paper[CIRCLE_METRIC] - 1.0
    rows.append((f"circle.{CIRCLE_METRIC}", "metric", circle.y_e_mean_m,
                 cal.paper[CIRCLE_METRIC], circle_res))
    rows += [("objective.table1", "objective", best.objective, None, None),
             ("objective.circle", "objective", circle.objective, None, None),
             ("table1.within_25_percent", "objective", within(res), None, None),
             ("shared.preview_distance_m", "shared", shared.case.preview_m, None, None),
             ("shared.shift_length_m", "shared", shared.case.shift_m, None, None)]
    shared_res = relative_residuals(shared.metrics, cal.paper, TRACKING_METRICS)
    rows += [(f"shared.table1.{m}", "shared", shared.metrics[m], cal.paper[m], shared_res[m])
             for m in TRACKING_METRICS]
    rows += [(f"shared.circle.{CIRCLE_METRIC}", "shared", shared.y_e_mean_m,
              cal.paper[CIRCLE_METRIC], shared.y_e_mean_m / cal.paper[CIRCLE_METRIC] - 1.0),
             ("shared.objective", "shared", shared.objective, None, None),
             ("runs", "objective", cal.runs, None, None),
             ("failed_runs", "objective", cal.failed_runs, None, None)]
    return pd.DataFrame(rows, columns=["item", "kind", "value", "paper", "residual"])


def candidates_table(cal: Calibration) -> pd.DataFrame:
    """calibration_candidates.csv: the best lane change of every discrete choice."""
    rows = []
    for c in sorted(cal.candidates, key=lambda c: c.objective):
        res = relative_residuals(c.metrics, cal.paper, TRACKING_METRICS)
        rows.append({"form": c.case.form, "y_e_max": c.readings[0], "t_s": c.readings[1],
                     "preview_distance_m": c.case.preview_m, "shift_length_m": c.case.shift_m,
                     "objective": c.objective, "within_25_percent": within(res),
                     **{f"r_{m}": res[m] for m in TRACKING_METRICS}})
    return pd.DataFrame(rows)


def write_calibration(cal: Calibration, out_dir: Path) -> list[Path]:
    """Write OUT/tables/calibration.csv and calibration_candidates.csv; their paths."""
    folder = out_dir / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "calibration.csv", folder / "calibration_candidates.csv"]
    calibration_table(cal).to_csv(paths[0], index=False, float_format="%.6g")
    candidates_table(cal).to_csv(paths[1], index=False, float_format="%.6g")
    return paths


def scenario_differences(cal: Calibration) -> list[str]:
    """Where scenarios/lane_change.toml and circle_300.toml differ from the fit."""
    base = lane_change_base()
    expected = lane_change_data(base, cal.best.case, cal.best.readings)
    problems = [f"lane_change: {key} is {base.get(key)!r}, the fit gives {expected.get(key)!r}"
                for key in ("road", "lane_step", "duration_s", "control", "metrics")
                if base.get(key) != expected.get(key)]
    circle_l = load_scenario("circle_300").spec.control.preview_distance_m
    if circle_l != cal.circle.preview_m:
        problems.append(f"circle_300: control.preview_distance_m is {circle_l}, "
                        f"the fit gives {cal.circle.preview_m}")
    return problems
