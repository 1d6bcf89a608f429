"""ISO 4138 steady-state circular driving, constant-radius method with discrete speeds.

As run here (docs/maneuvers/iso4138.md): at every speed of ``speeds_m_s`` a
closed-loop run (the ``controller`` is the driver) follows a straight lead-in and then
a circle of ``radius_m``; the steady-state values are the means over the last
``steady_window_s`` of the run. Per speed: lateral acceleration a_y, steering-wheel
angle delta_H (the road-wheel command times the steering ratio), path curvature
1/R = yaw rate / speed, CG sideslip angle beta. Gradients over the points with
a_y <= ``fit_max_lateral_acceleration_m_s2`` (least-squares lines):

- understeer gradient U = d(delta_H / i_s)/d a_y - l d(1/R)/d a_y  [rad/(m/s^2)]
  (the second term corrects for the driven radius not being exactly constant);
- sideslip-angle gradient d beta / d a_y  [rad/(m/s^2)];
- steering-wheel angle gradient d delta_H / d a_y  [deg/(m/s^2)].

Each point from the second on also carries the local understeer gradient, the finite
difference to the previous point: it shows how the gradient grows with a_y beyond the
linear range.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from pydantic import Field, model_validator

from lkbench.errors import ConfigError, RunFailed
from lkbench.maneuvers.open_loop import ModelSpec
from lkbench.maneuvers.procedure import (
    Maneuver,
    Positive,
    ProcedureSpec,
    direction_sign,
    failure_context,
    register_procedure,
)
from lkbench.registry import check_plugin_allowed, unknown_controller
from lkbench.results import json_safe
from lkbench.scenario.config import Scenario, scenario_from_dict
from lkbench.sim.loop import RunSetup, simulate
from lkbench.vehicle.params import GRAVITY, load_vehicle_params

LEAD_IN_M = 30.0
"""Straight before the circle [m]."""


class SteadyCircularSpec(ProcedureSpec):
    """Schema of an ``iso4138_constant_radius`` manoeuvre file."""

    procedure: Literal["iso4138_constant_radius"]
    radius_m: Positive = 100.0
    turn: Literal["left", "right"] = "left"
    speeds_m_s: list[Positive] = Field(min_length=3)
    controller: str = "lqr"
    controller_options: dict[str, Any] = Field(default_factory=dict)
    """The driver's ``[controllers.<controller>]`` options (validated by the controller)."""
    preview_distance_m: Positive = 20.0
    duration_s: Positive = 10.0
    steady_window_s: Positive = 2.0
    fit_max_lateral_acceleration_m_s2: Positive = 2.0

    @model_validator(mode="after")
    def _enough_points(self) -> SteadyCircularSpec:
        fitted = [u for u in self.speeds_m_s
                  if u**2 / self.radius_m <= self.fit_max_lateral_acceleration_m_s2]
        if len(fitted) < 2:
            raise ValueError("fewer than 2 speeds lie in the fit range of lateral acceleration")
        if self.steady_window_s >= self.duration_s - LEAD_IN_M / min(self.speeds_m_s):
            raise ValueError("duration_s leaves no steady window on the circle")
        return self


def check_controller(spec: SteadyCircularSpec, source: str) -> None:
    """The driver is a registered controller or an importable plugin (that the user let
    files name: ``check_plugin_allowed``)."""
    check_plugin_allowed(spec.controller, source, "controller")
    problem = unknown_controller(spec.controller)
    if problem:
        raise ConfigError(source, "controller", problem)


def circle_scenario(spec: SteadyCircularSpec, model: ModelSpec, speed: float,
                    source: str, base_dir: Path) -> Scenario:
    """The closed-loop scenario of one speed step."""
    arc = speed * spec.duration_s + 50.0
    return scenario_from_dict({
        "name": f"{spec.name}_{speed:g}",
        "duration_s": spec.duration_s,
        "speed_m_s": speed,
        "vehicle_file": spec.vehicle_file,
        "road": {"segments": [
            {"type": "line", "length_m": LEAD_IN_M},
            {"type": "arc", "length_m": arc, "radius_m": spec.radius_m, "turn": spec.turn},
        ]},
        "control": {"preview_distance_m": spec.preview_distance_m},
        "controllers": {spec.controller: spec.controller_options},
        "plants": {model.plant: model.options},
    }, source, base_dir)  # fmt: skip


def steady_point(run: pd.DataFrame, steady_window: float, steering_ratio: float,
                 sign: float) -> dict[str, float]:
    """Steady-state values of one speed step, signed positive in the turn direction
    (``sign`` +1 for a left turn, -1 for a right turn)."""
    t = run["time_s"].to_numpy()
    window = run[t >= t[-1] - steady_window]
    vx = float(window["vx_m_s"].mean())
    yaw_rate = sign * float(window["yaw_rate_rad_s"].mean())
    delta = sign * float(window["steer_cmd_rad"].mean())
    return {
        "speed_m_s": vx,
        "lateral_acceleration_m_s2": sign * float(window["ay_m_s2"].mean()),
        "steering_wheel_angle_deg": math.degrees(delta) * steering_ratio,
        "road_wheel_angle_deg": math.degrees(delta),
        "path_curvature_1_m": yaw_rate / vx,
        "yaw_rate_deg_s": math.degrees(yaw_rate),
        "sideslip_deg": math.degrees(sign * math.atan2(float(window["vy_m_s"].mean()), vx)),
        "lane_offset_m": sign * float(window["lane_offset_m"].mean()),
    }


