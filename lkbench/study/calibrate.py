"""Calibration of what the paper leaves open, on every cubic-curve number (``lkbench calibrate``).

The paper gives no preview distance L, does not say how its 3.5 m lane change is posed,
and does not define "y_e max" or "t_s". The cubic-curve law (``lkbench.control.cubic``)
has no parameter but L, so every cubic number of the paper is evidence about them
(``paper_numbers``): Table 1 (five metrics), the circle row (the nominal δ STD and y_e
mean of Tables 3-4; Table 2 has no body), Table 3's mass and stiffness rows as ratios to
the nominal circle, and Table 4's noise rows (δ STD, read as the model's combined in
quadrature with the paper's noise-free δ STD, which the model lacks; y_e mean as a ratio).

Each number i is scored by z_i = (model_i - paper_i) / sigma_i with
sigma_i^2 = (half a unit of its last printed digit)^2 + (seed-to-seed SD of the model)^2
+ (rho * effect_i)^2, where effect_i is |paper_i| (|paper_i - 1| for a ratio) and rho the
relative model tolerance (``TOLERANCE``). A δ STD without sensor noise is "not
evaluable": the model's is numerical (below ``NUMERICAL_FLOOR_DEG``). Objective of every
fit: chi^2 = sum z_i^2 over the evaluable numbers (an undefined metric makes it infinite).

Fits: the lane change's form -- a step of the reference at ``STEP_TIME_S`` (``step``) or a
half-cosine lane shift of the road of fitted length (``shift``) -- its L and the readings
of y_e max and t_s (docs/metrics.md), on Table 1, for each discrete choice; the circle's L
on its y_e mean (the scenario's setting); and the hypotheses of ``HYPOTHESES`` (one L
shared by all numbers, one per scenario, one per table), each on every number. A
hypothesis is supported when its chi^2 passes at ``SIGNIFICANCE`` with n - k degrees of
freedom (k: its fitted lengths); the verdict (``verdict``) is the supported one with
fewest lengths unless more lengths lower chi^2 significantly (a likelihood-ratio test).

Search: a coarse grid over L [m] (and the shift length [m]), then a coarse-to-fine
pattern search from the best grid point. Fitted lengths are rounded to ``RESOLUTION_M``
and the model is evaluated there, so a scenario file with the rounded values reproduces
the reported numbers. Everything is deterministic (the noise runs use fixed seeds).
"""

from __future__ import annotations

import copy
import functools
import itertools
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import chi2

from lkbench.data import paper_dir
from lkbench.errors import LkbenchError, RunFailed
from lkbench.scenario.config import SCENARIO_DIR, Scenario, load_scenario, scenario_from_dict
from lkbench.sim.loop import RunSetup, simulate
from lkbench.sim.metrics import TRACKING_METRICS, compute_metrics, settings_for
from lkbench.study.sweep_spec import load_sweep
from lkbench.study.tables import (
    MASS_KEY,
    NOISE_KEYS,
    ROBUSTNESS_METRICS,
    STIFFNESS_KEY,
    mass_label,
    noise_label,
    stiffness_label,
)
from lkbench.validation import read_toml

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
DELTA_STD = "delta_std_deg"
NOMINAL = "nominal"
CIRCLE_SWEEPS = ("paper_mass", "paper_cornering", "paper_noise")
"""The sweeps whose cubic runs are the circle cells of Tables 3-4."""
TOLERANCE = 0.15
"""Relative model tolerance rho [-]: how far a plant model other than the paper's may
differ in a metric (or in a perturbation's effect). About the spread of lkbench's own two
plants at the fitted settings (docs/model.md, "Calibration")."""
SIGNIFICANCE = 0.05
"""A hypothesis is rejected when its chi^2 is this improbable [-]."""
NUMERICAL_FLOOR_DEG = 1e-3
"""Below this δ STD [deg] the model's value is numerical (an entry transient's tail)."""
PAPER_WORDS = {"y_e_max_m": ("lateral overshoot", "overshoot"),
               "t_s_s": ("settling time", "settle")}
