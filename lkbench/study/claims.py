"""The paper's claims, judged against tables of the paper's shape with three outcomes.

Each claim is built from comparisons of two cells of one metric; a difference counts
only above the metric's noise floor (``FLOORS``). A claim is *reproduced*, *not
reproduced* or *not evaluable*, with a one-line reason naming the numbers compared.
``RULES`` states the rules; ``docs/results.md`` prints it with the floors table.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import Enum

import pandas as pd

from lkbench.control.heading_fit import NAME as HEADING_FIT_NAME
from lkbench.control.heading_fit import HeadingPaperFitOptions

PROPOSED, HEADING, CUBIC = "proposed_hinf", "heading_hinf", "cubic"
CONTROLLERS = (CUBIC, HEADING, PROPOSED)

Tables = dict[str, pd.DataFrame]
"""Table name (``table1`` … ``table4``) to its frame, shaped as ``lkbench.study.tables`` builds
them: a ``controller`` column, metric columns, and for Tables 3-4 a group column
(``perturbation`` / ``noise``) with a ``level`` label; optional ``status`` (Tables 1-2) and
``<metric>_sd`` with ``seeds`` (means over seeds, Table 4)."""


class Outcome(str, Enum):
    """The verdict on a claim or on one of its parts."""

    REPRODUCED = "reproduced"
    NOT_REPRODUCED = "not reproduced"
    NOT_EVALUABLE = "not evaluable"


@dataclass(frozen=True)
class Floor:
    """Smallest difference of a metric that counts.

    Two values a, b differ if |a − b| > ``absolute`` + ``relative``·max(|a|, |b|)
    (+ twice the standard error of the difference for means over seeds).
    """

    absolute: float
    relative: float
    unit: str
    why: str

    def between(self, a: Cell, b: Cell) -> float:
        larger = max(abs(a.value), abs(b.value))
        return self.absolute + self.relative * larger + 2.0 * math.hypot(a.sem, b.sem)


_PEAK = ("Relative 1 %: a peak read from samples at 100 Hz is low by up to (ω·Δt/2)²/2 of "
         "its value, at most 1 % for content up to 28 rad/s.")
FLOORS: dict[str, Floor] = {
    "delta_max_deg": Floor(1e-3, 0.01, "deg", "The absolute resolution of δ STD. " + _PEAK),
    "t_s_s": Floor(0.02, 0.01, "s", (
        "Each settling time is known to one control period (0.01 s at 100 Hz), so a "
        "difference of two is known to two periods; the paper prints t_s to 0.01 s.")),
    "y_e_max_m": Floor(1e-3, 0.01, "m", "The absolute resolution of y_e mean. " + _PEAK),
    "yaw_rate_max_deg_s": Floor(0.008, 0.01, "deg/s", (
        "The yaw rate the δ floor gives in steady neutral-steer cornering at 22 m/s, "
        "u·δ/l with l = 2.75 m (understeer gives less). " + _PEAK)),
    "a_y_max_m_s2": Floor(0.003, 0.01, "m/s²", (
        "u·γ of the γ floor at 22 m/s (22 m/s × 1.4e-4 rad/s). " + _PEAK)),
    "delta_std_deg": Floor(1e-3, 0.01, "deg", (
        "Noise-free circle runs give δ STD of 1.4e-6 to 5.8e-6 deg (the cubic rows), the tail "
        "of the entry transient and numerical noise (it shrinks as the window starts later): "
        "170 times below the floor; the paper's smallest δ STD, 0.0150 deg, is 15 times "
        "above it. A steady 0.001 deg moves a_y by 0.003 m/s². Relative 1 %: of 0.015 deg, "
        "the paper's last printed digit.")),
    "y_e_mean_m": Floor(1e-3, 0.01, "m", (
        "The paper reads the ≤ 0.2 mm shifts of Table 4 under position noise as robustness, "
        "i.e. no change; "
        "1 mm is ten times its printed resolution and far below lane-keeping significance "
        "(lane markings are 0.10-0.15 m wide). Relative 1 %: 0.4 mm of the paper's smallest "
        "offset (0.0357 m).")),
}
"""Noise floor per metric; ``why`` justifies each value (printed in docs/results.md)."""

NOISE_SHIFT_TOLERANCE_M = 0.01
"""Largest shift [m] of y_e mean under sensor noise that still reads as "robust": the
amplitude of the paper's smaller position noise; the paper calls its Table 4 robust with
shifts of up to 4.0 mm (heading, yaw ±2 deg)."""

MAGNITUDE_METRICS = frozenset({"y_e_mean_m"})
"""Compared by magnitude: the paper's values are all positive, and a controller that sits
inside the curve (negative outward-positive offset) must not win or lose by its sign."""

RULES = f"""\
A claim is judged by comparisons of two cells of one metric. A difference counts only
above the metric's noise floor: absolute + relative × the larger magnitude, plus twice the
standard error of the difference for means over seeds (Table 4). Outcomes:

