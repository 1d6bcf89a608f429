"""``lkbench reproduce``: the paper's Tables 1-4 and Figs. 7-10 from the sweeps, the
J-turn, the H∞ designs and the standard manoeuvres.

The sweeps (``scenarios/sweeps/paper_*.toml``) run in one process pool, their records
cached under ``cache_dir`` (so an interrupted reproduce resumes); tables, figures and the
Markdown report are then written under ``results/`` and ``docs/results.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from lkbench.maneuvers.open_loop import PlantOptions, plant_options_of
from lkbench.outputs import atomic_file, copy_file, output_path, write_text
from lkbench.registry import default_plant, display_name
from lkbench.results import versions
from lkbench.scenario.config import scenario_from_dict
from lkbench.sim.plots import plot_runs
from lkbench.study.sweep import (
    ProgressCallback,
    aggregate_table,
    read_records,
    run_sweeps,
    sweep_folder,
)
from lkbench.study.sweep import timeseries_path as stored_timeseries
from lkbench.study.sweep_spec import Sweep, load_sweep
from lkbench.study.table_names import TABLE_SWEEPS, TABLES
from lkbench.study.tables import (
    MASS_KEY,
    PAPER_CONTROLLERS,
    markdown_robustness,
    markdown_tracking,
    nominal_rows,
    table3,
    table4,
    table_tracking,
)

PAPER_SWEEPS = ("paper_lane_change", "paper_circle", "paper_mass", "paper_cornering",
                "paper_noise")
FIGURE_CASES = {
    "fig7_lane_change": ("paper_lane_change", {}),
    "fig8_circle": ("paper_circle", {}),
    "fig9_mass_lane_change": ("paper_lane_change", {MASS_KEY: 500.0}),
    "fig9_mass_circle": ("paper_circle", {MASS_KEY: 500.0}),
    "fig10_stiffness_noise_lane_change": ("paper_lane_change", {
        "perturbation.cornering_stiffness_scale": 1.2, "noise.position_m": 0.01,
        "noise.yaw_deg": 2.0}),
    "fig10_stiffness_noise_circle": ("paper_circle", {
        "perturbation.cornering_stiffness_scale": 1.2, "noise.position_m": 0.01,
        "noise.yaw_deg": 2.0}),
}  # fmt: skip


@dataclass
class Reproduction:
    """Everything ``reproduce`` made: the tables (by name), the figure files, and how many
    distinct runs were simulated now or taken from the cache."""

    tables: dict[str, pd.DataFrame]
    figures: list[Path]
    simulated: int
    cached: int


def load_paper_sweeps(overrides: list[str] | None = None) -> list[Sweep]:
    return [load_sweep(name, list(PAPER_CONTROLLERS), overrides) for name in PAPER_SWEEPS]


def build_tables(
    sweeps: dict[str, Sweep], cache_dir: Path, names: tuple[str, ...]
) -> dict[str, pd.DataFrame]:
    """Tables 1-4 (those in ``names``) from the sweeps' aggregate tables."""

    def aggregate(name: str) -> pd.DataFrame:
        sweep = sweeps[name]
        return aggregate_table(sweep, read_records(sweep_folder(sweep, cache_dir) / "runs.jsonl"))

    def nominal(name: str) -> pd.DataFrame:
        return nominal_rows(aggregate(name), sweeps[name].grid_keys)

    builders = {
        "table1": lambda: table_tracking(nominal("paper_lane_change"), steady=False),
        "table2": lambda: table_tracking(nominal("paper_circle"), steady=True),
        "table3": lambda: table3(aggregate("paper_mass"), aggregate("paper_cornering")),
        "table4": lambda: table4(nominal("paper_circle"), aggregate("paper_noise")),
    }
    return {name: builders[name]() for name in names if name in builders}


def write_tables(tables: dict[str, pd.DataFrame], folder: Path) -> None:
    """Every table as CSV; Tables 1-4 also as Markdown in the paper's layout."""
    for name, table in tables.items():
        with atomic_file(output_path(folder, f"{name}.csv")) as staging:
            table.to_csv(staging, index=False)
    markdown = {
        "table1": lambda t: markdown_tracking(t, "Table 1. Lane change (3.5 m) at 22 m/s."),
        "table2": lambda t: markdown_tracking(
            t, "Table 2. Circular lane tracking (radius 300 m) at 22 m/s."),
        "table3": lambda t: markdown_robustness(
            t, "perturbation", "Table 3. Robustness against modelling uncertainties.",
            spread=False),
        "table4": lambda t: _table4_markdown(t),
    }
    for name, render in markdown.items():
        if name in tables:
            write_text(output_path(folder, f"{name}.md"), render(tables[name]))


