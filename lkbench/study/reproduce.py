"""``lkbench reproduce``: the paper's Tables 1-4 and Figs. 7-10 from the sweeps, the
J-turn, the H∞ designs and the standard manoeuvres.

Every job (the runs of the sweeps ``scenarios/sweeps/paper_*.toml``, the manoeuvres, the
J-turn, the designs, the figures) goes to one runner (``lkbench.study.workers``: a pool
of warm worker processes, or a Dask cluster), costliest first, so that no core waits for
a phase to end; a figure of the sweeps starts once the runs it draws have finished. The
sweep records are cached under ``cache_dir`` (so an interrupted reproduce resumes);
tables, figures and the Markdown report are written under ``results/`` and
``docs/results.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from lkbench.errors import LkbenchError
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
    run_job,
    run_record,
    run_sweeps,
    sweep_folder,
)
from lkbench.study.sweep import timeseries_path as stored_timeseries
from lkbench.study.sweep_spec import Sweep, SweepRun, load_sweep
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
from lkbench.study.workers import Died, Job, Runner, local_runner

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


def figure_jobs(sweeps: dict[str, Sweep], cache_dir: Path, folder: Path
                ) -> list[tuple[Job, set[str]]]:
    """Figs. 7-10, one job each (:func:`draw_figure`), with the run ids each one draws:
    every paper controller on the figure's case, one PNG per scenario."""
    jobs = []
    for stem, (sweep_name, point) in FIGURE_CASES.items():
        sweep = sweeps[sweep_name]
        runs = [r for r in sweep.runs if r.point == point and r.seed == sweep.spec.seeds[0]]
        stored = [(r.controller, str(stored_timeseries(cache_dir, r.run_id))) for r in runs]
        case = ", ".join(f"{k}={v:g}" for k, v in point.items()) or "nominal"
        title = f"{runs[0].scenario_data['name']}: {case}"
        path = str(output_path(folder, f"{stem}.png"))
        jobs.append((Job(f"figure {stem}", draw_figure, (stored, runs[0], title, path),
                         FIGURE_COST_S), {r.run_id for r in runs}))
    return jobs


def draw_figure(stored: list[tuple[str, str]], run: SweepRun, title: str, path: str) -> bool:
    """Plot the stored time series (controller, parquet file) that exist on the road of
    ``run``'s scenario; False (and no figure) if none does."""
    frames = {display_name(name): pd.read_parquet(file)
              for name, file in stored if Path(file).exists()}
    missing = [display_name(name) for name, file in stored if not Path(file).exists()]
    if not frames:
        return False
    scenario = scenario_from_dict(run.scenario_data, run.source, Path(run.base_dir))
    plot_runs(frames, scenario.build_road(), title, Path(path), left_out=missing)
    return True


DESIGN_METRICS = ("backoff", "gamma_opt", "gamma", "closed_loop_hinf_norm",
                  "paper_closed_loop_hinf_norm", "controller_order",
                  "steady_y_cg_per_curvature_m2", "steady_psi_e_per_curvature_m",
                  "vehicle_loop_slowest_mode_rad_s", "sampled_loop_spectral_radius")
DESIGN_FLAGS = ("controller_stable", "closed_loop_stable", "sampled_loop_stable")
"""Written as 1/0, so that the golden check guards them like any metric."""
DESIGN_SCENARIOS = ("lane_change", "circle_300")
"""Designs are made for each scenario's speed, preview distance and control rate."""
JTURN_METRICS = ("yaw_rate_steady_deg_s", "ay_steady_m_s2", "yaw_rate_rise_time_s",
                 "yaw_rate_peak_deg_s")


def design_table(overrides: list[str] | None, figure: Path | None) -> pd.DataFrame:
    """The two H∞ designs of each of ``DESIGN_SCENARIOS`` (γ_opt, γ, verified norm,
    stability of the controller and of the sampled-data loop, |K(jω)|) and, if a
    ``figure`` file is given, Fig. 6 (on circle_300)."""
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
    if figure is not None:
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


def maneuver_rows(name: str, cache_dir: Path, results_dir: Path,
                  plant_options: PlantOptions | None = None) -> list[dict[str, Any]]:
    """The standard manoeuvre ``name`` (of ``scenarios/maneuvers/``) on its models, as
    rows (maneuver, model, metric, value); keeps its summary.json and its figures.

    The values are the manoeuvre's scalar metrics (``flat_metrics``: per-run lists such as
    the sine-with-dwell amplitudes are summarised by their worst values); a pass/fail
    is 1/0. Of the ``--set`` overrides only the plant options apply (``plant_options``, by
    plant): a manoeuvre file has no scenario keys.
    """
    from lkbench.maneuvers.procedure import flat_metrics, run_maneuver

    scratch = output_path(cache_dir, "maneuvers", name)
    summary = run_maneuver(name, scratch, plant_options=plant_options)
    for produced in (scratch / "summary.json", *sorted(scratch.glob("*.png"))):
        copy_file(produced, output_path(results_dir, "maneuvers", name, produced.name))
    return [{"maneuver": name, "model": model, "metric": metric,
             "value": math.nan if value is None else float(value)}
            for model, values in flat_metrics(summary).items()
            for metric, value in values.items()]


FIGURE_COST_S = 0.4
DESIGN_COST_S = 1.5
JTURN_COST_S = 1.5
MANEUVER_COST_S = {"iso4138_constant_radius": 7.0, "sine_with_dwell": 6.5,
                   "iso7401_step_steer": 1.0}
"""Estimated CPU time of the jobs other than runs [s] (a manoeuvre not named here: its
mean), in the units of ``sweep.CPU_S_PER_SIMULATED_S``; only their order matters."""