- **reproduced**: every comparison the claim needs was made, and each holds.
- **not reproduced**: cells that have values contradict the claim: a "smallest"/"largest"
  controller is beaten by more than the floor or **tied** within it; a claimed trend is
  absent (first to last level within the floor: "no trend") or reversed between any two
  levels by more than the floor; a shift of y_e mean under noise exceeds its tolerance.
- **not evaluable**: nothing contradicts the claim, but a cell it needs has no value (a
  failed run, a run that never settled, a table without the metric), or every value of a
  claimed trend, or both cells of a "smallest"/"largest" comparison, lie below the
  absolute floor (the quantity is numerical noise there: the run lacks what the claim is
  about, rather than showing it change the wrong way or tie).

The relative part of a floor scales with the larger magnitude, so a change of a near-zero
value (a mean offset of a few millimetres) is judged against the absolute floor: a 0.1 mm
move of a 3.4 mm y_e mean is a tie, not a 3 % change.

A cell without a value (NaN, None, ±inf) never wins or loses: it makes only the parts that
need it not evaluable. A claim with several parts (controllers, rows) is not reproduced if
any part is, else not evaluable if any part is, else reproduced. Trends are read over the
levels in increasing order (nominal = 0). y_e mean is compared by magnitude |y_e mean|
(the paper's values are all positive; a controller inside the curve is not hidden by the
sign); a shift of y_e mean under noise is the signed difference, tolerance
{NOISE_SHIFT_TOLERANCE_M} m plus twice the standard error of the difference over the seeds.
Each claim cites its source: a sentence of the paper's text, or
"Table N" for an ordering the paper shows only by its numbers."""


@dataclass(frozen=True)
class Cell:
    """One table value; NaN if missing or non-finite. ``sem``: standard error of a mean
    over seeds (0 for one run); ``why``: what a missing value is (e.g. "failed run")."""

    value: float
    sem: float = 0.0
    why: str = "no value"

    @property
    def ok(self) -> bool:
        return math.isfinite(self.value)


@dataclass(frozen=True)
class Part:
    """The verdict on one part of a claim (one controller, one comparison, one row)."""

    outcome: Outcome
    reason: str


@dataclass(frozen=True)
class ClaimResult:
    """A judged claim: ``reason`` is its parts' reasons, contradicting parts first."""

    key: str
    text: str
    source: str
    outcome: Outcome
    reason: str
    parts: tuple[Part, ...]


def _name(metric: str) -> str:
    return f"|{metric}|" if metric in MAGNITUDE_METRICS else metric


def _num(value: float) -> str:
    return f"{value:.4g}"


def _cell(row: pd.Series, metric: str, magnitude: bool = True) -> Cell:
    """The cell of ``metric`` in ``row``; by magnitude for ``MAGNITUDE_METRICS``."""
    raw = row.get(metric)
    value = math.nan if raw is None or pd.isna(raw) else float(raw)
    if not math.isfinite(value):
        status = str(row.get("status", ""))
        return Cell(math.nan, why="failed run" if status.startswith("failed") else "no value")
    if magnitude and metric in MAGNITUDE_METRICS:
        value = abs(value)
    sd, seeds = row.get(f"{metric}_sd"), row.get("seeds")
    sem = 0.0
    if sd is not None and seeds is not None and pd.notna(sd) and pd.notna(seeds) and seeds > 1:
        sem = float(sd) / math.sqrt(float(seeds))
    return Cell(value, sem)


def _column(table: pd.DataFrame, metric: str, name: str) -> None:
    if metric not in table.columns:
        raise ValueError(f"{name} has no column {metric}")