"""The paper's words for y_e max and t_s (Sec. 4.2) and the readings they name."""
HYPOTHESES: dict[str, tuple[tuple[str, ...], ...]] = {
    "shared": (("table1", "circle", "table3", "table4"),),
    "per_scenario": (("table1",), ("circle", "table3", "table4")),
    "per_table": (("table1",), ("circle", "table3"), ("circle", "table4")),
}
"""Each hypothesis: its groups of tables, one L per group. Table 4 prints the circle row
as its own nominal, so under ``per_table`` both circle groups answer to it."""

Readings = tuple[str, str]
"""(y_e max reading, t_s reading)."""
Metrics = dict[str, float]
WORD_READINGS: Readings = (PAPER_WORDS["y_e_max_m"][1], PAPER_WORDS["t_s_s"][1])


@dataclass(frozen=True)
class SearchSpace:
    """The family searched: bounds [m] and coarse-grid steps [m] of L and of the shift
    length, the discrete choices, and the model evaluations of each local refinement;
    fits of L on the circle cells (22 runs per L) have a grid step and evaluations of
    their own."""

    preview_m: tuple[float, float] = (15.0, 80.0)
    shift_m: tuple[float, float] = (10.0, 100.0)
    preview_step_m: float = 5.0
    shift_step_m: float = 10.0
    refine_evals: int = 60
    circle_step_m: float = 10.0
    circle_refine_evals: int = 16
    forms: tuple[str, ...] = FORMS
    y_e_readings: tuple[str, ...] = Y_E_READINGS
    t_s_readings: tuple[str, ...] = T_S_READINGS


@dataclass(frozen=True)
class LaneChangeCase:
    """One lane change of the family: its form, L [m] and shift length [m] (shift only)."""

    form: str
    preview_m: float
    shift_m: float | None = None


# --- the evidence -----------------------------------------------------------------------

@dataclass(frozen=True)
class PaperNumber:
    """One cubic-curve number of the paper: its ``table`` (table1, circle, table3, table4),
    ``metric``, circle ``cell`` ("nominal", "mass +100 kg", ...; "" in Table 1), whether it
    is a ``ratio`` to the nominal circle, its value and half a unit of its last printed
    digit (the metric's unit; [-] for a ratio)."""

    table: str
    metric: str
    cell: str
    ratio: bool
    paper: float
    half_unit: float

    @property
    def key(self) -> str:
        """E.g. ``table3.mass_+100_kg.y_e_mean_m``."""
        return ".".join(p for p in (self.table, self.cell.replace(" ", "_"), self.metric) if p)

    @property
    def evaluable(self) -> bool:
        """False for a δ STD without sensor noise (the model's is numerical)."""
        return not (self.metric == DELTA_STD and not is_noise_cell(self.cell))


def is_noise_cell(cell: str) -> bool:
    """Whether the circle cell adds sensor noise."""
    return cell.split(" ")[0] in NOISE_KEYS


def _half_unit(text: str) -> float:
    """Half a unit of the last digit of a printed decimal number."""
    return 0.5 * 10.0 ** -len(text.strip().partition(".")[2])


def paper_numbers(directory: Path | None = None) -> list[PaperNumber]:
    """Every cubic-curve number of the paper's tables (``lkbench.data.paper`` by default):
    Table 1, the circle row, Table 3 as ratios, Table 4 (δ STD absolute, y_e mean as ratio)."""
    folder = directory if directory is not None else paper_dir()

    def cubic(name: str) -> pd.DataFrame:
        table = pd.read_csv(folder / f"{name}.csv", dtype=str)
        return table[table["controller"] == "cubic"]

    row1 = cubic("table1").iloc[0]
    numbers = [PaperNumber("table1", m, "", False, float(row1[m]), _half_unit(row1[m]))
               for m in TRACKING_METRICS]
    table3, table4 = cubic("table3"), cubic("table4")
    nominal = table3[table3["level"] == NOMINAL].iloc[0]
    numbers += [PaperNumber("circle", m, NOMINAL, False, float(nominal[m]),
                            _half_unit(nominal[m])) for m in ROBUSTNESS_METRICS]
    for name, table, group in (("table3", table3, "perturbation"), ("table4", table4, "noise")):
        for row in table[table["level"] != NOMINAL].itertuples(index=False):
            for m in ROBUSTNESS_METRICS:
                value, half = float(getattr(row, m)), _half_unit(getattr(row, m))
                cell = f"{getattr(row, group)} {row.level}"
                if name == "table4" and m == DELTA_STD:
                    numbers.append(PaperNumber(name, m, cell, False, value, half))
                    continue
                base, base_half = float(nominal[m]), _half_unit(nominal[m])
                ratio = value / base
                numbers.append(PaperNumber(name, m, cell, True, ratio,
                                           ratio * math.hypot(half / value, base_half / base)))
    return numbers


