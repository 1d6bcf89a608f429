"""Figures of single runs: path vs lane, lateral offset, steering angle, yaw rate."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from lkbench.outputs import atomic_file
from lkbench.scenario.gates import Gate
from lkbench.scenario.road import Road, lane_polyline


def plot_runs(runs: dict[str, pd.DataFrame], road: Road, title: str, path: Path,
              gates: Sequence[Gate] = (), left_out: Sequence[str] = ()) -> None:
    """:func:`run_figure` written to ``path`` as PNG (atomically)."""
    with atomic_file(path) as staging:
        run_figure(runs, road, title, gates, left_out).savefig(staging, dpi=110)


def run_figure(runs: dict[str, pd.DataFrame], road: Road, title: str,
               gates: Sequence[Gate] = (), left_out: Sequence[str] = ()) -> Figure:
    """One figure comparing runs (label -> time series) on the same scenario.

    The cone lines of ``gates`` (a gated course) are drawn on the path; ``left_out``
    names runs that are not drawn (failed ones), and the figure says so.
    """
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    axes = fig.subplots(2, 2)
    ax_path, ax_offset, ax_steer, ax_yaw = axes.ravel()
    first = next(iter(runs.values()))
    lane = lane_polyline(road, first["lane_station_m"].to_numpy(), first["lane_shift_m"].to_numpy())
    ax_path.plot(lane[:, 0], lane[:, 1], color="0.6", lw=3, label="target lane")
    cone_lines = [((g.x_start, g.x_end), (y, y)) for g in gates for y in (g.y_right, g.y_left)]
    for k, (xs, ys) in enumerate(cone_lines):
        ax_path.plot(xs, ys, color="tab:orange", lw=1.5, marker="^",
                     label="cone lines" if k == 0 else None)
    for label, frame in runs.items():
        t = frame["time_s"]
        ax_path.plot(frame["x_m"], frame["y_m"], label=label)
        ax_offset.plot(t, frame["lane_offset_m"], label=label)
        ax_steer.plot(t, np.degrees(frame["steer_rad"]), label=label)
        ax_yaw.plot(t, np.degrees(frame["yaw_rate_rad_s"]), label=label)
    ax_path.set(xlabel="X [m]", ylabel="Y [m]", title="path (CG) and target lane")
    ax_offset.set(xlabel="time [s]", ylabel="CG offset from lane [m] (left > 0)",
                  title="lateral offset")
    ax_steer.set(xlabel="time [s]", ylabel="road-wheel angle [deg]", title="steering angle")
    ax_yaw.set(xlabel="time [s]", ylabel="yaw rate [deg/s]", title="yaw rate")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    if left_out:
        title += "\nnot shown (run failed): " + ", ".join(left_out)
    fig.suptitle(title)
    return fig
