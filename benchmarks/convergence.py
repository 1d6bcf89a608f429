"""Numerical error of every reported metric (a script, not a test):

    python benchmarks/convergence.py [--workers N] [--out DIR] [--only TABLE ...]
                                     [--markdown FILE] [--tolerances FILE] [--rerun]
                                     [--round-off-only]

Regenerates the tables of ``lkbench reproduce`` (Tables 1-4, the controller designs, the
J-turn, the standard manoeuvres) once per setting, each through ``--set`` overrides in its
own folder of ``--out`` (runs are cached there, so an interrupted study resumes):

- ``default``: the plant's defaults (timestep dt = 1 ms, implicitfast, dense Jacobian);
- ``dt/2``, ``dt/4``: the default integrator at half and a quarter of the step;
- ``rk4``: MuJoCo's fourth-order Runge-Kutta at dt (an independent, higher-order method),
  on the tables of ``RK4_TABLES`` (Tables 3 and 4 repeat Table 2's runs with other masses,
  stiffnesses and noise: 66 of the 78 runs, at four times the cost);
- ``sparse``: the sparse constraint Jacobian at dt -- the same discretisation through other
  linear algebra;
- ``nudged``: the paper scenarios' speed changed by ``NUDGE`` (1e-9), which reaches the
  controller designs as well as the plant.

The last two differ from ``default`` by round-off only: their spread is what another
machine or library build gives (``ROUND_OFF_SETTINGS``: the golden tolerances), not a
discretisation error.

The converged reference of each metric is the Richardson extrapolation of the first-order
integrator, 2 v(dt/4) - v(dt/2); the ``rk4`` column checks it. Each setting is printed as
its change against the reference, relative (%) and absolute. A metric passes when the
default is within 0.5 % of the reference or within the metric's absolute floor
(``FLOORS``, by unit) -- for a mean over noise seeds (Table 4) the floor is also its
statistical resolution, two standard errors of the mean over the seeds; the seeds' spread
itself (``*_sd``) is listed but not judged, and so is a metric reported rounded
(``ROUNDED``), whose unrounded twin is judged. The table lists every metric that does not
pass. Each setting's values are kept in its folder (``rows.json``): ``--rerun`` recomputes.

``--round-off-only`` computes only ``default`` and the round-off settings (a third of the
work) and writes the tolerances, not the error table.

``--tolerances FILE`` writes the golden tolerances that ``lkbench check`` reads
(``lkbench.study.golden.derive_tolerances``) from the round-off settings' spread. The
designs are computed for it but not judged (``UNJUDGED_TABLES``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lkbench.study.golden import Rows, derive_tolerances, row_values, write_tolerances
from lkbench.study.reproduce import TABLES, reproduce
from lkbench.vehicle.multibody import MultibodyOptions

DEFAULT_STEP = MultibodyOptions().timestep_s
PAPER_SPEED_M_S = 22.0
"""The speed of the paper's lane change and circle (scenarios/lane_change.toml, circle_300)."""
NUDGE = 1e-9
"""Relative change of the ``nudged`` setting's speed: far below anything physical, at the
level of another machine's round-off in the inputs."""


def multibody(**options: Any) -> list[str]:
    """``--set`` overrides of the multi-body plant's options."""
    return [f"plants.multibody.{key}={json.dumps(value)}" for key, value in options.items()]