def target_numbers(targets: dict[str, float]) -> list[PaperNumber]:
    """Table 1 numbers with the values ``targets`` [metric units], printed exactly (for a
    synthetic target)."""
    return [PaperNumber("table1", m, "", False, v, 0.0) for m, v in targets.items()]


@dataclass(frozen=True)
class Score:
    """One number against the model: the model's value (mean over seeds), its seed-to-seed
    SD and the number's sigma (units of the number)."""

    number: PaperNumber
    model: float
    seed_sd: float
    sigma: float

    @property
    def z(self) -> float:
        """(model - paper) / sigma [-]; inf where the model has no value."""
        diff = self.model - self.number.paper
        if not math.isfinite(diff):
            return math.inf
        return diff / self.sigma if self.sigma > 0 else (0.0 if diff == 0 else math.inf)

    @property
    def residual(self) -> float:
        """model / paper - 1 [-]."""
        return self.model / self.number.paper - 1.0

    def rescored(self, tolerance: float) -> Score:
        """The same values under another tolerance."""
        return replace(self, sigma=sigma(self.number, self.seed_sd, tolerance))


def sigma(number: PaperNumber, seed_sd: float, tolerance: float) -> float:
    """sigma of ``number`` [its units]: printing, seed spread and ``tolerance`` * effect."""
    effect = abs(number.paper - 1.0) if number.ratio else abs(number.paper)
    return math.sqrt(number.half_unit**2 + seed_sd**2 + (tolerance * effect) ** 2)


def chi_square(scores: Iterable[Score]) -> float:
    """sum z^2 over the evaluable scores [-]."""
    return float(sum(s.z**2 for s in scores if s.number.evaluable))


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


@dataclass(frozen=True)
class CircleCell:
    """A cubic circle run of Tables 3-4: its scenario data (any L), source and noise seeds."""

    data: dict[str, Any]
    source: str
    seeds: tuple[int, ...]


CELL_LABELS: dict[str, tuple[str, Callable[[float], str]]] = {
    MASS_KEY: ("mass", mass_label),
    STIFFNESS_KEY: ("cornering_stiffness", stiffness_label),
    **{key: (kind, functools.partial(noise_label, kind)) for kind, key in NOISE_KEYS.items()},
}
"""Scenario key -> (the paper's row group, level label) of Tables 3-4."""


def cell_label(point: dict[str, Any]) -> str:
    """The Table 3-4 cell of a sweep point: "nominal", "mass +100 kg", "yaw ±1 deg", ..."""
    parts = [f"{group} {level}" for key, value in point.items()
             for group, label in [CELL_LABELS[key]] if (level := label(float(value))) != NOMINAL]
    if len(parts) > 1:
        raise LkbenchError(f"calibrate: the sweep point {point} sets more than one cell")
    return parts[0] if parts else NOMINAL


def circle_cells() -> dict[str, CircleCell]:
    """The cubic runs of ``CIRCLE_SWEEPS`` by cell label (the nominal run once)."""
    cells: dict[str, CircleCell] = {}
    for name in CIRCLE_SWEEPS:
        for run in load_sweep(name, ["cubic"]).runs:
            if run.controller != "cubic":
                continue
            label = cell_label(run.point)
            cell = cells.setdefault(label, CircleCell(run.scenario_data, run.source, ()))
            if run.seed not in cell.seeds:
                cells[label] = replace(cell, seeds=(*cell.seeds, run.seed))
    return cells


