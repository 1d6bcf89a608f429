"""The Python API: what ``lkbench run``, ``sweep`` and ``design`` do, as functions.

Every function raises :class:`lkbench.errors.LkbenchError` for bad input (its message is
the one line the CLI prints) and :class:`lkbench.errors.RunFailed` for a run that starts
but cannot finish. See ``docs/python-api.md`` for a guide.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from lkbench.errors import LkbenchError
from lkbench.outputs import check_output_folder, check_replaceable
from lkbench.registry import (
    CONTROLLERS,
    check_option_tables,
    check_plugin_allowed,
    default_plant,
    unknown_controller,
    unknown_plant,
)
from lkbench.scenario.config import Scenario, check_seed, override_strings
from lkbench.scenario.config import load_scenario as _load_scenario
from lkbench.sim.loop import resolve_setup
from lkbench.sim.runner import RunResult, run_folder, run_one, write_run
from lkbench.study.sweep import aggregate_table, read_records, run_sweep, sweep_folder
from lkbench.study.sweep_spec import load_sweep

__all__ = ["RunResult", "SweepResult", "design", "load_scenario", "run", "sweep"]

Overrides = Mapping[str, Any]
"""Dotted scenario key -> value, e.g. ``{"noise.yaw_deg": 1.0}`` (as ``--set``)."""


def load_scenario(scenario: str | os.PathLike[str], overrides: Overrides | None = None) -> Scenario:
    """Read and validate a scenario.

    Parameters
    ----------
    scenario : str or path-like
        A shipped scenario's name (``"lane_change"``, ``"circle_300"``, ...; see
        ``lkbench list``) or the path of a TOML scenario file.
    overrides : mapping of str to value, optional
        Dotted keys to set, validated like the file, e.g. ``{"noise.yaw_deg": 1.0}``.

    Returns
    -------
    Scenario
        The validated scenario; ``.spec`` holds every key with its default filled in.

    Raises
    ------
    LkbenchError
        The file is missing or a key is unknown, of the wrong type or out of range.
    """
    return _load_scenario(str(scenario), override_strings(overrides))


def run(
    scenario: str | os.PathLike[str] | Scenario,
    controller: str | None = None,
    plant: str | None = None,
    overrides: Overrides | None = None,
    seed: int | None = None,
    out: str | os.PathLike[str] | None = None,
    allow_plugins: bool = False,
) -> RunResult:
    """Run one controller on one scenario in closed loop.

    Parameters
    ----------
    scenario : str, path-like or Scenario
        A scenario name, a TOML path or a scenario from :func:`load_scenario`.
    controller : str, optional
        A registered controller (``lkbench list``) or a plugin ``"module:attribute"``;
        default: the scenario's ``controller`` key.
    plant : str, optional
        ``"multibody"`` or ``"single_track"`` (or a registered plugin plant); default:
        the scenario's ``plant`` key, else the most faithful plant installed.
    overrides : mapping of str to value, optional
        Dotted scenario keys to set (only with a name or path).
    seed : int, optional
        Seed of the sensor-noise generator; default: the scenario's.
    out : path-like, optional
        If given, the run directory ``out/<scenario>/<plant>/<controller>/`` is written
        as ``lkbench run`` writes it.
    allow_plugins : bool
        Let the scenario file name a plugin controller (``controller = "module:Class"``);
        a ``controller`` argument needs no permission (as ``--allow-plugins``).

    Returns
    -------
    RunResult
        ``.timeseries`` (DataFrame, one row per control period), ``.metrics`` (dict,
        units in the names), ``.config`` (the resolved scenario) and ``.plot()``.

    Raises
    ------
    LkbenchError
        Bad input: unknown scenario, key, plant or controller.
    RunFailed
        The run started but could not finish (e.g. the car left the lane).

    Examples
    --------
    >>> import lkbench
    >>> result = lkbench.run("lane_change", controller="cubic", plant="single_track")
    >>> round(result.metrics["delta_max_deg"], 1) > 0
    True
    """
    check_seed(seed, "seed")
    if out is not None:
        check_output_folder(Path(out), "out")
    if isinstance(scenario, Scenario):
        if overrides:
            raise LkbenchError("overrides: give them to load_scenario() with a Scenario")
        loaded = scenario
    else:
        loaded = load_scenario(scenario, overrides)
    check_option_tables(loaded)
    if controller is None and loaded.spec.controller is not None:
        check_plugin_allowed(loaded.spec.controller, loaded.source, "controller", allow_plugins)
    setup = resolve_setup(loaded, controller, plant, seed)
    problem = unknown_plant(setup.plant) or unknown_controller(setup.controller)
    if problem:
        raise LkbenchError(problem)
    if out is not None:
        check_replaceable(run_folder(Path(out), loaded, setup))
    result = run_one(loaded, setup)
    if out is not None:
        write_run(result, Path(out))
    return result


@dataclass(frozen=True)
class SweepResult:
    """What a sweep left in its folder.

    Attributes
    ----------
    table : pandas.DataFrame
        The aggregate table: one row per run (grid point, controller, seed, status,
        metrics), as ``aggregate.csv``.
    folder : pathlib.Path
        ``out/sweeps/<name>/`` with ``runs.jsonl`` and the aggregate files.
    ran, skipped, failed : int
        Runs simulated now, taken from an earlier invocation, and failed.
    """

    table: pd.DataFrame
    folder: Path
    ran: int
    skipped: int
    failed: int


def sweep(
    sweep_file: str | os.PathLike[str],
    workers: int | None = None,
    out: str | os.PathLike[str] = "runs",
    overrides: Overrides | None = None,
    scheduler: str | None = None,
    allow_plugins: bool = False,
) -> SweepResult:
    """Run every point of a sweep file in parallel (resumable, as ``lkbench sweep``).

    Parameters
    ----------
    sweep_file : str or path-like
        A shipped sweep's name (``"paper_mass"``, ...) or the path of a sweep file.
    workers : int, optional
        Local worker processes; default: all cores.
    out : path-like
        Output directory; the sweep writes ``out/sweeps/<name>/``.
    overrides : mapping of str to value, optional
        Dotted scenario keys set in every run.
    scheduler : str, optional
        Address of a ``dask.distributed`` scheduler (``tcp://HOST:PORT``) to run on.
    allow_plugins : bool
        Let the sweep file name plugin controllers (``module:Class``), as
        ``--allow-plugins``. They are imported by the runs: one that fails to import is
        a failed run.

    Returns
    -------
    SweepResult
        The aggregate table and the counts.
    """
    check_output_folder(Path(out), "out")
    loaded = load_sweep(str(sweep_file), list(CONTROLLERS), override_strings(overrides))
    for name in loaded.spec.controllers or ():
        check_plugin_allowed(name, loaded.source, "controllers", allow_plugins)
    for run_ in loaded.runs:
        problem = unknown_plant(run_.plant or default_plant()) or unknown_controller(
            run_.controller, import_plugin=False)
        if problem:
            raise LkbenchError(problem)
    submitter = None
    if scheduler is not None:
        from lkbench.study.dask_backend import DaskSubmitter

        submitter = DaskSubmitter(scheduler)
    try:
        outcome = run_sweep(loaded, Path(out), workers or os.cpu_count() or 1, None, submitter)
    finally:
        if submitter is not None:
            submitter.close()
    records = read_records(sweep_folder(loaded, Path(out)) / "runs.jsonl")
    return SweepResult(aggregate_table(loaded, records), outcome.folder, outcome.ran,
                       outcome.skipped, outcome.failed)


def design(
    controller: str, scenario: str | os.PathLike[str] = "circle_300",
    overrides: Overrides | None = None,
) -> dict[str, Any]:
    """Design an H∞ controller as ``lkbench design --json`` does.

    Parameters
    ----------
    controller : {"heading_hinf", "proposed_hinf"}
        The controller to design.
    scenario : str or path-like
        The scenario whose vehicle, speed, preview distance and control rate the
        design uses.
    overrides : mapping of str to value, optional
        Dotted scenario keys to set first.

    Returns
    -------
    dict
        γ_opt and γ, the independently computed closed-loop H∞ norm, controller order,
        closed-loop poles and stability, solver status and times, and the steady-state
        response to a constant curvature (``docs/control.md``).
    """
    from lkbench.study import design as design_module

    loaded = load_scenario(scenario, overrides)
    return design_module.design_report(controller,
                                       design_module.scenario_context(loaded, controller))