def _by_controller(tables: Tables, name: str, metric: str) -> dict[str, Cell]:
    """One row per controller (Tables 1-2): metric cells by controller."""
    table = tables[name]
    _column(table, metric, name)
    if table["controller"].duplicated().any():
        raise ValueError(f"{name} has several rows for one controller")
    return {row["controller"]: _cell(row, metric) for _, row in table.iterrows()}


def _level(label: str) -> float:
    """Numeric value of a level label ("nominal" → 0, "+100 kg", "-20 %", "±1 deg")."""
    if label == "nominal":
        return 0.0
    match = re.search(r"[-+]?\d+(?:\.\d+)?", label.replace("±", ""))
    if match is None:
        raise ValueError(f"level {label!r} has no number")
    return float(match.group())


def _series(
    tables: Tables, name: str, group: str, value: str, controller: str, metric: str,
    magnitude: bool = True,
) -> list[tuple[str, Cell]]:
    """(level, cell) of one controller over one perturbation, in increasing level."""
    table = tables[name]
    _column(table, metric, name)
    rows = table[(table[group] == value) & (table["controller"] == controller)]
    if rows["level"].duplicated().any():
        raise ValueError(f"{name} has several rows for {value} {controller} at one level")
    pairs = [(str(row["level"]), _cell(row, metric, magnitude)) for _, row in rows.iterrows()]
    return sorted(pairs, key=lambda pair: _level(pair[0]))


def _direction(metric: str, a: Cell, b: Cell) -> int:
    """+1 if b > a beyond the floor, −1 if b < a beyond it, 0 within it (a tie)."""
    difference = b.value - a.value
    if abs(difference) <= FLOORS[metric].between(a, b):
        return 0
    return 1 if difference > 0 else -1


def _at_noise(metric: str, cells: Iterable[Cell]) -> bool:
    """Every cell lies below the metric's absolute floor: the quantity is numerical noise
    there (a δ STD of a noise-free steady turn, a sub-millimetre mean offset), so no
    comparison of these cells says anything about the claim."""
    return all(abs(cell.value) < FLOORS[metric].absolute for cell in cells)


def combine(parts: Iterable[Part]) -> Outcome:
    """Not reproduced if any part is, else not evaluable if any part is, else reproduced."""
    outcomes = {part.outcome for part in parts}
    for outcome in (Outcome.NOT_REPRODUCED, Outcome.NOT_EVALUABLE):
        if outcome in outcomes:
            return outcome
    return Outcome.REPRODUCED


def _pair(metric: str, who: str, mine: Cell, other: str, theirs: Cell, largest: bool,
          where: str = "") -> Part:
    """Whether ``who`` is smaller (larger) than ``other`` beyond the floor."""
    at = f" at {where}" if where else ""
    if not mine.ok or not theirs.ok:
        missing = ", ".join(f"{c} ({cell.why})" for c, cell in ((who, mine), (other, theirs))
                            if not cell.ok)
        return Part(Outcome.NOT_EVALUABLE, f"{_name(metric)}{at}: no value for {missing}")
    floor = FLOORS[metric]
    if _at_noise(metric, (mine, theirs)):
        return Part(Outcome.NOT_EVALUABLE, f"{_name(metric)}{at}: {who} {_num(mine.value)}, "
                    f"{other} {_num(theirs.value)} {floor.unit}: both below the noise floor "
                    f"{_num(floor.absolute)} {floor.unit}")
    unit = floor.unit
    step = _direction(metric, theirs, mine) * (1 if largest else -1)
    if step == 0:
        return Part(Outcome.NOT_REPRODUCED, f"{_name(metric)}{at}: tied, {who} "
                    f"{_num(mine.value)} ≈ {other} {_num(theirs.value)} {unit} "
                    f"(floor {_num(floor.between(mine, theirs))})")
    sign = ">" if (mine.value > theirs.value) else "<"
    outcome = Outcome.REPRODUCED if step > 0 else Outcome.NOT_REPRODUCED
    return Part(outcome, f"{_name(metric)}{at}: {who} {_num(mine.value)} {sign} {other} "
                f"{_num(theirs.value)} {unit}")