SETTINGS: dict[str, list[str]] = {
    "default": [],
    "sparse": multibody(jacobian="sparse"),
    "nudged": [f"speed_m_s={PAPER_SPEED_M_S * (1.0 + NUDGE)!r}"],
    "dt/2": multibody(timestep_s=DEFAULT_STEP / 2),
    "rk4": multibody(integrator="rk4"),
    "dt/4": multibody(timestep_s=DEFAULT_STEP / 4),
}
"""Each setting's ``--set`` overrides (module docstring)."""
ROUND_OFF_SETTINGS = ("sparse", "nudged")
"""The settings that differ from ``default`` only by round-off: the golden tolerances."""
RK4_TABLES = ("table1", "table2", "jturn", "maneuvers")
RELATIVE_TARGET = 0.005
FLOORS = {
    "_deg_s": 0.008, "_deg_g": 0.008, "_m_s2": 0.003, "_deg": 0.001, "_m": 0.005,
    "_s": 0.01, "_pct": 0.01, "_g": 0.001,
}
"""Absolute floor by unit suffix (longest match first): a metric near zero passes within it.
deg/s and m/s^2 as the claims' floors (lkbench.study.claims.FLOORS); deg: 0.001 deg of
road-wheel angle, a twentieth of a steering-wheel angle sensor's 0.1 deg; m: 5 mm, half the
smaller sensor noise of the paper (+-0.01 m) and 1/700 of a lane; s: one control or sample
period (times are read off at samples); pct: 0.01 percentage points."""
UNJUDGED_TABLES = ("design",)
"""Computed (the golden tolerances cover them) but not judged: the controller designs do not
depend on the plant's numerics."""
ROUNDED = {"delta_0_3g_deg": "delta_0_3g_fit_deg"}
"""Metrics a standard reports rounded (FMVSS 126: delta at 0.3 g to 0.1 deg) -> their
unrounded twin. A rounded value moves by a whole step when the error crosses a rounding
boundary, and a Richardson limit of rounded values is uncertain by 1.5 steps, so it is
shown, not judged: its twin is."""


def floor_of(metric: str) -> float:
    for suffix in sorted(FLOORS, key=len, reverse=True):
        if metric.endswith(suffix):
            return FLOORS[suffix]
    return 0.0


def study(setting: str, out: Path, workers: int, only: tuple[str, ...], rerun: bool) -> Rows:
    overrides = SETTINGS[setting]
    folder = out / setting.replace("/", "_")
    kept = folder / "rows.json"
    if kept.exists() and not rerun:
        return {tuple(key): value for key, value in json.loads(kept.read_text())}
    start = time.perf_counter()
    tables = tuple(t for t in only if setting != "rk4" or t in RK4_TABLES)
    outcome = reproduce(folder / "cache", folder / "results", workers, overrides or None,
                        only=tables)
    print(f"  {setting}: {time.perf_counter() - start:.0f} s", flush=True)
    values = row_values(outcome.tables)
    kept.write_text(json.dumps([[list(key), value] for key, value in values.items()]))
    return values


def statistical_floor(rows: Rows, key: tuple[str, str, str]) -> float:
    """Two standard errors of a mean over seeds (its row's ``*_sd`` and ``seeds``), else 0."""
    table, row, metric = key
    spread, seeds = rows.get((table, row, f"{metric}_sd")), rows.get((table, row, "seeds"))
    if spread is None or not seeds or seeds < 2:
        return 0.0
    return 2.0 * spread / math.sqrt(seeds)


def _percent(value: float, reference: float) -> float:
    return 100.0 * (value - reference) / abs(reference) if reference else math.inf * (
        value != reference)


@dataclass(frozen=True)
class Cell:
    """One metric of one row: its value per setting, the reference and the default's error."""

    key: tuple[str, str, str]
    values: dict[str, float]
    reference: float
    floor: float

    @property
    def error(self) -> float:
        return abs(self.values["default"] - self.reference)

    @property
    def judged(self) -> bool:
        """A seeds' spread (``*_sd``), the seed count and a rounded metric (``ROUNDED``)
        are shown, not judged."""
        table, _, metric = self.key
        return not (metric.endswith("_sd") or metric == "seeds" or metric in ROUNDED
                    or table in UNJUDGED_TABLES)

    @property
    def passes(self) -> bool:
        return self.error <= max(RELATIVE_TARGET * abs(self.reference), self.floor)


def cells(values: dict[str, Rows]) -> list[Cell]:
    """Every cell with a finite value in each setting that has it (default, dt/2, dt/4 at
    least), against its Richardson reference."""
    found = []
    for key in values["dt/4"]:
        present = {s: rows[key] for s, rows in values.items() if key in rows}
        if not {"default", "dt/2", "dt/4"} <= present.keys() or any(
                v is None or not math.isfinite(v) for v in present.values()):
            continue
        finite = {s: float(v) for s, v in present.items() if v is not None}
        floor = max(floor_of(key[2]), statistical_floor(values["default"], key))
        found.append(Cell(key, finite, 2.0 * finite["dt/4"] - finite["dt/2"], floor))
    return found


