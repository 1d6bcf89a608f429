"""Numerical error of every reported metric (a script, not a test):

    python benchmarks/convergence.py [--workers N] [--out DIR] [--only TABLE ...]
                                     [--setting NAME=KEY:VALUE,...] [--tolerances FILE]

Regenerates the tables of ``lkbench reproduce`` (Tables 1-4, the J-turn, the standard
manoeuvres; the controller designs do not depend on the plant's numerics) once per
numerical setting of the multi-body plant, each through ``--set plants.multibody.*`` in its
own folder of ``--out`` (runs are cached there, so an interrupted study resumes):

- ``default``: the plant's defaults (timestep dt = 1 ms, implicitfast, dense Jacobian);
- ``dt/2``, ``dt/4``: the default integrator at half and a quarter of the step;
- ``rk4``: MuJoCo's fourth-order Runge-Kutta at dt (an independent, higher-order method),
  on the tables of ``RK4_TABLES`` (Tables 3 and 4 repeat Table 2's runs with other masses,
  stiffnesses and noise: 66 of the 78 runs, at four times the cost);
- ``sparse``: the sparse constraint Jacobian at dt -- the same discretisation through other
  linear algebra: the spread between it and ``default`` is the round-off level of a metric
  (what another machine or library build gives), not a discretisation error.

The converged reference of each metric is the Richardson extrapolation of the first-order
integrator, 2 v(dt/4) - v(dt/2); the ``rk4`` column checks it. Each setting is printed as
its change against the reference, relative (%) and absolute. A metric passes when the
default is within 0.5 % of the reference or within the metric's absolute floor
(``FLOORS``, by unit); the table lists every metric that does not.

``--tolerances FILE`` writes the golden tolerances that ``lkbench check`` reads
(``lkbench.study.golden.derive_tolerances``) from the measured errors.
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
SETTINGS: dict[str, dict[str, Any]] = {
    "default": {},
    "sparse": {"jacobian": "sparse"},
    "dt/2": {"timestep_s": DEFAULT_STEP / 2},
    "rk4": {"integrator": "rk4"},
    "dt/4": {"timestep_s": DEFAULT_STEP / 4},
}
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
SKIPPED_TABLES = ("design",)


@dataclass(frozen=True)
class Cell:
    table: str
    row: str
    metric: str


def floor_of(metric: str) -> float:
    for suffix in sorted(FLOORS, key=len, reverse=True):
        if metric.endswith(suffix):
            return FLOORS[suffix]
    return 0.0


def study(setting: str, out: Path, workers: int, only: tuple[str, ...]) -> Rows:
    overrides = [f"plants.multibody.{k}={json.dumps(v)}" for k, v in SETTINGS[setting].items()]
    folder = out / setting.replace("/", "_")
    start = time.perf_counter()
    tables = tuple(t for t in only if setting != "rk4" or t in RK4_TABLES)
    outcome = reproduce(folder / "cache", folder / "results", workers, overrides or None,
                        only=tables)
    print(f"  {setting}: {time.perf_counter() - start:.0f} s", flush=True)
    return row_values(outcome.tables)


def _percent(value: float, reference: float) -> float:
    return 100.0 * (value - reference) / abs(reference) if reference else math.inf * (
        value != reference)


def report(values: dict[str, Rows]) -> tuple[list[str], dict[Cell, float]]:
    """Markdown lines, and the default's absolute error per cell."""
    half, quarter = values["dt/2"], values["dt/4"]
    names = [s for s in SETTINGS if s in values]
    lines = ["| table | row | metric | reference | " + " | ".join(names) + " |",
             "|---|---|---|---:|" + "---:|" * len(names)]
    errors: dict[Cell, float] = {}
    failing = []
    for key, fine in quarter.items():
        table, row, metric = key
        present = [s for s in names if key in values[s]]
        if key not in half or "default" not in present:
            continue
        if any(v is None or not math.isfinite(v) for v in (values[s][key] for s in present)):
            continue
        reference = 2.0 * fine - half[key]
        cell = Cell(table, row, metric)
        error = abs(values["default"][key] - reference)
        errors[cell] = error
        shown = [f"{_percent(values[s][key], reference):+.3f} % ({values[s][key] - reference:+.2g})"
                 if s in present else "" for s in names]
        lines.append(f"| {table} | {row} | {metric} | {reference:.6g} | " + " | ".join(shown)
                     + " |")
        if error > max(RELATIVE_TARGET * abs(reference), floor_of(metric)):
            failing.append(f"{table}: {row}: {metric}: default {values['default'][key]:.6g}, "
                           f"reference {reference:.6g} (floor {floor_of(metric):g})")
    lines += ["", f"{len(errors)} metrics; {len(failing)} outside 0.5 % and their floor:"]
    lines += [f"- {line}" for line in failing] or ["- none"]
    return lines, errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs") / "convergence")
    parser.add_argument("--only", nargs="*", default=[t for t in TABLES
                                                      if t not in SKIPPED_TABLES])
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    parser.add_argument("--tolerances", type=Path, help="write the golden tolerances here")
    args = parser.parse_args()
    only = tuple(args.only)
    print(f"convergence study of {', '.join(only)}: settings {', '.join(SETTINGS)}", flush=True)
    values = {setting: study(setting, args.out, args.workers, only) for setting in SETTINGS}
    lines, errors = report(values)
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text(text + "\n", encoding="utf-8")
    if args.tolerances:
        tolerances = derive_tolerances(values["default"], values["sparse"], errors)
        write_tolerances(tolerances, args.tolerances)
        print(f"wrote {args.tolerances}")


if __name__ == "__main__":
    main()