@dataclass
class Evaluator:
    """The cubic law on ``plant``, memoised: lane-change metrics for every reading pair,
    and the metrics of each circle cell per seed. ``runs`` counts the simulations,
    ``failed`` those that diverged (they have no metrics, so their objective is infinite)."""

    lane_change_base: dict[str, Any]
    cells: dict[str, CircleCell]
    plant: str
    runs: int = 0
    failed: int = 0
    _lane_changes: dict[tuple[str, float, float | None], dict[Readings, Metrics]] = field(
        default_factory=dict)
    _circles: dict[tuple[float, str], list[Metrics]] = field(default_factory=dict)

    def lane_change(self, case: LaneChangeCase) -> dict[Readings, Metrics]:
        key = (case.form, round(case.preview_m, 9),
               None if case.shift_m is None else round(case.shift_m, 9))
        if key not in self._lane_changes:
            scenario = scenario_from_dict(lane_change_data(self.lane_change_base, case),
                                          "calibration lane change", SCENARIO_DIR)
            frame = self._simulate(scenario, scenario.spec.seed)
            settings = settings_for(scenario)
            self._lane_changes[key] = {
                (y, t): {} if frame is None else
                compute_metrics(frame, replace(settings, y_e_max=y, t_s=t))
                for y in Y_E_READINGS for t in T_S_READINGS}
        return self._lane_changes[key]

    def circle_cell(self, preview_m: float, label: str) -> list[Metrics]:
        """The metrics of circle cell ``label`` at L = ``preview_m`` [m], one per seed
        (empty where the run diverged)."""
        key = (round(preview_m, 9), label)
        if key not in self._circles:
            cell = self.cells[label]
            data = copy.deepcopy(cell.data)
            data["control"]["preview_distance_m"] = preview_m
            scenario = scenario_from_dict(data, cell.source, Path(cell.source).parent)
            frames = [self._simulate(scenario, seed) for seed in cell.seeds]
            self._circles[key] = [{} if f is None else compute_metrics(f, settings_for(scenario))
                                  for f in frames]
        return self._circles[key]

    def circle(self, preview_m: float) -> float:
        """The nominal circle's y_e mean [m] at L = ``preview_m`` [m]."""
        return self.circle_cell(preview_m, NOMINAL)[0].get(CIRCLE_METRIC, math.nan)

    def _simulate(self, scenario: Scenario, seed: int) -> pd.DataFrame | None:
        """The run's time series; None if it diverged."""
        self.runs += 1
        try:
            return simulate(scenario, RunSetup(self.plant, "cubic", seed))
        except RunFailed:
            self.failed += 1
            return None


def lane_change_base() -> dict[str, Any]:
    """The data of scenarios/lane_change.toml, whose vehicle, speed and control the
    family's lane changes share."""
    return read_toml(Path(load_scenario("lane_change").source))


def evaluator_for(plant: str) -> Evaluator:
    """An evaluator on ``plant`` for the scenario ``lane_change`` and the circle cells."""
    return Evaluator(lane_change_base(), circle_cells(), plant)


def model_value(evaluator: Evaluator, number: PaperNumber, preview_m: float,
                lane: Metrics, noise_free_deg: float) -> tuple[float, float]:
    """The model's value of ``number`` at circle L = ``preview_m`` [m] (Table 1: from
    ``lane``), the mean over the cell's seeds, and its seed-to-seed SD. A noisy δ STD is
    combined in quadrature with ``noise_free_deg``, the paper's noise-free δ STD [deg]."""
    if number.table == "table1":
        return lane.get(number.metric, math.nan), 0.0
    values = np.array([m.get(number.metric, math.nan)
                       for m in evaluator.circle_cell(preview_m, number.cell)])
    if number.metric == DELTA_STD and is_noise_cell(number.cell):
        values = np.hypot(values, noise_free_deg)
    if number.ratio:
        values = values / evaluator.circle_cell(preview_m, NOMINAL)[0].get(number.metric,
                                                                           math.nan)
    spread = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return float(np.mean(values)), spread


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