def _table4_markdown(table: pd.DataFrame) -> str:
    seeds = int(table["seeds"].max())
    return (
        markdown_robustness(table, "noise",
                            f"Table 4. Robustness against sensing noise (mean of {seeds} seeds).",
                            spread=False)
        + "\n" + markdown_robustness(table, "noise",
                                     f"Table 4b. The same, mean ± std over {seeds} seeds.",
                                     spread=True)
    )


def write_figures(sweeps: dict[str, Sweep], cache_dir: Path, folder: Path) -> list[Path]:
    """Figs. 7-10: every paper controller on the figure's case, one PNG per scenario."""
    written = []
    for stem, (sweep_name, point) in FIGURE_CASES.items():
        sweep = sweeps[sweep_name]
        runs = [r for r in sweep.runs if r.point == point and r.seed == sweep.spec.seeds[0]]
        stored = {r.controller: stored_timeseries(cache_dir, r.run_id) for r in runs}
        frames = {display_name(name): pd.read_parquet(path)
                  for name, path in stored.items() if path.exists()}
        missing = [display_name(name) for name, path in stored.items() if not path.exists()]
        if not frames:
            continue
        scenario_name = runs[0].scenario_data["name"]
        scenario = scenario_from_dict(runs[0].scenario_data, runs[0].source,
                                      Path(runs[0].base_dir))
        case = ", ".join(f"{k}={v:g}" for k, v in point.items()) or "nominal"
        path = output_path(folder, f"{stem}.png")
        plot_runs(frames, scenario.build_road(), f"{scenario_name}: {case}", path,
                  left_out=missing)
        written.append(path)
    return written


DESIGN_METRICS = ("gamma_opt", "gamma", "closed_loop_hinf_norm", "controller_order",
                  "steady_y_cg_per_curvature_m2", "steady_psi_e_per_curvature_m",
                  "sampled_loop_spectral_radius")
DESIGN_FLAGS = ("controller_stable", "closed_loop_stable", "sampled_loop_stable")
"""Written as 1/0, so that the golden check guards them like any metric."""
DESIGN_SCENARIOS = ("lane_change", "circle_300")
"""Designs are made for each scenario's speed, preview distance and control rate."""
JTURN_METRICS = ("yaw_rate_steady_deg_s", "ay_steady_m_s2", "yaw_rate_rise_time_s",
                 "yaw_rate_peak_deg_s")


def design_table(overrides: list[str] | None, figure: Path) -> pd.DataFrame:
    """The two H∞ designs of each of ``DESIGN_SCENARIOS`` (γ_opt, γ, verified norm,
    stability of the controller and of the sampled-data loop, |K(jω)|) and Fig. 6 (on
    circle_300)."""
    from lkbench.scenario.config import load_scenario
    from lkbench.study import design

    rows = []
    for case in DESIGN_SCENARIOS:
        scenario = load_scenario(case, overrides)
        for name in ("heading_hinf", "proposed_hinf"):
            report = design.design_report(name, design.scenario_context(scenario, name))
            gains = report["controller_gain"]
            rows.append({
                "case": case, "controller": name,
                "preview_distance_m": report["preview_distance_m"],
                **{k: report[k] for k in DESIGN_METRICS},
                **{k: float(report[k]) for k in DESIGN_FLAGS},
                **{f"controller_gain_{w:g}_rad_s": g
                   for w, g in zip(gains["omega_rad_s"], gains["sigma_max"], strict=True)},
            })  # fmt: skip
    design.write_bode_figure(design.scenario_context(load_scenario("circle_300", overrides),
                                                     "proposed_hinf"), figure)
    return pd.DataFrame(rows)


