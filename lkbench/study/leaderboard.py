"""``lkbench leaderboard``: every registered controller on every scenario, one table.

The runs go through the sweep machinery (process pool, records, resume): one sweep per
scenario in ``scenarios/``, every registered controller, the scenario's own seed. A
controller that diverges keeps its row, with the reason in the ``failure`` column; a run
beyond the friction limit is flagged in the ``flag`` column.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from lkbench.outputs import atomic_file, output_path, write_text
from lkbench.scenario.config import SCENARIO_DIR, scenario_names
from lkbench.sim.metrics import friction_flag
from lkbench.study.sweep import (
    ProgressCallback,
    aggregate_table,
    read_records,
    run_sweeps,
    sweep_folder,
)
from lkbench.study.sweep_spec import Sweep, SweepSpec, expand_sweep

KEY_METRICS = ("delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s", "a_y_max_m_s2",
               "y_e_mean_m", "gates_passed", "min_clearance_m", "friction_exceeded_fraction")


def leaderboard_sweeps(controllers: list[str], plant: str | None) -> list[Sweep]:
    """One sweep per scenario, over ``controllers``, on ``plant`` (default: the default)."""
    return [
        expand_sweep(SweepSpec(name=f"leaderboard_{name}", scenario=name, plant=plant,
                               controllers=controllers),
                     f"leaderboard ({name})", SCENARIO_DIR, controllers)
        for name in scenario_names()
    ]


def leaderboard(
    controllers: list[str], plant: str | None, cache_dir: Path, workers: int,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """Rows (scenario, controller): the key metrics, the plant, a ``flag`` column (a run
    beyond the friction limit: ``friction_flag``) and a failure column."""
    sweeps = leaderboard_sweeps(controllers, plant)
    run_sweeps(sweeps, cache_dir, workers, progress)
    rows = []
    for sweep in sweeps:
        table = aggregate_table(sweep, read_records(sweep_folder(sweep, cache_dir) / "runs.jsonl"))
        for record in table.to_dict(orient="records"):
            rows.append({
                "scenario": sweep.spec.scenario, "controller": record["controller"],
                "plant": record["plant"],
                **{m: record.get(m, math.nan) for m in KEY_METRICS},
                "flag": friction_flag(record) if record["status"] == "ok" else "",
                "failure": "" if record["status"] == "ok" else record["error"],
            })  # fmt: skip
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    """The leaderboard as a Markdown table; undefined metrics show as —."""
    columns = list(table.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)]
    for row in table.itertuples(index=False):
        cells = []
        for value in row:
            if isinstance(value, float):
                cells.append("—" if math.isnan(value) else f"{value:.4g}")
            else:
                cells.append(str(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write(table: pd.DataFrame, folder: Path) -> tuple[Path, Path]:
    """``folder/leaderboard.csv`` and ``leaderboard.md``, each written atomically."""
    csv, md = output_path(folder, "leaderboard.csv"), output_path(folder, "leaderboard.md")
    with atomic_file(csv) as staging:
        table.to_csv(staging, index=False)
    write_text(md, markdown(table))
    return csv, md
