"""``lkbench leaderboard``: every registered controller on every scenario, one table.

The runs go through the sweep machinery (process pool, records, resume): one sweep per
scenario in ``scenarios/``, every registered controller, the scenario's own seed. A
controller that diverges keeps its row, with the reason in the ``failure`` column; a run
beyond the friction limit is flagged in the ``flag`` column. The ``parameters`` column
lists the settings each controller ran with (its ``tuning``: the preview distance the
sensors read at and the controller's own parameters; empty for a failed run).

On several plants (``leaderboard_plants``) every (scenario, plant) ranks the controllers
(``rank``: 1 is best) and each pair of plants gets Kendall's tau-b of its two rankings,
per scenario and of the mean rank over the scenarios (``rank_agreement``): 1 when the
plants order the controllers alike, -1 when reversed. Ranking: on a gated course (a
``gates_passed`` value) more gates first, then the larger smallest clearance; elsewhere
the smaller ``y_e_max_m``. Ties share the mean of their places (a failed run is behind
every finished one, the failed tied); tau-b counts tied pairs as neither concordant nor
discordant.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import kendalltau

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


def leaderboard_sweeps(
    controllers: list[str], plant: str | None, scenarios: list[str] | None = None,
    suffix: str = "",
) -> list[Sweep]:
    """One sweep per scenario (default: every scenario), over ``controllers``, on
    ``plant`` (default: the default); ``suffix`` ends each sweep's name."""
    return [
        expand_sweep(SweepSpec(name=f"leaderboard_{name}{suffix}", scenario=name, plant=plant,
                               controllers=controllers),
                     f"leaderboard ({name})", SCENARIO_DIR, controllers)
        for name in (scenario_names() if scenarios is None else scenarios)
    ]


def parameters(tuning: dict[str, float]) -> str:
    """A run's controller tuning as one cell: ``name=value`` pairs, ``; ``-separated."""
    return "; ".join(f"{name}={value:.4g}" for name, value in tuning.items())


def _rows(sweeps: list[Sweep], cache_dir: Path) -> pd.DataFrame:
    rows = []
    for sweep in sweeps:
        records = read_records(sweep_folder(sweep, cache_dir) / "runs.jsonl")
        tuning = {record["controller"]: record.get("tuning", {}) for record in records.values()}
        for record in aggregate_table(sweep, records).to_dict(orient="records"):
            rows.append({
                "scenario": sweep.spec.scenario, "controller": record["controller"],
                "plant": record["plant"],
                **{m: record.get(m, math.nan) for m in KEY_METRICS},
                "flag": friction_flag(record) if record["status"] == "ok" else "",
                "failure": "" if record["status"] == "ok" else record["error"],
                "parameters": parameters(tuning[record["controller"]]),
            })  # fmt: skip
    return pd.DataFrame(rows)


def leaderboard(
    controllers: list[str], plant: str | None, cache_dir: Path, workers: int,
    progress: ProgressCallback | None = None,
) -> pd.DataFrame:
    """Rows (scenario, controller): the key metrics, the plant, a ``flag`` column (a run
    beyond the friction limit: ``friction_flag``), a failure column and the controller's
    ``parameters``."""
    sweeps = leaderboard_sweeps(controllers, plant)
    run_sweeps(sweeps, cache_dir, workers, progress)
    return _rows(sweeps, cache_dir)