def detail(found: list[Cell], names: list[str]) -> list[str]:
    """Every cell: its reference and each setting's change against it."""
    lines = ["| table | row | metric | reference | " + " | ".join(names) + " |",
             "|---|---|---|---:|" + "---:|" * len(names)]
    for cell in found:
        shown = [f"{_percent(cell.values[s], cell.reference):+.3f} % "
                 f"({cell.values[s] - cell.reference:+.2g})" if s in cell.values else ""
                 for s in names]
        table, row, metric = cell.key
        lines.append(f"| {table} | {row} | {metric} | {cell.reference:.6g} | "
                     + " | ".join(shown) + " |")
    return lines


def summary(found: list[Cell]) -> list[str]:
    """The judged cells by (table, metric): the default's largest error, relative and
    absolute, RK4's largest distance from the reference, and how many cells fail; the
    manoeuvre metrics that all pass share one line."""
    groups: dict[tuple[str, str], list[Cell]] = {}
    for cell in found:
        if cell.judged:
            groups.setdefault((cell.key[0], cell.key[2]), []).append(cell)

    def relative(cell: Cell, setting: str) -> float:
        return abs(_percent(cell.values[setting], cell.reference))

    def line(table: str, metric: str, group: list[Cell]) -> str:
        rk4 = [relative(c, "rk4") for c in group if "rk4" in c.values]
        return (f"| {table} | {metric} | {len(group)} | "
                f"{max(relative(c, 'default') for c in group):.3g} % | "
                f"{max(c.error for c in group):.2g} | "
                f"{f'{max(rk4):.2g} %' if rk4 else ''} | "
                f"{sum(not c.passes for c in group)} |")

    lines = ["| table | metric | cells | largest error, relative | largest error, absolute "
             "| RK4 vs reference | outside 0.5 % and floor |",
             "|---|---|---:|---:|---:|---:|---:|"]
    passing = []
    for (table, metric), group in sorted(groups.items()):
        if table == "maneuvers" and all(c.passes for c in group):
            passing += group
        else:
            lines.append(line(table, metric, group))
    if passing:
        metrics = len({c.key[2] for c in passing})
        lines.append(f"| maneuvers | {metrics} other metrics | {len(passing)} | ≤ "
                     f"{max(relative(c, 'default') for c in passing):.2g} % | | | 0 |")
    return lines


def report(values: dict[str, Rows]) -> list[str]:
    """The summary, the list of the metrics that do not pass, and every cell."""
    found = cells(values)
    judged = [c for c in found if c.judged]
    failing = [c for c in judged if not c.passes]
    lines = [*summary(found), "",
             f"{len(judged)} metrics judged; {len(failing)} outside 0.5 % and their floor:"]
    lines += [f"- {': '.join(c.key)}: default {c.values['default']:.6g}, reference "
              f"{c.reference:.6g} (floor {c.floor:.3g})" for c in failing] or ["- none"]
    return [*lines, "", *detail(found, [s for s in SETTINGS if s in values])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs") / "convergence")
    parser.add_argument("--only", nargs="*", default=list(TABLES))
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    parser.add_argument("--tolerances", type=Path, help="write the golden tolerances here")
    parser.add_argument("--rerun", action="store_true", help="recompute every setting")
    parser.add_argument("--round-off-only", action="store_true",
                        help="only default and the round-off settings: the tolerances")
    args = parser.parse_args()
    only = tuple(args.only)
    settings = ("default", *ROUND_OFF_SETTINGS) if args.round_off_only else tuple(SETTINGS)
    print(f"convergence study of {', '.join(only)}: settings {', '.join(settings)}", flush=True)
    values = {setting: study(setting, args.out, args.workers, only, args.rerun)
              for setting in settings}
    if not args.round_off_only:
        text = "\n".join(report(values))
        print(text)
        if args.markdown:
            args.markdown.write_text(text + "\n", encoding="utf-8")
    if args.tolerances:
        tolerances = derive_tolerances(values["default"],
                                       [values[s] for s in ROUND_OFF_SETTINGS])
        write_tolerances(tolerances, args.tolerances)
        print(f"wrote {args.tolerances}")


if __name__ == "__main__":
    main()
