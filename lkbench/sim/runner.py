"""One run end to end: simulate, compute metrics, write the run directory.

Run directories are ``DIR/<scenario>/<plant>/<controller>/``; a comparison of several
controllers on one plant is ``DIR/<scenario>/<plant>/comparison.png``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from lkbench.outputs import atomic_file, folder_name, output_path, write_directory_atomically
from lkbench.registry import display_name
from lkbench.replay.trajectory import TRAJECTORY_FILE, Trajectory, TrajectoryRecorder
from lkbench.results import json_safe, versions, write_json, write_toml
from lkbench.scenario.config import Scenario
from lkbench.sim.loop import ProgressCallback, RunSetup, simulate_run
from lkbench.sim.metrics import compute_metrics, settings_for

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True)
class RunResult:
    """A finished closed-loop run.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario that was run.
    setup : RunSetup
        The plant, controller and noise seed of the run.
    timeseries : pandas.DataFrame
        One row per control period (columns with units in their names: ``time_s``,
        ``x_m``, ``y_m``, ``steer_rad``, ``lane_offset_m``, ...; ``docs/metrics.md``).
    metrics : dict of str to float
        Metric name (unit in the name) -> value; NaN where undefined.
    wall_time : float
        Wall time of the simulation [s].
    trajectory : Trajectory or None
        The recorded MuJoCo ``qpos`` of a multi-body run (for ``lkbench render``).
    tuning : dict of str to float
        The controller's parameters (``SimulatedRun.tuning``: its preview distance and
        its own settings).
    """

    scenario: Scenario
    setup: RunSetup
    timeseries: pd.DataFrame
    metrics: dict[str, float]
    wall_time: float
    trajectory: Trajectory | None = None
    tuning: dict[str, float] = field(default_factory=dict)

    @property
    def config(self) -> dict[str, Any]:
        """The resolved scenario (as written to ``config.toml``; see :meth:`resolved_config`)."""
        return self.resolved_config()

    def plot(self) -> Figure:
        """The run's figure (path vs lane, lateral offset, steering angle, yaw rate)."""
        return comparison_figure([self])

    def resolved_config(self) -> dict[str, Any]:
        """The scenario with every default filled in and the run's own choices set; a
        vehicle file is given by its absolute path, so the run directory stands alone."""
        config = self.scenario.to_dict()
        config.update(plant=self.setup.plant, controller=self.setup.controller,
                      seed=self.setup.seed)
        if "vehicle_file" in config:  # relative to the scenario, not to the run directory
            config["vehicle_file"] = str(self.scenario.vehicle_file.resolve())
        return config


def run_one(
    scenario: Scenario, setup: RunSetup, progress: ProgressCallback | None = None
) -> RunResult:
    """Simulate one run and compute its metrics (nothing is written)."""
    start = time.perf_counter()
    recorder = TrajectoryRecorder()
    frame, tuning = simulate_run(scenario, setup, progress, recorder)
    metrics = compute_metrics(frame, settings_for(scenario))
    return RunResult(scenario, setup, frame, metrics, time.perf_counter() - start,
                     recorder.trajectory(), tuning)


def plant_folder(out_dir: Path, scenario: Scenario, plant: str) -> Path:
    """``out_dir/<scenario>/<plant>/``: where the runs of one scenario on one plant go."""
    return output_path(out_dir, scenario.name, folder_name(plant))


def run_folder(out_dir: Path, scenario: Scenario, setup: RunSetup) -> Path:
    """``out_dir/<scenario>/<plant>/<controller>/``: the folder of one run."""
    return output_path(plant_folder(out_dir, scenario, setup.plant),
                       folder_name(setup.controller))


def write_run(result: RunResult, out_dir: Path) -> Path:
    """Write ``out_dir/<scenario>/<plant>/<controller>/`` and return that path; an
    existing folder there is replaced only if lkbench wrote it (``lkbench.outputs``)."""
    target = run_folder(out_dir, result.scenario, result.setup)

    def fill(folder: Path) -> None:
        write_toml(folder / "config.toml", result.resolved_config())
        result.timeseries.to_csv(folder / "timeseries.csv", index=False)
        if result.trajectory is not None:
            result.trajectory.save(folder / TRAJECTORY_FILE)
        write_json(folder / "metrics.json", json_safe(result.metrics))
        write_json(folder / "run.json", {
            "scenario": result.scenario.name, "plant": result.setup.plant,
            "controller": result.setup.controller, "seed": result.setup.seed,
            "tuning": result.tuning, "wall_time_s": round(result.wall_time, 4),
            "versions": versions(),
        })  # fmt: skip
        result.plot().savefig(folder / "figure.png", dpi=110)

    write_directory_atomically(target, fill)
    return target


def comparison_figure(results: list[RunResult], failed: Sequence[str] = ()) -> Figure:
    """One figure of several controllers' runs of one scenario on one plant, labelled
    with display names; ``failed`` controllers are named on the figure as left out."""
    from lkbench.sim.plots import run_figure  # matplotlib: only where a figure is drawn

    first = results[0]
    course = first.scenario.course
    names = [display_name(r.setup.controller) for r in results]
    title = f"{first.scenario.name} on {first.setup.plant}: " + ", ".join(names)
    return run_figure({name: r.timeseries for name, r in zip(names, results, strict=True)},
                      first.scenario.build_road(), title, course.gates if course else (),
                      [display_name(name) for name in failed])


def comparison_path(out_dir: Path, scenario: Scenario, plant: str) -> Path:
    """``out_dir/<scenario>/<plant>/comparison.png``."""
    return output_path(plant_folder(out_dir, scenario, plant), "comparison.png")


def write_comparison(results: list[RunResult], failed: Sequence[str], out_dir: Path) -> Path:
    """``comparison.png`` of several runs beside their run folders; returns its path."""
    first = results[0]
    path = comparison_path(out_dir, first.scenario, first.setup.plant)
    with atomic_file(path) as staging:
        comparison_figure(results, failed).savefig(staging, dpi=110)
    return path


def metrics_table(results: list[RunResult]) -> pd.DataFrame:
    """Metrics as rows, controllers as columns (the layout of the paper's Table 1)."""
    return pd.DataFrame({r.setup.controller: r.metrics for r in results})