def leaderboard_plants(
    controllers: list[str], plants: list[str], cache_dir: Path, workers: int,
    progress: ProgressCallback | None = None, scenarios: list[str] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The leaderboard on each of ``plants`` (all runs in one pool), with a ``rank``
    column, and the rank agreement of every pair of plants (``rank_agreement``)."""
    sweeps = [sweep for plant in plants
              for sweep in leaderboard_sweeps(controllers, plant, scenarios, f"_{plant}")]
    run_sweeps(sweeps, cache_dir, workers, progress)
    table = rank(_rows(sweeps, cache_dir))
    return table, rank_agreement(table, plants)


def _order_key(group: pd.DataFrame) -> pd.Series:
    """A score per row of one (scenario, plant), smaller is better (NaN: failed)."""
    failed = group["failure"] != ""
    gates = group["gates_passed"].astype(float)
    if gates.notna().any():  # a gated course: gates first, then the clearance
        score = _lexicographic(-gates, -group["min_clearance_m"].astype(float))
    else:
        score = group["y_e_max_m"].astype(float)
    return score.where(~failed)


def _lexicographic(*keys: pd.Series) -> pd.Series:
    """One score that orders the rows as the tuple of ``keys`` does (smaller is better)."""
    score = pd.Series(0.0, index=keys[0].index)
    for key in keys:
        score = score * (len(key) + 1) + key.rank(method="dense")
    return score


def places(score: pd.Series) -> pd.Series:
    """Places 1..n of ``score`` (smaller is better): ties share their mean place, a NaN
    (a failed run) comes after every number."""
    worst = score.max() + 1.0 if score.notna().any() else 0.0
    return score.fillna(worst).rank(method="average")


def rank(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with a ``rank`` column: the controller's place in its (scenario, plant)."""
    ranked = table.copy()
    ranked["rank"] = np.nan
    for _, group in table.groupby(["scenario", "plant"], sort=False):
        ranked.loc[group.index, "rank"] = places(_order_key(group))
    return ranked


def kendall_tau(x: pd.Series, y: pd.Series) -> float:
    """Kendall's tau-b of two rankings of the same items (NaN if either is all tied)."""
    if x.nunique() < 2 or y.nunique() < 2:
        return math.nan
    return float(kendalltau(x.to_numpy(), y.to_numpy()).statistic)


def rank_agreement(table: pd.DataFrame, plants: list[str]) -> pd.DataFrame:
    """Rows (scenario, plant_a, plant_b, kendall_tau, controllers) for every pair of
    ``plants``: per scenario, and ``mean rank`` over the scenarios."""
    ranks = table.pivot_table(index=["scenario", "controller"], columns="plant", values="rank")
    mean = ranks.groupby(level="controller").mean()
    rows = []
    for a, b in itertools.combinations(plants, 2):
        for scenario, group in ranks.groupby(level="scenario"):
            rows.append({"scenario": scenario, "plant_a": a, "plant_b": b,
                         "kendall_tau": kendall_tau(group[a], group[b]),
                         "controllers": len(group)})
        rows.append({"scenario": "mean rank", "plant_a": a, "plant_b": b,
                     "kendall_tau": kendall_tau(mean[a], mean[b]), "controllers": len(mean)})
    return pd.DataFrame(rows)


def rank_table(table: pd.DataFrame) -> pd.DataFrame:
    """Rows (scenario, controller), a rank column per plant; ``mean rank`` rows last."""
    ranks = table.pivot_table(index=["scenario", "controller"], columns="plant", values="rank",
                              sort=False)
    mean = ranks.groupby(level="controller").mean()
    mean.index = pd.MultiIndex.from_product([["mean rank"], mean.index],
                                            names=["scenario", "controller"])
    both = pd.concat([ranks, mean]).reset_index()
    both.columns.name = None
    return both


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


def write(table: pd.DataFrame, folder: Path,
          agreement: pd.DataFrame | None = None) -> tuple[Path, ...]:
    """``folder/leaderboard.csv`` and ``leaderboard.md``, each written atomically; with
    the ``agreement`` of several plants also ``ranks.csv`` and ``rank_agreement.csv``, and
    their tables in the Markdown file."""
    csv, md = output_path(folder, "leaderboard.csv"), output_path(folder, "leaderboard.md")
    frames = {csv: table}
    text = markdown(table)
    if agreement is not None:
        ranks = rank_table(table)
        frames[output_path(folder, "ranks.csv")] = ranks
        frames[output_path(folder, "rank_agreement.csv")] = agreement
        text += (f"\n## Ranks per plant\n\n{markdown(ranks)}\n## Rank agreement (Kendall's "
                 f"tau-b)\n\n{markdown(agreement)}")
    for path, frame in frames.items():
        with atomic_file(path) as staging:
            frame.to_csv(staging, index=False)
    write_text(md, text)
    return (*frames, md)