# --- fits -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Evidence:
    """The numbers fitted and the relative model tolerance rho [-]."""

    numbers: list[PaperNumber]
    tolerance: float = TOLERANCE

    @property
    def noise_free_deg(self) -> float:
        """The paper's nominal circle δ STD [deg] (0 without a circle row)."""
        return next((n.paper for n in self.numbers
                     if n.table == "circle" and n.metric == DELTA_STD), 0.0)

    def scores(self, evaluator: Evaluator, tables: tuple[str, ...], preview_m: float,
               lane: Metrics) -> list[Score]:
        """The numbers of ``tables`` against the model at circle L = ``preview_m`` [m] and
        the lane change's metrics ``lane``."""
        out = []
        for n in self.numbers:
            if n.table in tables:
                value, spread = model_value(evaluator, n, preview_m, lane, self.noise_free_deg)
                out.append(Score(n, value, spread, sigma(n, spread, self.tolerance)))
        return out


@dataclass(frozen=True)
class Candidate:
    """The best lane change for one discrete choice, at rounded lengths; ``objective`` is
    the chi^2 of its Table 1 scores."""

    case: LaneChangeCase
    readings: Readings
    objective: float
    metrics: Metrics
    scores: list[Score]


@dataclass(frozen=True)
class GroupFit:
    """One L [m] for ``tables``; with Table 1 also its lane change (``case``, ``readings``)."""

    tables: tuple[str, ...]
    preview_m: float
    case: LaneChangeCase | None
    readings: Readings | None
    scores: list[Score]

    @property
    def lengths(self) -> int:
        """Fitted lengths: L, and the shift length of a shift."""
        return 1 + int(self.case is not None and self.case.shift_m is not None)


@dataclass(frozen=True)
class HypothesisFit:
    """A hypothesis of ``HYPOTHESES`` fitted (or the scenarios' settings scored)."""

    name: str
    groups: list[GroupFit]

    @property
    def scores(self) -> list[Score]:
        return [s for g in self.groups for s in g.scores]

    @property
    def lengths(self) -> int:
        return sum(g.lengths for g in self.groups)

    @property
    def evaluable(self) -> int:
        return sum(s.number.evaluable for s in self.scores)

    @property
    def dof(self) -> int:
        """Degrees of freedom: evaluable numbers less fitted lengths (at least 1)."""
        return max(self.evaluable - self.lengths, 1)

    @property
    def chi_square(self) -> float:
        return chi_square(self.scores)

    def p_value(self, scores: list[Score] | None = None) -> float:
        """P(chi^2 >= the fit's) with ``dof`` degrees of freedom [-]."""
        return float(chi2.sf(chi_square(self.scores if scores is None else scores), self.dof))

    @property
    def supported(self) -> bool:
        return self.p_value() >= SIGNIFICANCE

    def critical_tolerance(self, largest: float = 10.0) -> float:
        """The smallest tolerance rho [-] at which the fitted values pass (inf: none up to
        ``largest``), found by bisection to 1e-4."""
        def passes(tolerance: float) -> bool:
            return self.p_value([s.rescored(tolerance) for s in self.scores]) >= SIGNIFICANCE

        if not passes(largest):
            return math.inf
        low, high = 0.0, largest
        while high - low > 1e-4:
            mid = 0.5 * (low + high)
            low, high = (low, mid) if passes(mid) else (mid, high)
        return high

    @property
    def worst(self) -> Score:
        """The evaluable score of largest |z|."""
        return max((s for s in self.scores if s.number.evaluable), key=lambda s: abs(s.z))


def fit_lane_change(evaluator: Evaluator, evidence: Evidence, space: SearchSpace,
                    form: str, readings: Readings) -> Candidate:
    """The best L (and shift length) of one form and reading pair against Table 1."""

    def table1_scores(case: LaneChangeCase) -> list[Score]:
        return evidence.scores(evaluator, ("table1",), case.preview_m,
                               evaluator.lane_change(case)[readings])

    axes, bounds = _axes(form, space)
    x = minimise(lambda p: chi_square(table1_scores(_continuous_case(form, p))), axes, bounds,
                 space.refine_evals)
    case = _case(form, x)
    scores = table1_scores(case)
    return Candidate(case, readings, chi_square(scores), evaluator.lane_change(case)[readings],
                     scores)


def lane_change_group(best: Candidate) -> GroupFit:
    """Table 1 alone, at ``best``'s fit."""
    return GroupFit(("table1",), best.case.preview_m, best.case, best.readings, best.scores)


