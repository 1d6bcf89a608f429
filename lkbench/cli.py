"""The ``lkbench`` command line.

Every user-facing failure (bad file, bad key, unknown name, failed design) prints one
line ``error: ...`` on stderr and exits with code 2; nothing is written for it. A run or
a write that cannot finish prints one line and exits with code 1. Every output option is
checked before any work (``lkbench.outputs``).
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

from lkbench._version import __version__
from lkbench.data import golden_file as shipped_golden_file
from lkbench.data import tolerances_file as shipped_tolerances_file
from lkbench.errors import LkbenchError, RunFailed
from lkbench.registry import (
    CONTROLLERS,
    PLANTS,
    PLUGINS_ENV,
    check_option_tables,
    check_plugin_allowed,
    default_plant,
    unknown_controller,
    unknown_plant,
)
from lkbench.study.table_names import TABLES

if TYPE_CHECKING:
    from rich.progress import Progress, TaskID

    from lkbench.sim.loop import ProgressCallback
    from lkbench.sim.runner import RunResult
    from lkbench.study.reproduce import Reproduction

# Everything else (the simulation, tables and figures: numpy, scipy, pandas, matplotlib,
# MuJoCo; and pydantic) is imported by the commands that use it, so that --help and list
# start quickly (tests/test_cli.py).

app = typer.Typer(
    help="lkbench: a benchmark for lateral (lane-keeping) control of cars.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
stdout = Console(width=None if sys.stdout.isatty() else 160)  # pipes: room for wide tables
stderr = Console(stderr=True)

AllowPlugins = Annotated[
    bool,
    typer.Option("--allow-plugins",
                 help=f"import plugin code (MODULE:ATTRIBUTE) named in files (or {PLUGINS_ENV}=1)"),
]


def _allow_plugins(allowed: bool) -> None:
    """``--allow-plugins``: for this process and the workers it starts."""
    if allowed:
        os.environ[PLUGINS_ENV] = "1"


def _print_version(value: bool) -> None:
    if value:
        stdout.print(f"lkbench {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_print_version, is_eager=True,
                     help="print the version of lkbench and exit"),
    ] = False,
) -> None:
    """lkbench: a benchmark for lateral (lane-keeping) control of cars."""


class LazyProgress:
    """A progress bar on a terminal that appears only once a task has run for a second."""

    DELAY_S = 1.0

    def __init__(self) -> None:
        self._enabled = stderr.is_terminal
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._label = ""
        self._started = 0.0

    def task(self, label: str) -> ProgressCallback | None:
        if not self._enabled:
            return None
        self._label, self._started, self._task = label, time.perf_counter(), None
        return self._update

    def _update(self, done: int, total: int) -> None:
        if self._progress is None:
            if time.perf_counter() - self._started < self.DELAY_S:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self._progress = Progress(
                TextColumn("{task.description}"), BarColumn(), TimeRemainingColumn(),
                console=stderr, transient=True,
            )  # fmt: skip
            self._progress.start()
        if self._task is None:
            self._task = self._progress.add_task(self._label, total=total)
        self._progress.update(self._task, completed=done)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()


def _format(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.4g}"


def print_metrics_table(results: list[RunResult], title: str, failed: list[str]) -> None:
    """Metrics as rows, controllers as columns; a failed run shows as a "failed" column."""
    from lkbench.sim.runner import metrics_table

    table = Table(title=title)
    frame = metrics_table(results)
    table.add_column("metric")
    for column in [*frame.columns, *failed]:
        table.add_column(str(column), justify="right")
    for metric, row in frame.iterrows():
        table.add_row(str(metric), *(_format(float(v)) for v in row), *(["—"] * len(failed)))
    if failed:
        table.add_row("status", *(["ok"] * len(frame.columns)), *(["failed"] * len(failed)))
    stdout.print(table)


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario name in scenarios/ or a TOML path")],
    controller: Annotated[
        list[str] | None,
        typer.Option("--controller", "-c", help="controller name (repeatable); default: all"),
    ] = None,
    plant: Annotated[
        str | None, typer.Option(help="plant name; default: the most faithful registered")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="noise seed (default: the scenario's)")] = None,
    overrides: Annotated[
        list[str] | None,
        typer.Option("--set", help="override a scenario key, e.g. --set noise.yaw_deg=1"),
    ] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("runs"),
    as_json: Annotated[bool, typer.Option("--json", help="print the metrics as JSON")] = False,
    allow_plugins: AllowPlugins = False,
) -> None:
    """Run a scenario in closed loop and write DIR/<scenario>/<plant>/<controller>/ (and
    DIR/<scenario>/<plant>/comparison.png when several controllers run)."""
    from lkbench.outputs import check_output_folder, check_replaceable
    from lkbench.results import json_safe
    from lkbench.scenario.config import check_seed, load_scenario
    from lkbench.sim.loop import resolve_setup
    from lkbench.sim.metrics import friction_flag
    from lkbench.sim.runner import (
        comparison_path,
        run_folder,
        run_one,
        write_comparison,
        write_run,
    )

    check_seed(seed)
    check_output_folder(out)
    _allow_plugins(allow_plugins)
    loaded = load_scenario(scenario, overrides)
    check_option_tables(loaded)
    if not controller and loaded.spec.controller:  # named by the file, not by the user
        check_plugin_allowed(loaded.spec.controller, loaded.source, "controller")
    explicit = controller or ([loaded.spec.controller] if loaded.spec.controller else [])
    names = explicit or sorted(CONTROLLERS)
    setups = [resolve_setup(loaded, name, plant, seed) for name in names]
    for setup in setups:  # fail on an unknown name or an occupied folder before any run
        _check_names(setup.plant, setup.controller)
        check_replaceable(run_folder(out, loaded, setup))
        if len(setups) > 1:
            comparison_path(out, loaded, setup.plant)
    progress = LazyProgress()
    results: list[RunResult] = []
    failures: dict[str, RunFailed] = {}
    try:
        for setup in setups:
            label = f"{loaded.name} / {setup.controller} / {setup.plant}"
            try:
                results.append(run_one(loaded, setup, progress.task(label)))
            except RunFailed as exc:  # the other controllers' runs still count
                failures[setup.controller] = exc
    finally:
        progress.close()
    folders = [write_run(result, out) for result in results]
    if len(setups) > 1 and results:
        folders.append(write_comparison(results, list(failures), out))
    if as_json:
        payload: dict[str, object] = {r.setup.controller: json_safe(r.metrics) for r in results}
        payload |= {name: {"status": "failed", "error": str(exc)} for name, exc in failures.items()}
        if results:
            only = len(setups) == 1
            sys.stdout.write(json.dumps(payload[names[0]] if only else payload, indent=2) + "\n")
    elif results:
        print_metrics_table(results, f"{loaded.name} on {setups[0].plant}", list(failures))
        for result in results:
            flag = friction_flag(result.metrics)
            if flag:
                stdout.print(f"flag: {result.setup.controller}: {flag}: more than any tire "
                             "gives (the single-track plant's tire_law = \"fiala\" saturates)",
                             markup=False, highlight=False, soft_wrap=True)
        for folder in folders:
            stdout.print(f"wrote {folder}")
    if explicit:  # a run the user asked for failed: one line each, exit 1
        if len(failures) == 1 and not results:
            raise next(iter(failures.values()))
        for failure in failures.values():
            stderr.print(f"error: {printable(failure)}", markup=False, highlight=False,
                         soft_wrap=True)
        if failures:
            raise SystemExit(RunFailed.exit_code)
    elif not results:  # the default comparison produced nothing at all
        raise next(iter(failures.values()))
    else:
        for failure in failures.values():
            stdout.print(f"failed: {printable(failure)}", markup=False, highlight=False,
                         soft_wrap=True)


def _check_names(plant: str, controller: str, import_plugin: bool = True) -> None:
    problem = unknown_plant(plant) or unknown_controller(controller, import_plugin)
    if problem:
        raise LkbenchError(problem)


@app.command()
def sweep(
    file: Annotated[str, typer.Argument(help="sweep name in scenarios/sweeps/ or a TOML path")],
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: all cores)")
    ] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("runs"),
    scheduler: Annotated[
        str | None,
        typer.Option(help="run on a dask.distributed cluster at this address (tcp://HOST:PORT)"),
    ] = None,
    allow_plugins: AllowPlugins = False,
) -> None:
    """Run every point of a sweep in parallel; resumes where an earlier invocation stopped."""
    from lkbench.outputs import check_output_folder
    from lkbench.study.dask_backend import DaskSubmitter
    from lkbench.study.sweep import run_sweep, sweep_folder
    from lkbench.study.sweep_spec import load_sweep

    check_output_folder(out)
    _allow_plugins(allow_plugins)
    loaded = load_sweep(file, sorted(CONTROLLERS))
    for name in loaded.spec.controllers or ():
        check_plugin_allowed(name, loaded.source, "controllers")
    for run_ in loaded.runs:  # plugins are imported by the runs, each its own failure
        _check_names(run_.plant or default_plant(), run_.controller, import_plugin=False)
    submitter = DaskSubmitter(scheduler) if scheduler else None
    progress = LazyProgress()
    callback = progress.task(f"sweep {loaded.name}")
    try:
        outcome = run_sweep(loaded, out, workers or os.cpu_count() or 1, callback, submitter)
    except KeyboardInterrupt:
        progress.close()
        folder = sweep_folder(loaded, out)
        stderr.print(f"interrupted: finished runs are kept in {folder}; run the same "
                     "command again to resume", markup=False)
        raise SystemExit(130) from None
    finally:
        if submitter is not None:
            submitter.close()
    progress.close()
    if outcome.ignored:
        stderr.print(f"warning: {outcome.folder / 'runs.jsonl'}: {outcome.ignored} line(s) "
                     "that are not records of lkbench were ignored; their runs were done "
                     "again", markup=False, highlight=False, soft_wrap=True)
    stdout.print(
        f"{outcome.total} runs: {outcome.skipped} already done, {outcome.ran} run now, "
        f"{outcome.failed} failed; results in {outcome.folder}"
    )


@app.command("reproduce")
def reproduce_command(
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: all cores)")
    ] = None,
    cache: Annotated[
        Path, typer.Option(help="where the sweep records and time series are kept")
    ] = Path("runs") / "reproduce",
    out: Annotated[
        Path, typer.Option(help="where the tables, figures and golden metrics are written")
    ] = Path("results"),
    report: Annotated[
        Path | None,
        typer.Option(help="the Markdown report (default OUT/results.md; the project's page "
                          "is docs/results.md)"),
    ] = None,
    update_golden: Annotated[
        bool, typer.Option("--update-golden", help="also write OUT/golden/metrics.json")
    ] = False,
    overrides: Annotated[
        list[str] | None, typer.Option("--set", help="override a key in every run")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="run on a dask.distributed cluster at this address (tcp://HOST:PORT)"),
    ] = None,
) -> None:
    """Regenerate the paper's Tables 1-4, the J-turn, the designs and the standard
    manoeuvres in OUT (default ./results) and the Markdown report."""
    from lkbench.outputs import check_output_file, check_output_folder
    from lkbench.study.claims import CLAIM_NOTES, FINDINGS
    from lkbench.study.golden import write_golden
    from lkbench.study.report import read_calibration, write_results_doc
    from lkbench.study.reproduce import reproduce_header

    report_file = report if report is not None else out / "results.md"
    check_output_folder(out)
    check_output_folder(cache, "--cache")
    check_output_file(report_file, "--report")
    start = time.perf_counter()
    outcome = _reproduce_into(cache, out, workers, overrides, scheduler=scheduler)
    wall = time.perf_counter() - start
    write_results_doc(outcome.tables, report_file,
                      reproduce_header(outcome, wall, workers or os.cpu_count() or 1),
                      CLAIM_NOTES,
                      read_calibration(out / "tables"),
                      FINDINGS)
    if update_golden:
        golden = out / "golden" / "metrics.json"
        write_golden(outcome.tables, golden)
        stdout.print(f"wrote {golden}")
    stdout.print(f"tables in {out / 'tables'}, {len(outcome.figures)} figures under "
                 f"{out}, report in {report_file} ({wall:.1f} s)")


@app.command()
def check(
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: all cores)")
    ] = None,
    overrides: Annotated[
        list[str] | None, typer.Option("--set", help="override a key in every run")
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option("--only", help=f"check only these tables ({', '.join(TABLES)})"),
    ] = None,
    golden_file: Annotated[
        Path | None,
        typer.Option("--golden", help="golden metrics file (default: the one lkbench ships)"),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="run on a dask.distributed cluster at this address (tcp://HOST:PORT)"),
    ] = None,
) -> None:
    """Regenerate every metric from scratch and compare with the golden metrics (exit 1 if
    moved beyond a metric's tolerance: tolerances.json next to the golden file, else the
    shipped one)."""
    from lkbench.study.golden import compare, read_golden, read_tolerances, tables_to_json

    golden_path = golden_file if golden_file is not None else shipped_golden_file()
    beside = golden_path.parent / "tolerances.json"
    tolerances = read_tolerances(beside if beside.exists() else shipped_tolerances_file())
    unknown = sorted(set(only or ()) - set(TABLES))
    if unknown:
        raise LkbenchError(f"--only: unknown table {unknown[0]!r} (known: {', '.join(TABLES)})")
    selected = tuple(only) if only else TABLES
    golden = {k: v for k, v in read_golden(golden_path).items() if k in selected}
    with tempfile.TemporaryDirectory(prefix="lkbench-check-") as scratch:
        outcome = _reproduce_into(Path(scratch) / "cache", Path(scratch) / "results", workers,
                                  overrides, selected, scheduler, figures=False)
    diffs = compare(tables_to_json(outcome.tables), golden, tolerances)
    if diffs:
        for diff in diffs:
            stdout.print(f"moved: {diff}", markup=False, highlight=False, soft_wrap=True)
        stdout.print(f"check failed: {len(diffs)} difference(s) from {golden_path}")
        raise SystemExit(1)
    count = sum(len(rows) for rows in golden.values())
    stdout.print(f"check passed: {count} rows in {len(golden)} tables match {golden_path}")


def _reproduce_into(
    cache: Path, results: Path, workers: int | None, overrides: list[str] | None,
    only: tuple[str, ...] = TABLES, scheduler: str | None = None, figures: bool = True,
) -> Reproduction:
    from lkbench.study.dask_backend import DaskSubmitter
    from lkbench.study.reproduce import load_paper_sweeps, reproduce

    for sweep_ in load_paper_sweeps(overrides):
        for run_ in sweep_.runs:
            _check_names(run_.plant or default_plant(), run_.controller)
    submitter = DaskSubmitter(scheduler) if scheduler else None
    progress = LazyProgress()
    try:
        return reproduce(cache, results, workers or os.cpu_count() or 1, overrides,
                         progress.task("reproduce"), only, submitter, figures)
    finally:
        progress.close()
        if submitter is not None:
            submitter.close()


@app.command("jturn")
def jturn_command(
    scenario: Annotated[str, typer.Argument(help="J-turn file in scenarios/ or a path")] = "jturn",
    out: Annotated[Path, typer.Option(help="output directory")] = Path("runs"),
) -> None:
    """Open-loop J-turn on every model (paper Fig. 3): DIR/jturn/{jturn.json, fig3_jturn.png}."""
    from lkbench.maneuvers.jturn import run_study
    from lkbench.outputs import check_output_folder, folder_name, output_path

    check_output_folder(out)
    target = output_path(out, folder_name(Path(scenario).stem))
    summary = run_study(scenario, target)
    for case, result in summary["cases"].items():
        table = Table(title=f"J-turn {case} at {summary['speed_m_s']:g} m/s")
        table.add_column("metric")
        for label in result["models"]:
            table.add_column(label, justify="right")
        for metric in next(iter(result["models"].values())):
            values = [m.get(metric) for m in result["models"].values()]
            table.add_row(metric, *(_format(math.nan if v is None else v) for v in values))
        stdout.print(table)
    stdout.print(f"wrote {target}")


@app.command("maneuver")
def maneuver_command(
    name: Annotated[str, typer.Argument(help="manoeuvre file in scenarios/maneuvers/ or a path")],
    plant: Annotated[
        list[str] | None, typer.Option(help="run only the models on this plant (repeatable)")
    ] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("runs"),
    allow_plugins: AllowPlugins = False,
) -> None:
    """A standard test procedure (ISO 7401, ISO 4138, sine with dwell) on its models:
    DIR/<name>/{summary.json, CSVs, figures}."""
    from lkbench.maneuvers.procedure import flat_metrics, run_maneuver
    from lkbench.outputs import check_output_folder, folder_name, output_path

    check_output_folder(out)
    _allow_plugins(allow_plugins)
    target = output_path(out, folder_name(Path(name).stem))
    summary = run_maneuver(name, target, plant)
    metrics = flat_metrics(summary)
    table = Table(title=f"{summary['maneuver']} ({summary['procedure']})")
    table.add_column("metric")
    for label in metrics:
        table.add_column(label, justify="right")
    for key in dict.fromkeys(k for values in metrics.values() for k in values):
        cells = [metrics[label].get(key) for label in metrics]
        table.add_row(key, *(_cell(v) for v in cells))
    stdout.print(table)
    stdout.print(f"wrote {target}")


def _cell(value: float | bool | None) -> str:
    if isinstance(value, bool):
        return "pass" if value else "FAIL"
    return _format(math.nan if value is None else value)


@app.command("design")
def design_command(
    controller: Annotated[str, typer.Argument(help="H∞ controller: heading_hinf or proposed_hinf")],
    scenario: Annotated[
        str, typer.Option(help="scenario whose vehicle, speed, L and rate the design uses")
    ] = "circle_300",
    overrides: Annotated[
        list[str] | None, typer.Option("--set", help="override a scenario key")
    ] = None,
    out: Annotated[Path, typer.Option(help="where Fig. 6 is written")] = Path("runs/design"),
    as_json: Annotated[bool, typer.Option("--json", help="print the report as JSON")] = False,
) -> None:
    """Design an H∞ controller: γ_opt, γ, order, poles, verified H∞ norm; write Fig. 6."""
    from lkbench.outputs import check_output_folder, output_path
    from lkbench.scenario.config import load_scenario
    from lkbench.study import design

    check_output_folder(out)
    loaded = load_scenario(scenario, overrides)
    context = design.scenario_context(loaded, controller)
    report = design.design_report(controller, context)
    figure = design.write_bode_figure(context, output_path(out, f"{loaded.name}_fig6_bode.png"))
    report["figure"] = str(figure)
    if as_json:
        sys.stdout.write(json.dumps(report, indent=2) + "\n")
        return
    for key in ("backoff", "gamma_opt", "gamma", "closed_loop_hinf_norm",
                "paper_closed_loop_hinf_norm", "controller_order", "controller_strictly_proper",
                "controller_stable", "closed_loop_stable", "sampled_loop_stable",
                "vehicle_loop_slowest_mode_rad_s", "solve_time_s"):
        stdout.print(f"{key:28s} {report[key]}")
    for key in ("controller_poles", "closed_loop_poles"):
        poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in report[key])
        stdout.print(f"{key:28s} {poles}")
    gain = report["controller_gain"]
    pairs = zip(gain["omega_rad_s"], gain["sigma_max"], strict=True)
    gains = ", ".join(f"{g:.4g} at {w:g}" for w, g in pairs)
    stdout.print(f"{'|K(jω)| at ω (rad/s)':28s} {gains}")
    stdout.print(f"wrote {figure}")


@app.command("calibrate")
def calibrate_command(
    plant: Annotated[str, typer.Option(help="plant the cubic-curve runs use")] = "single_track",
    out: Annotated[
        Path, typer.Option(
            help="writes OUT/tables/calibration{,_candidates,_evidence,_readings}.csv")
    ] = Path("results"),
    grid_step: Annotated[
        float, typer.Option(min=0.5, help="coarse-grid step of L in m (shift length: twice it)")
    ] = 5.0,
    refine_evals: Annotated[
        int, typer.Option(min=0, help="model runs of each local refinement (0: grid only)")
    ] = 60,
    circle_grid_step: Annotated[
        float, typer.Option(min=0.5, help="coarse-grid step of a circle L in m (22 runs each)")
    ] = 10.0,
    circle_refine_evals: Annotated[
        int, typer.Option(min=0, help="L values of each circle refinement (0: grid only)")
    ] = 16,
    tolerance: Annotated[
        float | None, typer.Option(min=0.0, help="relative model tolerance rho of the "
                                              "evidence rule (default: TOLERANCE, docs/model.md)")
    ] = None,
) -> None:
    """Fit the preview distance, the lane-change form and the metric readings the paper
    leaves open to every cubic-curve number of the paper, and report which hypothesis
    (one L shared, per scenario, per table) the evidence supports (docs/model.md)."""
    from lkbench.study import calibrate as cal

    _check_names(plant, "cubic")
    space = cal.SearchSpace(preview_step_m=grid_step, shift_step_m=2.0 * grid_step,
                            refine_evals=refine_evals, circle_step_m=circle_grid_step,
                            circle_refine_evals=circle_refine_evals)
    tolerance = cal.TOLERANCE if tolerance is None else tolerance
    start = time.perf_counter()
    fit = cal.calibrate(plant, space, tolerance=tolerance)
    wall = time.perf_counter() - start
    table = cal.calibration_table(fit)
    shown = Table(title=f"calibration on {plant} (objective: chi^2 of z = (model - paper) / sigma)")
    for column in table.columns:
        shown.add_column(column, justify="left" if column in ("item", "kind") else "right")
    for row in table.itertuples(index=False):
        shown.add_row(*(_cell_value(v) for v in row))
    stdout.print(shown)
    for problem in cal.scenario_differences(fit):
        stdout.print(f"differs: {problem}", markup=False, highlight=False, soft_wrap=True)
    verdict = fit.verdict
    stdout.print(f"verdict: {verdict.name if verdict else 'no hypothesis'} supported at "
                 f"tolerance {tolerance:g}, significance {cal.SIGNIFICANCE:g}",
                 markup=False, highlight=False)
    paths = cal.write_calibration(fit, out)
    stdout.print(f"wrote {', '.join(map(str, paths))} ({fit.runs} runs, "
                 f"{fit.failed_runs} diverged, {wall:.1f} s)")


def _cell_value(value: object) -> str:
    if isinstance(value, float):
        return "—" if math.isnan(value) else f"{value:.4g}"
    return "—" if value is None else str(value)


@app.command("leaderboard")
def leaderboard_command(
    plant: Annotated[
        list[str] | None,
        typer.Option(help="plant name (repeatable: ranks per plant and their agreement); "
                          "default: the most faithful registered"),
    ] = None,
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: all cores)")
    ] = None,
    out: Annotated[Path, typer.Option(help="output directory")] = Path("runs"),
) -> None:
    """Every registered controller on every scenario: OUT/leaderboard.{csv,md}; on several
    plants also OUT/ranks.csv and OUT/rank_agreement.csv (Kendall's tau)."""
    from lkbench.outputs import check_output_folder, output_path
    from lkbench.study import leaderboard

    check_output_folder(out)
    controllers = sorted(CONTROLLERS)
    plants = list(dict.fromkeys(plant or [default_plant()]))
    for chosen_plant in plants:
        for name in controllers:
            _check_names(chosen_plant, name)
    progress = LazyProgress()
    start = time.perf_counter()
    cache, jobs, task = (output_path(out, "leaderboard"), workers or os.cpu_count() or 1,
                         progress.task("leaderboard"))
    try:
        if len(plants) == 1:
            table, agreement = leaderboard.leaderboard(controllers, plants[0], cache, jobs,
                                                       task), None
        else:
            table, agreement = leaderboard.leaderboard_plants(controllers, plants, cache, jobs,
                                                              task)
    finally:
        progress.close()
    paths = leaderboard.write(table, out, agreement)
    stdout.print(paths[-1].read_text(encoding="utf-8"), markup=False, highlight=False)
    written = ", ".join(map(str, paths[:-1])) + f" and {paths[-1]}"
    stdout.print(f"wrote {written} ({time.perf_counter() - start:.1f} s)")


@app.command("render")
def render_command(
    run_dir: Annotated[Path, typer.Argument(help="run directory of a multibody run")],
    out: Annotated[
        Path | None, typer.Option(help="video file, .gif or .mp4 (default RUN_DIR/render.gif)")
    ] = None,
    fps: Annotated[float, typer.Option(help="frames per second")] = 30.0,
    width: Annotated[int, typer.Option(help="image width [pixels]")] = 640,
    height: Annotated[int, typer.Option(help="image height [pixels]")] = 360,
    camera: Annotated[str, typer.Option(help="chase (behind the car) or top (from above)")] = (
        "chase"
    ),
) -> None:
    """Offscreen video of a multibody run with its target lane (see docs/render.md)."""
    from lkbench.outputs import check_output_file, output_path
    from lkbench.replay.render import (
        RenderOptions,
        check_frame_count,
        frame_count,
        load_replay,
        render_frames,
    )
    from lkbench.replay.video import video_writer, write_video

    options = RenderOptions(fps, width, height, camera)
    options.check()
    target = out if out is not None else output_path(run_dir, "render.gif")
    check_output_file(target)
    writer = video_writer(target, width, height)
    replay = load_replay(run_dir)
    check_frame_count(replay, options)
    progress = LazyProgress()
    start = time.perf_counter()
    try:
        frames = render_frames(replay, options, progress.task(f"render {run_dir}"))
        write_video(target, writer, frames, fps)
    finally:
        progress.close()
    count = frame_count(replay, options)
    stdout.print(f"wrote {target} ({count} frames, {time.perf_counter() - start:.1f} s)")


@app.command("list")
def list_names() -> None:
    """List the scenarios, plants and controllers that are available."""
    from lkbench.scenario.names import maneuver_names, scenario_names, study_names, sweep_names

    stdout.print("scenarios:   " + ", ".join(scenario_names()))
    stdout.print("J-turns:     " + ", ".join(study_names()) + "  (lkbench jturn NAME)")
    stdout.print("manoeuvres:  " + ", ".join(maneuver_names()) + "  (lkbench maneuver NAME)")
    stdout.print("sweeps:      " + ", ".join(sweep_names()))
    stdout.print("plants:      " + ", ".join(sorted(PLANTS)))
    stdout.print("controllers: " + ", ".join(sorted(CONTROLLERS)))


def printable(message: object) -> str:
    """``message`` on one line: a character that is not printable (a line break, NUL, an
    escape sequence a file or --set brought in) is written as its Python escape."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in str(message))


def main() -> None:
    """Console-script entry point: one-line errors, exit code 2 (bad input) or 1."""
    try:
        app()
    except LkbenchError as exc:
        _error(printable(exc))
        raise SystemExit(exc.exit_code) from None
    except OSError as exc:  # the system refused a read or write that no check foresaw
        where = f"{exc.filename}: " if exc.filename else ""
        _error(f"{where}{exc.strerror or type(exc).__name__}")
        raise SystemExit(1) from None


def _error(message: str) -> None:
    stderr.print(f"error: {' '.join(message.split())}", markup=False, highlight=False,
                 soft_wrap=True)