def extreme(tables: Tables, name: str, metric: str, who: str, largest: bool) -> list[Part]:
    """``who`` has the largest (smallest) ``metric`` of Table ``name`` among the paper's
    controllers: one part per rival (other controllers in the table do not take part)."""
    cells = _by_controller(tables, name, metric)
    absent = Cell(math.nan, why="no row")
    return [_pair(metric, who, cells.get(who, absent), other, cells.get(other, absent), largest)
            for other in CONTROLLERS if other != who]


def trend(tables: Tables, name: str, group: str, value: str, controller: str, metric: str,
          increasing: bool) -> Part:
    """A monotone trend of one controller's ``metric`` over the levels of one perturbation.

    Holds if the last level differs from the first beyond the floor in the claimed
    direction and no two levels go against it beyond the floor.
    """
    series = _series(tables, name, group, value, controller, metric)
    floor, sign = FLOORS[metric], 1 if increasing else -1
    known = [(level, cell) for level, cell in series if cell.ok]
    if len(series) < 2:
        return Part(Outcome.NOT_EVALUABLE, f"{controller} {value}: fewer than two levels")
    if not known:
        why = ", ".join(sorted({cell.why for _, cell in series}))
        return Part(Outcome.NOT_EVALUABLE, f"{controller} {_name(metric)}: no value at any "
                    f"of {len(series)} levels ({why})")
    shown = " → ".join(_num(c.value) if c.ok else "—" for _, c in series)
    head = f"{controller} {_name(metric)} {shown} {floor.unit}"
    if _at_noise(metric, [cell for _, cell in known]):
        return Part(Outcome.NOT_EVALUABLE, f"{head}: all below the noise floor "
                    f"{_num(floor.absolute)} {floor.unit}")
    against = [(abs(b.value - a.value) - floor.between(a, b), la, a, lb, b)
               for i, (la, a) in enumerate(known) for lb, b in known[i + 1:]
               if _direction(metric, a, b) == -sign]
    if against:
        _, la, a, lb, b = max(against, key=lambda item: item[0])
        moves = "falls" if increasing else "rises"
        return Part(Outcome.NOT_REPRODUCED, f"{head}: {moves} from {la} to {lb} "
                    f"({_num(a.value)} → {_num(b.value)}, floor {_num(floor.between(a, b))})")
    first, last = series[0][1], series[-1][1]
    if first.ok and last.ok and _direction(metric, first, last) != sign:
        return Part(Outcome.NOT_REPRODUCED, f"{head}: no trend (change "
                    f"{_num(last.value - first.value)}, floor {_num(floor.between(first, last))})")
    missing = [f"{level} ({cell.why})" for level, cell in series if not cell.ok]
    if missing:
        return Part(Outcome.NOT_EVALUABLE, f"{head}: no value at " + ", ".join(missing))
    return Part(Outcome.REPRODUCED, f"{head}: {'rises' if increasing else 'falls'}")


def _stiffness_trend(metric: str, increasing: bool) -> Callable[[Tables], list[Part]]:
    return lambda t: [trend(t, "table3", "perturbation", "cornering_stiffness", c, metric,
                            increasing) for c in CONTROLLERS]


def _mass_trend(controllers: tuple[str, ...], metric: str,
                increasing: bool) -> Callable[[Tables], list[Part]]:
    return lambda t: [trend(t, "table3", "perturbation", "mass", c, metric, increasing)
                      for c in controllers]


def smallest_offset_everywhere(tables: Tables) -> list[Part]:
    """The proposed controller has the smallest |y_e mean| at every row of Tables 3-4: one
    part per rival, summarising its rows."""
    rows: dict[str, list[Part]] = {other: [] for other in CONTROLLERS if other != PROPOSED}
    for name, group in (("table3", "perturbation"), ("table4", "noise")):
        table = tables[name]
        _column(table, "y_e_mean_m", name)
        for (g, level), block in table.groupby([group, "level"], sort=False):
            cells = {r["controller"]: _cell(r, "y_e_mean_m") for _, r in block.iterrows()}
            mine = cells.get(PROPOSED, Cell(math.nan, why="no row"))
            for other in rows:
                theirs = cells.get(other, Cell(math.nan, why="no row"))
                rows[other].append(_pair("y_e_mean_m", PROPOSED, mine, other, theirs,
                                         largest=False, where=f"{g} {level}"))
    return [_summary(other, parts) for other, parts in rows.items()]