def fit_group(evaluator: Evaluator, evidence: Evidence, space: SearchSpace,
              tables: tuple[str, ...], best: Candidate | None = None) -> GroupFit:
    """One L for ``tables``. Table 1 alone: ``best``'s fit. Table 1 with circle tables:
    ``best``'s form and readings, L minimising the circle chi^2 plus the Table 1 chi^2 of
    the best shift length at that L (a grid of the shift length, then a pattern search)."""
    lane_best = best if "table1" in tables else None
    if "table1" in tables and lane_best is None:
        raise LkbenchError("calibrate: a group with Table 1 needs its lane-change fit")
    if tables == ("table1",) and lane_best is not None:
        return lane_change_group(lane_best)
    circle_tables = tuple(t for t in tables if t != "table1")

    @functools.cache
    def lane_change(preview_m: float) -> LaneChangeCase | None:
        if lane_best is None:
            return None
        if lane_best.case.form == "step":
            return LaneChangeCase("step", preview_m)

        def at(shift: np.ndarray) -> float:
            case = LaneChangeCase("shift", preview_m, float(shift[0]))
            lane = evaluator.lane_change(case)[lane_best.readings]
            return chi_square(evidence.scores(evaluator, ("table1",), preview_m, lane))

        shift = minimise(at, [axis(space.shift_m, space.shift_step_m)], [space.shift_m],
                         space.circle_refine_evals)
        return LaneChangeCase("shift", preview_m, _rounded(float(shift[0])))

    def group_scores(preview_m: float) -> list[Score]:
        case = lane_change(preview_m)
        scores = evidence.scores(evaluator, circle_tables, preview_m, {})
        if case is None or lane_best is None:
            return scores
        lane = evaluator.lane_change(case)[lane_best.readings]
        return evidence.scores(evaluator, ("table1",), preview_m, lane) + scores

    x = minimise(lambda p: chi_square(group_scores(_rounded(float(p[0])))),
                 [axis(space.preview_m, space.circle_step_m)], [space.preview_m],
                 space.circle_refine_evals)
    preview = _rounded(float(x[0]))
    case = lane_change(preview)
    return GroupFit(tables, preview, case, lane_best.readings if lane_best else None,
                    group_scores(preview))


def scored_settings(evaluator: Evaluator, evidence: Evidence, best: Candidate,
                    circle: GroupFit) -> HypothesisFit:
    """The scenarios' settings (``best``'s lane change, ``circle``'s L) on every number."""
    circle_tables = HYPOTHESES["per_scenario"][1]
    return HypothesisFit("scenarios", [
        lane_change_group(best),
        GroupFit(circle_tables, circle.preview_m, None, None,
                 evidence.scores(evaluator, circle_tables, circle.preview_m, {}))])


@dataclass(frozen=True)
class Calibration:
    """The fit: the winning lane change, every candidate, the circle's L (its y_e mean),
    the hypotheses (and the scenarios' settings scored), and the lane change at the
    fitted setting read by the paper's words (``by_words``: metric -> value)."""

    plant: str
    evidence: Evidence
    best: Candidate
    candidates: list[Candidate]
    circle: GroupFit
    hypotheses: list[HypothesisFit]
    settings: HypothesisFit
    by_words: Metrics
    runs: int
    failed_runs: int

    @property
    def verdict(self) -> HypothesisFit | None:
        return verdict(self.hypotheses)

    @property
    def words_candidate(self) -> Candidate | None:
        """The best candidate whose readings are the paper's words (None if not searched)."""
        matching = [c for c in self.candidates if c.readings == WORD_READINGS]
        return min(matching, key=lambda c: c.objective) if matching else None


def verdict(hypotheses: list[HypothesisFit]) -> HypothesisFit | None:
    """The hypothesis the evidence supports; None if none is. From the supported one with
    fewest fitted lengths, a supported one with more is taken when its extra lengths lower
    chi^2 by more than chance would (the chi^2 quantile ``1 - SIGNIFICANCE`` with as many
    degrees of freedom as extra lengths: a likelihood-ratio test)."""
    chosen: HypothesisFit | None = None
    for fit in sorted(hypotheses, key=lambda h: h.lengths):
        if not fit.supported:
            continue
        extra = fit.lengths - chosen.lengths if chosen else 0
        if chosen is None or (extra > 0 and chosen.chi_square - fit.chi_square
                              > chi2.ppf(1.0 - SIGNIFICANCE, extra)):
            chosen = fit
    return chosen


