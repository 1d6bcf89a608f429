"""Golden metrics: the regenerated tables compared with committed ones, per metric.

Rows are matched on their identity columns (controller, perturbation/noise, level, ...;
a long table such as the manoeuvres' names its metric in a ``metric`` column, which then
picks the tolerance of its ``value``);
every other column is a metric. A missing or extra row or metric is a failure, and so is
a value outside the metric's tolerance |new - golden| <= abs + rel*|golden|. NaN
(undefined, e.g. a settling time that never settles) equals only NaN.

Tolerances (``tolerances.json`` next to the golden file, written by
``benchmarks/convergence.py``) cover what varies between correct runs of the same code --
round-off, another machine's libraries -- measured as the largest spread of two runs that
differ from the default by round-off only: the sparse instead of the dense constraint
Jacobian (one discretisation, two linear-algebra paths), and the scenarios' speed nudged
by 1e-9 (which reaches the controller designs: their semidefinite programs are badly
conditioned, and a change of the inputs at the 1e-7 level moves a controller's gains by
0.6 %). Per cell, rel = ``SAFETY`` x its relative spread, or, for a cell at the noise
level (``NOISE_RATIO``: a value that moves by more than a tenth of itself is numerical
noise, e.g. the delta STD of a noise-free circle run), abs = ``SAFETY`` x its absolute
spread; never below ``REL_TOL`` and ``DEFAULT_ABS_TOL``. The discretisation error
(docs/model.md) is systematic, the same on every machine, and so not part of a check's tolerance.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from lkbench.errors import LkbenchError
from lkbench.outputs import write_text

IDENTITY_COLUMNS = ("controller", "perturbation", "noise", "level", "case", "maneuver", "model",
                    "metric")
REL_TOL = 1e-5
SAFETY = 10.0
NOISE_RATIO = 0.1
SAMPLED_TIME_SUFFIXES = ("t_s_s", "peak_response_time_s", "peak_time_s")
"""Times read off at a sample (settling times, instants of a peak) move in steps of one
sample (0.01 s at 100 Hz): their absolute tolerance is ``SAMPLE_TOL``."""
SAMPLE_TOL = 0.011
DEFAULT_ABS_TOL = 1e-9


Rows = dict[tuple[str, str, str], float | None]
"""(table, row key, metric) -> value (None: undefined)."""


@dataclass(frozen=True)
class Tolerance:
    """|new - golden| <= absolute + relative * |golden|."""

    absolute: float = DEFAULT_ABS_TOL
    relative: float = REL_TOL


Tolerances = dict[str, Tolerance]
"""Cell (``cell_name``) -> its tolerance; a cell not listed gets ``REL_TOL`` (and
``SAMPLE_TOL`` for a sampled time)."""


@dataclass(frozen=True)
class Difference:
    table: str
    row: str
    metric: str
    message: str

    def __str__(self) -> str:
        return f"{self.table}: {self.row}: {self.metric}: {self.message}"


def tables_to_json(tables: dict[str, pd.DataFrame]) -> dict[str, list[dict[str, Any]]]:
    """Tables as lists of row dicts; NaN becomes null."""
    out: dict[str, list[dict[str, Any]]] = {}
    for name, table in tables.items():
        rows = []
        for record in table.to_dict(orient="records"):
            rows.append({k: (None if isinstance(v, float) and math.isnan(v) else v)
                         for k, v in record.items()})
        out[name] = rows
    return out


def write_golden(tables: dict[str, pd.DataFrame], path: Path) -> None:
    """The tables as a golden file (JSON), written atomically."""
    write_text(path, json.dumps(tables_to_json(tables), indent=1, ensure_ascii=False) + "\n")


def read_golden(path: Path) -> dict[str, list[dict[str, Any]]]:
    """A golden file: table name -> rows (column -> number, string or null); anything
    else, an unreadable file or malformed JSON is a one-line error."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LkbenchError(f"{path}: file not found (run lkbench reproduce "
                           "--update-golden)") from None
    except OSError as exc:
        raise LkbenchError(f"{path}: cannot read file ({exc.strerror})") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        raise LkbenchError(f"{path}: not a golden metrics file "
                           f"({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise LkbenchError(f"{path}: not a golden metrics file (expected an object of "
                           f"tables, got {type(data).__name__})")
    for table, rows in data.items():
        if not isinstance(rows, list) or not all(isinstance(row, dict) for row in rows):
            raise LkbenchError(f"{path}: {table}: expected a list of rows (objects)")
        for i, row in enumerate(rows):
            for column, value in row.items():
                if not (value is None or isinstance(value, (str, int, float))):
                    raise LkbenchError(f"{path}: {table}.{i}.{column}: expected a number, "
                                       f"a string or null, got {type(value).__name__}")
    return data


def _key(row: dict[str, Any]) -> str:
    return ", ".join(f"{c}={row[c]}" for c in IDENTITY_COLUMNS if c in row)


def _metric_of(row: dict[str, Any], column: str) -> str:
    """The metric a column holds (a long table names it in its ``metric`` column)."""
    return str(row.get("metric", column)) if column == "value" else column


def row_values(tables: dict[str, pd.DataFrame]) -> Rows:
    """Every numeric cell of ``tables`` by (table, row key, metric)."""
    values: Rows = {}
    for table, rows in tables_to_json(tables).items():
        for row in rows:
            for column, value in row.items():
                if column not in IDENTITY_COLUMNS and not isinstance(value, str):
                    values[table, _key(row), _metric_of(row, column)] = (
                        None if value is None else float(value))
    return values


def cell_name(table: str, row: str, metric: str) -> str:
    """The key of one cell in a tolerances file: ``table: row: metric``."""
    return f"{table}: {row}: {metric}"


def derive_tolerances(default: Rows, round_off: Sequence[Rows]) -> Tolerances:
    """Per-cell tolerances from the largest spread between ``default`` and the runs of
    ``round_off``, which differ from it by round-off only (module docstring): each cell its
    own, since a chaotic run (a controller that noise drives erratically) or an
    ill-conditioned design spreads by orders of magnitude more than its neighbours."""
    tolerances: Tolerances = {}
    for (table, row, metric), value in sorted(default.items()):
        others = [rows.get((table, row, metric)) for rows in round_off]
        if value is None or not math.isfinite(value) or not all(
                other is not None and math.isfinite(other) for other in others):
            continue
        moved = max(abs(other - value) for other in others if other is not None)
        base = _base_absolute(metric)
        if value and moved <= NOISE_RATIO * abs(value):
            tolerance = Tolerance(base, max(REL_TOL, SAFETY * moved / abs(value)))
        else:
            tolerance = Tolerance(max(base, SAFETY * moved), REL_TOL)
        tolerances[cell_name(table, row, metric)] = tolerance
    return tolerances


def _base_absolute(metric: str) -> float:
    return SAMPLE_TOL if metric.endswith(SAMPLED_TIME_SUFFIXES) else DEFAULT_ABS_TOL


def write_tolerances(tolerances: Tolerances, path: Path) -> None:
    """The tolerances as JSON (cell -> {"abs", "rel"}), written atomically."""
    data = {m: {"abs": t.absolute, "rel": t.relative} for m, t in tolerances.items()}
    write_text(path, json.dumps(data, indent=1) + "\n")


def read_tolerances(path: Path) -> Tolerances:
    """A tolerances file; a malformed one is a one-line error naming the file and key."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LkbenchError(f"{path}: cannot read file ({exc.strerror})") from None
    except ValueError as exc:
        raise LkbenchError(f"{path}: not a tolerances file ({str(exc).splitlines()[0]})"
                           ) from None
    if not isinstance(data, dict):
        raise LkbenchError(f"{path}: not a tolerances file (expected an object of metrics)")
    tolerances: Tolerances = {}
    for metric, entry in data.items():
        values = entry if isinstance(entry, dict) else {}
        parts = [values.get(k) for k in ("abs", "rel")]
        if set(values) != {"abs", "rel"} or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0.0
                and math.isfinite(v) for v in parts):
            raise LkbenchError(f"{path}: {metric}: expected {{\"abs\": number >= 0, "
                               f"\"rel\": number >= 0}}")
        tolerances[metric] = Tolerance(float(values["abs"]), float(values["rel"]))
    return tolerances


def _close(tolerance: Tolerance, new: Any, old: Any) -> bool:
    if old is None or new is None:
        return old is None and new is None
    if isinstance(old, str) or isinstance(new, str):
        return old == new
    return abs(float(new) - float(old)) <= tolerance.absolute + tolerance.relative * abs(old)


def compare(
    new: dict[str, list[dict[str, Any]]], golden: dict[str, list[dict[str, Any]]],
    tolerances: Tolerances | None = None,
) -> list[Difference]:
    """Every difference between regenerated and golden tables (``tolerances`` by metric;
    a metric without one gets ``Tolerance()``, with ``SAMPLE_TOL`` for sampled times)."""
    chosen = tolerances or {}
    diffs: list[Difference] = []
    for table in sorted(set(new) | set(golden)):
        if table not in golden or table not in new:
            where = "golden" if table not in golden else "regenerated results"
            diffs.append(Difference(table, "*", "*", f"table missing from the {where}"))
            continue
        old_rows = {_key(r): r for r in golden[table]}
        new_rows = {_key(r): r for r in new[table]}
        for key in old_rows.keys() - new_rows.keys():
            diffs.append(Difference(table, key, "*", "row missing from the regenerated results"))
        for key in new_rows.keys() - old_rows.keys():
            diffs.append(Difference(table, key, "*", "extra row, not in the golden file"))
        for key in sorted(old_rows.keys() & new_rows.keys()):
            old, fresh = old_rows[key], new_rows[key]
            for metric in sorted(set(old) | set(fresh)):
                if metric in IDENTITY_COLUMNS:
                    continue
                if metric not in fresh or metric not in old:
                    side = "regenerated results" if metric not in fresh else "golden file"
                    diffs.append(Difference(table, key, metric, f"metric missing from the {side}"))
                elif not _close(_tolerance(chosen, table, key, _metric_of(old, metric)),
                                fresh[metric], old[metric]):
                    diffs.append(Difference(table, key, metric,
                                            f"{old[metric]} -> {fresh[metric]}"))
    return diffs


def _tolerance(tolerances: Tolerances, table: str, row: str, metric: str) -> Tolerance:
    fallback = Tolerance(_base_absolute(metric), REL_TOL)
    return tolerances.get(cell_name(table, row, metric), fallback)