def _summary(other: str, parts: list[Part]) -> Part:
    """One part for many rows against one rival: the rows that fail, counts of the rest."""
    failing = [p.reason for p in parts if p.outcome is Outcome.NOT_REPRODUCED]
    missing = sum(p.outcome is Outcome.NOT_EVALUABLE for p in parts)
    won = sum(p.outcome is Outcome.REPRODUCED for p in parts)
    counts = f"vs {other}: smaller in {won} of {len(parts)} rows"
    if missing:
        counts += f", no value in {missing}"
    return Part(combine(parts), "; ".join([counts, *failing]))


def noise_leaves_offset(tables: Tables) -> list[Part]:
    """Per controller: y_e mean shifts by at most ``NOISE_SHIFT_TOLERANCE_M`` (plus twice the
    standard error of the difference, for means over seeds) from its noise-free value at
    every noise level of Table 4 (signed shift)."""
    parts = []
    for controller in CONTROLLERS:
        shifts: list[tuple[float, str, float]] = []
        missing = []
        for kind in ("position", "yaw"):
            series = dict(_series(tables, "table4", "noise", kind, controller, "y_e_mean_m",
                                  magnitude=False))
            base = series.get("nominal", Cell(math.nan, why="no row"))
            for level, cell in series.items():
                if level == "nominal":
                    continue
                if cell.ok and base.ok:
                    shifts.append((abs(cell.value - base.value), f"{kind} {level}",
                                   2.0 * math.hypot(cell.sem, base.sem)))
                else:
                    missing.append(f"{kind} {level}")
        parts.append(_shift_part(controller, shifts, missing))
    return parts