def word_reading(readings: Readings, metric: str) -> Readings:
    """``readings`` with ``metric``'s replaced by the one the paper's word names."""
    word = PAPER_WORDS[metric][1]
    return (word, readings[1]) if metric == "y_e_max_m" else (readings[0], word)


def calibrate(plant: str = "single_track", space: SearchSpace | None = None,
              numbers: list[PaperNumber] | None = None,
              tolerance: float = TOLERANCE) -> Calibration:
    """Fit the open settings to the paper's cubic numbers (``numbers``: default
    ``paper_numbers()``; synthetic ones for tests) on ``plant``."""
    space = space or SearchSpace()
    evidence = Evidence(numbers if numbers is not None else paper_numbers(), tolerance)
    evaluator = evaluator_for(plant)
    candidates = [fit_lane_change(evaluator, evidence, space, form, (y, t))
                  for form in space.forms for y in space.y_e_readings for t in space.t_s_readings]
    best = min(candidates, key=lambda c: c.objective)
    circle = fit_group(evaluator, evidence, space, ("circle",))
    hypotheses = [HypothesisFit(name, [fit_group(evaluator, evidence, space, tables, best)
                                       for tables in groups])
                  for name, groups in HYPOTHESES.items()]
    by_words = {m: evaluator.lane_change(best.case)[word_reading(best.readings, m)].get(
        m, math.nan) for m in PAPER_WORDS}
    settings = scored_settings(evaluator, evidence, best, circle)
    return Calibration(plant, evidence, best, candidates, circle, hypotheses, settings,
                       by_words, evaluator.runs, evaluator.failed)


# --- tables -----------------------------------------------------------------------------

def _lengths(fit: HypothesisFit) -> str:
    """The hypothesis' L per group [m], "; "-separated."""
    return "; ".join(f"{g.preview_m:g}" for g in fit.groups)


def hypothesis_rows(fit: HypothesisFit) -> list[tuple[str, str, object, None, None]]:
    """calibration.csv rows of one hypothesis (kind ``hypothesis``)."""
    worst = fit.worst
    values: dict[str, object] = {
        "preview_distance_m": _lengths(fit), "chi_square": fit.chi_square,
        "evaluable_numbers": fit.evaluable, "fitted_lengths": fit.lengths, "dof": fit.dof,
        "p_value": fit.p_value(), "supported": fit.supported,
        "critical_tolerance": fit.critical_tolerance(), "worst": worst.number.key,
        "worst_z": worst.z}
    return [(f"hypothesis.{fit.name}.{k}", "hypothesis", v, None, None)
            for k, v in values.items()]


def calibration_table(cal: Calibration) -> pd.DataFrame:
    """calibration.csv: rows (item, kind, value, paper, residual); kind is ``setting`` (the
    scenarios' settings and the rule), ``metric`` (value = the model's), ``objective``
    (chi^2), ``hypothesis`` (per hypothesis; ``verdict``: the supported one, or none)."""
    best, circle = cal.best, cal.circle
    rows: list[tuple[str, str, object, float | None, float | None]] = [
        ("plant", "setting", cal.plant, None, None),
        ("lane_change.form", "setting", best.case.form, None, None),
        ("lane_change.shift_length_m", "setting", best.case.shift_m, None, None),
        ("lane_change.preview_distance_m", "setting", best.case.preview_m, None, None),
        ("lane_change.metrics.y_e_max", "setting", best.readings[0], None, None),
        ("lane_change.metrics.t_s", "setting", best.readings[1], None, None),
        ("circle_300.preview_distance_m", "setting", circle.preview_m, None, None),
        ("rule.tolerance", "setting", cal.evidence.tolerance, None, None),
        ("rule.significance", "setting", SIGNIFICANCE, None, None),
    ]
    rows += [(f"table1.{s.number.metric}", "metric", s.model, s.number.paper, s.residual)
             for s in best.scores]
    rows += [(f"circle.{s.number.metric}", "metric", s.model, s.number.paper, s.residual)
             for s in circle.scores if s.number.evaluable]
    rows += [("objective.table1", "objective", best.objective, None, None),
             ("objective.circle", "objective", chi_square(circle.scores), None, None)]
    for fit in [*cal.hypotheses, cal.settings]:
        rows += hypothesis_rows(fit)
    verdict = cal.verdict
    rows += [("verdict", "hypothesis", verdict.name if verdict else "none", None, None),
             ("runs", "objective", cal.runs, None, None),
             ("failed_runs", "objective", cal.failed_runs, None, None)]
    return pd.DataFrame(rows, columns=["item", "kind", "value", "paper", "residual"])