def other_jobs(cache_dir: Path, results_dir: Path, overrides: list[str] | None,
               only: tuple[str, ...], figures: bool) -> list[Job]:
    """The jobs of the tables in ``only`` that are not sweeps: one for the designs (and
    Fig. 6 if ``figures``), one for the J-turn, one per manoeuvre; the J-turn and the
    manoeuvres take the ``plants.*`` ones of the ``overrides``."""
    from lkbench.maneuvers.procedure import maneuver_names

    plant_options = plant_options_of(overrides or [])

    jobs = []
    if "design" in only:
        figure = output_path(results_dir, "figures", "fig6_bode.png") if figures else None
        jobs.append(Job("design", design_table, (overrides, figure), DESIGN_COST_S))
    if "jturn" in only:
        jobs.append(Job("jturn", jturn_table, (cache_dir, results_dir, plant_options),
                        JTURN_COST_S))
    if "maneuvers" in only:
        mean = sum(MANEUVER_COST_S.values()) / len(MANEUVER_COST_S)
        jobs += [Job(f"maneuver {name}", maneuver_rows,
                     (name, cache_dir, results_dir, plant_options),
                     MANEUVER_COST_S.get(name, mean)) for name in maneuver_names()]
    return jobs


@dataclass
class Pipeline:
    """The submitter of reproduce's sweeps (``lkbench.study.sweep.Submitter``): it sends
    the runs together with every other job to one runner and yields the runs' records;
    a figure's job is sent once the runs it draws have finished. The other jobs' values
    are kept in ``values`` (by job key); a job that died is an error."""

    runner: Runner
    jobs: list[Job]
    figures: list[tuple[Job, set[str]]]
    progress: ProgressCallback | None = None
    runs_in_sweeps: int = 0
    """Distinct runs of the sweeps, those taken from the cache included (for the progress)."""
    values: dict[str, Any] = field(default_factory=dict)

    def __call__(self, runs: list[SweepRun], workers: int) -> Iterator[dict[str, Any]]:
        unfinished = {run.run_id: run for run in runs}
        waiting = list(self.figures)
        total = self.runs_in_sweeps + len(self.jobs) + len(waiting)
        for job in [*map(run_job, runs), *self.jobs]:
            self.runner.submit(job)
        waiting = self._release(waiting, unfinished)
        finished = self.runs_in_sweeps - len(runs)
        self._report(finished, total)
        for job, value in self.runner.results():
            if job.key in unfinished:
                yield run_record(unfinished.pop(job.key), value)
                waiting = self._release(waiting, unfinished)
            elif isinstance(value, Died):
                raise LkbenchError(f"{job.key}: {value.reason}")
            else:
                self.values[job.key] = value
            finished += 1
            self._report(finished, total)

    def _release(self, waiting: list[tuple[Job, set[str]]], unfinished: dict[str, SweepRun]
                 ) -> list[tuple[Job, set[str]]]:
        """Submit the figures none of whose runs is unfinished; return the others."""
        for job, needs in waiting:
            if not needs & unfinished.keys():
                self.runner.submit(job)
        return [(job, needs) for job, needs in waiting if needs & unfinished.keys()]

    def _report(self, finished: int, total: int) -> None:
        if self.progress is not None:
            self.progress(finished, total)


def reproduce(
    cache_dir: Path,
    results_dir: Path,
    workers: int,
    overrides: list[str] | None = None,
    progress: ProgressCallback | None = None,
    only: tuple[str, ...] = TABLES,
    runner: Runner | None = None,
    figures: bool = True,
) -> Reproduction:
    """Run the paper's sweeps, J-turn, designs and manoeuvres; write tables and figures.

    ``only`` restricts the work to some of ``TABLES`` (and skips Figs. 7-10 unless
    every table is made); ``figures`` = False skips Figs. 6-10 (the J-turn and the
    manoeuvres draw theirs anyway). The jobs run on ``runner`` (default: a pool of
    ``workers`` processes for this call, ``workers`` = 1 this process).
    """
    if runner is None:
        with local_runner(workers) as local:
            return reproduce(cache_dir, results_dir, workers, overrides, progress, only, local,
                             figures)
    needed = {name for table in only for name in TABLE_SWEEPS.get(table, ())}
    sweeps = {s.name: s for s in load_paper_sweeps(overrides) if s.name in needed}
    wanted = {run.run_id for sweep in sweeps.values() for run in sweep.runs}
    cached = wanted & {run_id for sweep in sweeps.values()
                       for run_id in read_records(sweep_folder(sweep, cache_dir) / "runs.jsonl")}
    drawn = (figure_jobs(sweeps, cache_dir, output_path(results_dir, "figures"))
             if figures and set(only) == set(TABLES) else [])
    pipeline = Pipeline(runner, other_jobs(cache_dir, results_dir, overrides, only, figures),
                        drawn, progress, len(wanted))
    run_sweeps(list(sweeps.values()), cache_dir, workers, submit=pipeline)
    tables = build_tables(sweeps, cache_dir, only)
    written = [Path(job.args[-1]) for job, _ in drawn if pipeline.values[job.key]]
    if "design" in only:
        tables["design"] = pipeline.values["design"]
        if figures:
            written.append(output_path(results_dir, "figures", "fig6_bode.png"))
    if "jturn" in only:
        tables["jturn"] = pipeline.values["jturn"]
        written.append(output_path(results_dir, "jturn", "fig3_jturn.png"))
    if "maneuvers" in only:
        tables["maneuvers"] = pd.DataFrame(
            [row for job in pipeline.jobs if job.fn is maneuver_rows
             for row in pipeline.values[job.key]])
        written += sorted(output_path(results_dir, "maneuvers").glob("*/*.png"))
    write_tables(tables, output_path(results_dir, "tables"))
    return Reproduction(tables, written, len(wanted - cached), len(cached))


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