def _dynamic_steer(points: pd.DataFrame, wheelbase: float, steering_ratio: float) -> np.ndarray:
    """delta_H / i_s - l / R [rad] of every point: the part of the steer beyond Ackermann."""
    delta = np.radians(points["steering_wheel_angle_deg"].to_numpy()) / steering_ratio
    return delta - wheelbase * points["path_curvature_1_m"].to_numpy()


def local_understeer_gradient(points: pd.DataFrame, wheelbase: float,
                              steering_ratio: float) -> np.ndarray:
    """Finite-difference understeer gradient [rad/(m/s^2)] to the previous point (NaN first)."""
    steer = _dynamic_steer(points, wheelbase, steering_ratio)
    ay = points["lateral_acceleration_m_s2"].to_numpy()
    return np.concatenate([[math.nan], np.diff(steer) / np.diff(ay)])


def gradients(points: pd.DataFrame, wheelbase: float, steering_ratio: float,
              fit_max: float) -> dict[str, float]:
    """Understeer, sideslip and steering-wheel angle gradients (module docstring)."""
    fit = points[points["lateral_acceleration_m_s2"] <= fit_max]
    ay = fit["lateral_acceleration_m_s2"].to_numpy()
    if len(fit) < 2 or np.ptp(ay) <= 0.0:
        raise RunFailed(f"only {len(fit)} measured point(s) with a_y <= {fit_max} m/s^2: "
                        "add speed steps in the fit range")

    def slope(values: np.ndarray) -> float:
        return float(np.polyfit(ay, values, 1)[0])

    understeer = slope(_dynamic_steer(fit, wheelbase, steering_ratio))
    sideslip = slope(np.radians(fit["sideslip_deg"].to_numpy()))
    result = {
        "understeer_gradient_rad_m_s2": understeer,
        "understeer_gradient_deg_g": math.degrees(understeer) * GRAVITY,
        "sideslip_gradient_rad_m_s2": sideslip,
        "sideslip_gradient_deg_g": math.degrees(sideslip) * GRAVITY,
        "steering_wheel_gradient_deg_m_s2": slope(fit["steering_wheel_angle_deg"].to_numpy()),
        "points_fitted": float(len(fit)),
    }
    if understeer > 0:
        result["characteristic_speed_m_s"] = math.sqrt(wheelbase / understeer)
    return result


def run_steady_circular(maneuver: Maneuver, model: ModelSpec, folder: Path) -> dict[str, Any]:
    """Every speed step on one model; the points CSV, run CSVs and a figure into ``folder``."""
    spec: SteadyCircularSpec = maneuver.spec
    check_controller(spec, str(maneuver.path))
    vehicle = load_vehicle_params(maneuver.vehicle_file)
    sign = direction_sign(spec.turn)
    rows = []
    for speed in spec.speeds_m_s:
        scenario = circle_scenario(spec, model, speed, str(maneuver.path), maneuver.path.parent)
        with failure_context(f"{speed:g} m/s"):
            run = simulate(scenario, RunSetup(model.plant, spec.controller, 0))
        run.to_csv(folder / f"{model.label}_{speed:g}.csv", index=False)
        rows.append(steady_point(run, spec.steady_window_s, vehicle.steering_ratio, sign))
    points = pd.DataFrame(rows)
    points["understeer_gradient_local_rad_m_s2"] = local_understeer_gradient(
        points, vehicle.wheelbase, vehicle.steering_ratio)
    points.to_csv(folder / f"{model.label}_points.csv", index=False)
    result = gradients(points, vehicle.wheelbase, vehicle.steering_ratio,
                       spec.fit_max_lateral_acceleration_m_s2)
    _plot(spec, model.label, points, folder / f"{model.label}.png")
    return {**json_safe(result), "points": [json_safe(row) for row in points.to_dict("records")]}


def _plot(spec: SteadyCircularSpec, label: str, points: pd.DataFrame, path: Path) -> None:
    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax_steer, ax_beta = fig.subplots(1, 2)
    ay = points["lateral_acceleration_m_s2"]
    ax_steer.plot(ay, points["steering_wheel_angle_deg"], "o-")
    ax_beta.plot(ay, points["sideslip_deg"], "o-")
    for ax in (ax_steer, ax_beta):
        ax.axvline(spec.fit_max_lateral_acceleration_m_s2, color="0.6", ls="--", lw=0.8)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("lateral acceleration [m/s$^2$]")
    ax_steer.set(ylabel="steering-wheel angle [deg]",
                 title=f"ISO 4138, R = {spec.radius_m:g} m, {label}")
    ax_beta.set(ylabel="sideslip angle at the CG [deg]", title="(dashed: end of fit range)")
    fig.savefig(path, dpi=110)


register_procedure("iso4138_constant_radius", SteadyCircularSpec, run_steady_circular)