def evidence_table(cal: Calibration) -> pd.DataFrame:
    """calibration_evidence.csv: every number under every hypothesis (and the scenarios'
    settings): its group's L [m], paper value and half unit, model value, seed SD, sigma,
    z and relative residual."""
    rows = []
    for fit in [*cal.hypotheses, cal.settings]:
        for group in fit.groups:
            for s in group.scores:
                n = s.number
                rows.append({
                    "hypothesis": fit.name, "group": "+".join(group.tables),
                    "preview_distance_m": group.preview_m, "number": n.key, "table": n.table,
                    "cell": n.cell, "metric": n.metric, "ratio": n.ratio,
                    "evaluable": n.evaluable, "paper": n.paper, "half_unit": n.half_unit,
                    "model": s.model, "seed_sd": s.seed_sd, "sigma": s.sigma, "z": s.z,
                    "residual": s.residual})  # fmt: skip
    return pd.DataFrame(rows)


def candidates_table(cal: Calibration) -> pd.DataFrame:
    """calibration_candidates.csv: the best lane change of every discrete choice."""
    rows = []
    for c in sorted(cal.candidates, key=lambda c: c.objective):
        rows.append({"form": c.case.form, "y_e_max": c.readings[0], "t_s": c.readings[1],
                     "preview_distance_m": c.case.preview_m, "shift_length_m": c.case.shift_m,
                     "objective": c.objective, "max_abs_z": max(abs(s.z) for s in c.scores),
                     **{f"r_{s.number.metric}": s.residual for s in c.scores}})
    return pd.DataFrame(rows)


def readings_table(cal: Calibration) -> pd.DataFrame:
    """calibration_readings.csv: per metric the paper's word and the reading it names, the
    fitted reading, the paper's value, the model's under the fitted reading, the same run
    read by the word, and the best fit under the words' readings (its value, lengths [m]
    and Table 1 chi^2)."""
    words = cal.words_candidate
    paper = {s.number.metric: s.number.paper for s in cal.best.scores}
    rows = []
    for metric, (word, reading) in PAPER_WORDS.items():
        fitted = cal.best.readings[0 if metric == "y_e_max_m" else 1]
        rows.append({
            "metric": metric, "paper_word": word, "word_reading": reading,
            "fitted_reading": fitted, "agrees": fitted == reading, "paper": paper[metric],
            "fitted": cal.best.metrics.get(metric, math.nan),
            "fitted_run_by_word": cal.by_words[metric],
            "words_fit": words.metrics.get(metric, math.nan) if words else math.nan,
            "words_fit_case": _case_text(words.case) if words else "",
            "words_fit_chi_square": words.objective if words else math.nan,
            "fitted_chi_square": cal.best.objective})  # fmt: skip
    return pd.DataFrame(rows)


def _case_text(case: LaneChangeCase) -> str:
    shift = "" if case.shift_m is None else f", S = {case.shift_m:g} m"
    return f"{case.form}, L = {case.preview_m:g} m{shift}"


CALIBRATION_FILES = ("calibration.csv", "calibration_candidates.csv",
                     "calibration_evidence.csv", "calibration_readings.csv")
"""What ``write_calibration`` writes into OUT/tables."""


def write_calibration(cal: Calibration, out_dir: Path) -> list[Path]:
    """Write OUT/tables/``CALIBRATION_FILES``; their paths."""
    folder = out_dir / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / name for name in CALIBRATION_FILES]
    tables = (calibration_table(cal), candidates_table(cal), evidence_table(cal),
              readings_table(cal))
    for path, table in zip(paths, tables, strict=True):
        table.to_csv(path, index=False, float_format="%.6g")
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