def jturn_table(
    cache_dir: Path, results_dir: Path, plant_options: PlantOptions | None = None
) -> pd.DataFrame:
    """The J-turn (paper Fig. 3) on every model; keeps ``jturn.json`` and Fig. 3.
    ``plant_options``: options added to every model of a plant (``--set plants.*``)."""
    from lkbench.maneuvers.jturn import run_study

    scratch = output_path(cache_dir, "jturn")
    summary = run_study("jturn", scratch, plant_options)
    for name in ("jturn.json", "fig3_jturn.png"):
        copy_file(scratch / name, output_path(results_dir, "jturn", name))
    rows = [{"case": case, "model": model, **{k: values[k] for k in JTURN_METRICS}}
            for case, result in summary["cases"].items()
            for model, values in result["models"].items()]
    return pd.DataFrame(rows)


def maneuver_table(
    cache_dir: Path, results_dir: Path, plant_options: PlantOptions | None = None
) -> pd.DataFrame:
    """Every standard manoeuvre of ``scenarios/maneuvers/`` on its models, as rows
    (maneuver, model, metric, value); keeps each summary.json and its figures.

    The values are the manoeuvres' scalar metrics (``flat_metrics``: per-run lists such as
    the sine-with-dwell amplitudes are summarised by their worst values); a pass/fail
    is 1/0. Of the ``--set`` overrides only the plant options apply (``plant_options``, by
    plant): a manoeuvre file has no scenario keys.
    """
    from lkbench.maneuvers.procedure import flat_metrics, maneuver_names, run_maneuver

    rows = []
    for name in maneuver_names():
        scratch = output_path(cache_dir, "maneuvers", name)
        summary = run_maneuver(name, scratch, plant_options=plant_options)
        for produced in (scratch / "summary.json", *sorted(scratch.glob("*.png"))):
            copy_file(produced, output_path(results_dir, "maneuvers", name, produced.name))
        rows += [{"maneuver": name, "model": model, "metric": metric,
                  "value": math.nan if value is None else float(value)}
                 for model, values in flat_metrics(summary).items()
                 for metric, value in values.items()]
    return pd.DataFrame(rows)


def reproduce(
    cache_dir: Path,
    results_dir: Path,
    workers: int,
    overrides: list[str] | None = None,
    progress: ProgressCallback | None = None,
    only: tuple[str, ...] = TABLES,
) -> Reproduction:
    """Run the paper's sweeps, J-turn and designs; write tables and figures.

    ``only`` restricts the work to some of ``TABLES`` (and skips the figures unless
    every table is made).
    """
    needed = {name for table in only for name in TABLE_SWEEPS.get(table, ())}
    sweeps = {s.name: s for s in load_paper_sweeps(overrides) if s.name in needed}
    wanted = {run.run_id for sweep in sweeps.values() for run in sweep.runs}
    cached = wanted & {run_id for sweep in sweeps.values()
                       for run_id in read_records(sweep_folder(sweep, cache_dir) / "runs.jsonl")}
    run_sweeps(list(sweeps.values()), cache_dir, workers, progress)
    tables = build_tables(sweeps, cache_dir, only)
    figures: list[Path] = []
    if set(only) == set(TABLES):
        figures = write_figures(sweeps, cache_dir, output_path(results_dir, "figures"))
    if "design" in only:
        figures.append(output_path(results_dir, "figures", "fig6_bode.png"))
        tables["design"] = design_table(overrides, figures[-1])
    plant_options = plant_options_of(overrides or [])
    if "jturn" in only:
        tables["jturn"] = jturn_table(cache_dir, results_dir, plant_options)
        figures.append(output_path(results_dir, "jturn", "fig3_jturn.png"))
    if "maneuvers" in only:
        tables["maneuvers"] = maneuver_table(cache_dir, results_dir, plant_options)
        figures += sorted(output_path(results_dir, "maneuvers").glob("*/*.png"))
    write_tables(tables, output_path(results_dir, "tables"))
    return Reproduction(tables, figures, len(wanted - cached), len(cached))


def reproduce_header(outcome: Reproduction, wall_time: float, workers: int) -> str:
    """How the report was made: plants, seeds, wall time, versions."""
    noise = load_sweep("paper_noise", list(PAPER_CONTROLLERS))
    shown = ", ".join(f"{k} {v}" for k, v in versions().items())
    return (
        f"Plant: `{default_plant()}` (the default, most faithful plant). Noise rows: mean over "
        f"{len(noise.spec.seeds)} seeds. Wall time of `lkbench reproduce`: {wall_time:.0f} s "
        f"on {workers} worker process(es), {outcome.simulated} runs simulated and "
        f"{outcome.cached} taken from the cache of an earlier invocation. Versions: {shown}."
    )