def _shift_part(controller: str, shifts: list[tuple[float, str, float]],
                missing: list[str]) -> Part:
    """The part of one controller: the shift closest to (or furthest beyond) its tolerance
    decides."""
    if not shifts and missing:
        return Part(Outcome.NOT_EVALUABLE, f"{controller}: no value at any noise level")
    worst = max(shifts, key=lambda s: s[0] - s[2], default=None)
    if worst is None:
        return Part(Outcome.NOT_EVALUABLE, f"{controller}: no noise level")
    shift, level, spread = worst
    tolerance = NOISE_SHIFT_TOLERANCE_M + spread
    shown = (f"{controller} shift {_num(shift)} m at {level}, the closest to its tolerance "
             f"{_num(tolerance)} m ({NOISE_SHIFT_TOLERANCE_M} m + 2 SE)")
    if shift > tolerance:
        return Part(Outcome.NOT_REPRODUCED, shown.replace(", the closest to", " beyond"))
    if missing:
        return Part(Outcome.NOT_EVALUABLE, f"{controller} no value at " + ", ".join(missing)
                    + f" ({shown})")
    return Part(Outcome.REPRODUCED, shown)


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: our wording, its source in the paper, and its check."""

    key: str
    text: str
    source: str
    check: Callable[[Tables], list[Part]]


CLAIMS: tuple[Claim, ...] = (
    Claim("lane_change_settles_fastest",
          "Lane change: the proposed controller settles fastest (Table 1, t_s).",
          'Sec. 4.2: "the vehicle rapidly change reference lanes, as illustrated in Fig. 7"; '
          "Table 1 t_s",
          lambda t: extreme(t, "table1", "t_s_s", PROPOSED, largest=False)),
    Claim("lane_change_steers_most",
          "Lane change: the proposed controller steers most (Table 1, δ max).",
          'Sec. 4.2: "the steering input δ is larger than in the previous controller" (the '
          "heading-angle one, Sec. 3.3); Table 1 shows it larger than both",
          lambda t: extreme(t, "table1", "delta_max_deg", PROPOSED, largest=True)),
    Claim("lane_change_smallest_overshoot",
          "Lane change: the proposed controller has the smallest overshoot (Table 1, y_e max).",
          "Table 1 (Sec. 4.2 names overshoot as a tracking criterion, not a winner)",
          lambda t: extreme(t, "table1", "y_e_max_m", PROPOSED, largest=False)),
    Claim("lane_change_largest_yaw_rate_and_ay",
          "Lane change: the proposed controller has the largest yaw rate and lateral "
          "acceleration (Table 1, γ max, a_y max).",
          "Table 1 (Sec. 4.2 names them as handling criteria to balance, not a winner)",
          lambda t: [*extreme(t, "table1", "yaw_rate_max_deg_s", PROPOSED, largest=True),
                     *extreme(t, "table1", "a_y_max_m_s2", PROPOSED, largest=True)]),
    Claim("circle_smallest_offset",
          "Circular lane: the proposed controller has the smallest lateral offset "
          "(Table 2, |y_e mean|).",
          'Sec. 4.2: "In the lane tracking, the proposed controller has the smallest lateral '
          'offset y_e, as illustrated in Fig. 8."',
          lambda t: extreme(t, "table2", "y_e_mean_m", PROPOSED, largest=False)),
    Claim("mass_robust_offsets_shrink",
          "More mass: the lateral offsets of the two H∞ controllers shrink (|y_e mean| ↓; "
          "Table 3).",
          'Sec. 4.3: "As the mass of a vehicle is increased, the vehicle dynamics become '
          'slower so that the lateral offsets by the robust controllers are decreased."',
          _mass_trend((HEADING, PROPOSED), "y_e_mean_m", increasing=False)),
    Claim("mass_cubic_steers_more",
          "More mass: the cubic-curve controller steers more (δ STD ↑; Table 3) ...",
          'Sec. 4.3: "In the cubic curve method, the steering input is increased ..."',
          _mass_trend((CUBIC,), "delta_std_deg", increasing=True)),
    Claim("mass_cubic_offset_grows",
          "... and its lateral offset grows (|y_e mean| ↑; Table 3).",
          'Sec. 4.3: "... but the lateral offset is also increased."',
          _mass_trend((CUBIC,), "y_e_mean_m", increasing=True)),
    Claim("stiffness_steering_decreases",
          "Stiffer tires: every controller steers less (δ STD ↓; Table 3) ...",
          'Sec. 4.3: "With increasing stiffness, the steering inputs are decreased ..."',
          _stiffness_trend("delta_std_deg", increasing=False)),
    Claim("stiffness_offsets_grow",
          "... and every controller's lateral offset grows (|y_e mean| ↑; Table 3).",
          'Sec. 4.3: "... and lateral offsets are increased, as summarized in Table 3."',
          _stiffness_trend("y_e_mean_m", increasing=True)),
    Claim("noise_leaves_offset",
          f"Sensor noise shifts no controller's lateral offset by more than "
          f"{NOISE_SHIFT_TOLERANCE_M} m (Table 4).",
          'Sec. 4.3: "Table 4 ... reveals that all of the controllers are robust against the '
          'sensing noises."',
          noise_leaves_offset),
    Claim("yaw_noise_raises_steering",
          "Yaw noise raises the steering activity of every controller (δ STD ↑; Table 4).",
          "Table 4 (the text says only that all controllers are robust)",
          lambda t: [trend(t, "table4", "noise", "yaw", c, "delta_std_deg", increasing=True)
                     for c in CONTROLLERS]),
    Claim("smallest_offset_everywhere",
          "The proposed controller has the smallest |y_e mean| at every mass, "
          "cornering-stiffness and noise level (Tables 3-4).",
          'Sec. 5: "the lateral offset by the proposed algorithm is smaller than that in other '
          'look-ahead controllers despite the sensing noises and the perturbation in mass and '
          'cornering stiffness."',
          smallest_offset_everywhere),
)


HEADING_INSIDE = (
    "heading_hinf regulates the target heading β_e (the angle to the lane point at the "
    "preview point) to zero, so in a steady turn it points the car at that point and the "
    "CG runs inside the curve by (L²/2 − l_r·L)/R, with l_r the distance of the point on "
    "the vehicle axis whose velocity is tangent (≈ 0.5 m here): −2.22 m at L = 37 m, "
    "R = 300 m, as measured. Any design that regulates β_e ends there; the paper's "
    "+0.23 m cannot come from this measurement at this preview distance."
)

_FIT = HeadingPaperFitOptions()
HEADING_FIT = (
    f"A law without integral action behaves like the paper's heading column instead: "
    f"`{HEADING_FIT_NAME}`, δ = k·β_e through a first-order lag, k = {_FIT.gain:g} rad/rad "
    f"and ω = {_FIT.lag_rad_s:g} rad/s fitted to two of the paper's heading numbers (the "
    "nominal circle |y_e mean| and the ±1° yaw-noise δ STD). On the single-track plant it "
    "sits inside the curve by the paper's offset, added mass moves it outward through the "
    "lane centre between +300 and +400 kg (the paper's |y_e mean| falls, then rises from "
    "+400 to +500 kg), and its |y_e mean| grows with cornering stiffness, as the paper's "
    "does. It is a labelled reference controller, not the paper's design: its rows and "
    "the fit are in docs/controllers.md."
)

FINDINGS = (HEADING_INSIDE, HEADING_FIT)
"""Measured results beyond the claims that a reader of the tables should know."""

CLAIM_NOTES: dict[str, str] = {
    "lane_change_settles_fastest": (
        "t_s is read as the time until the CG first comes within the band of the new lane "
        "(the reading the calibration fits to the paper's cubic row, docs/model.md). The "
        "proposed design's one free parameter, its offset emphasis, is fitted to the paper's "
        "proposed row as a whole (docs/control.md); the paper's 1.29 s is not matched "
        "exactly."
    ),
    "lane_change_smallest_overshoot": (
        "The proposed design's offset emphasis is fitted to the paper's whole proposed row "
        "on the single-track plant (docs/control.md: its y_e max there is 15 % above the "
        "paper's); the multi-body car understeers more than its design model "
        "(docs/vehicle.md), and on it the proposed controller's largest tracking error on "
        "the shift comes out above the cubic law's. The H∞ rows are predictions here, not "
        "fits, apart from that one parameter."
    ),
    "mass_robust_offsets_shrink": (
        "proposed_hinf: its part holds. heading_hinf: it integrates β_e (W_βe(0) = 1e5), so "
        "in a steady turn its CG offset is pinned at −(L²/2 − l_r·L)/R whatever the mass "
        "(Other findings); a law without integral action gives the paper's falling heading "
        "offset (heading_paper_fit, docs/controllers.md). The paper's own numbers do not "
        "support the claim either (its heading offset rises from +400 to +500 kg)."
    ),
    "mass_cubic_steers_more": (
        "Without sensor noise the car corners steadily: the cubic law's δ STD is the tail "
        "of the entry transient, under the 0.001° floor. The paper's 0.015° cannot be a "
        "steady-state value of a noise-free loop; its model or window must have kept some "
        "oscillation."
    ),
    "stiffness_steering_decreases": (
        "Without sensor noise every controller steers steadily: the δ STD of all three is "
        "below the 0.001° floor, so the change is within the noise floor."
    ),
    "stiffness_offsets_grow": (
        "cubic: its offset falls with stiffness, as in the paper's own Table 3 (its text "
        "says the offsets increase). The two H∞ controllers' parts hold."
    ),
    "noise_leaves_offset": (
        "Yaw noise is uniform and zero-mean, so it moves a mean offset only through the "
        "nonlinear parts of the loop (the steering limits, the tires); with three seeds the "
        "standard error of a mean offset under ±2° of yaw noise is about 1–2 cm, so a "
        "shift is judged against it."
    ),
}
"""Why a claim is not reproduced or not evaluable, by claim key: the analysis of the
measured results."""

_ORDER = {Outcome.NOT_REPRODUCED: 0, Outcome.NOT_EVALUABLE: 1, Outcome.REPRODUCED: 2}


def evaluate_claims(tables: Tables) -> list[ClaimResult]:
    """Every claim of ``CLAIMS`` judged on ``tables``.

    A table or column the claim needs that is missing, or a malformed table, makes the
    claim not evaluable (the reason names it).
    """
    results = []
    for claim in CLAIMS:
        try:
            parts = tuple(sorted(claim.check(tables), key=lambda p: _ORDER[p.outcome]))
        except KeyError as exc:
            parts = (Part(Outcome.NOT_EVALUABLE, f"cannot be evaluated: no {exc.args[0]}"),)
        except ValueError as exc:
            parts = (Part(Outcome.NOT_EVALUABLE, f"cannot be evaluated: {exc}"),)
        reason = "; ".join(part.reason for part in parts)
        results.append(ClaimResult(claim.key, claim.text, claim.source, combine(parts),
                                   reason, parts))
    return results
