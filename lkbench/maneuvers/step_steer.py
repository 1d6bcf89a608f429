"""ISO 7401 step steer input: transient response of the yaw rate and lateral acceleration.

Procedure (ISO 7401:2011, Road vehicles - Lateral transient response test methods -
Open-loop test methods, step input), as run here (docs/maneuvers/iso7401.md):
straight driving at the test speed (80 km/h by default), then the steering wheel is
turned as a fast ramp to an amplitude that gives the target steady-state lateral
acceleration (4 m/s^2) and held. The amplitude is found as on a test track, by trial
runs: each run scales the amplitude by target / measured steady a_y until they agree
within ``amplitude_tolerance``. Both turn directions by default.

Metrics per direction (times from the instant the steering-wheel angle reaches 50 % of
its amplitude; see ``lkbench.maneuvers.response``): steady-state yaw-rate and lateral-acceleration
gains per steering-wheel angle, response times (90 %), peak response times, overshoots,
the steady sideslip angle.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import pandas as pd
from matplotlib.figure import Figure
from pydantic import Field, model_validator

from lkbench.errors import RunFailed
from lkbench.maneuvers.open_loop import ModelSpec, ramp_step
from lkbench.maneuvers.procedure import (
    Maneuver,
    OpenLoopSpec,
    Positive,
    direction_sign,
    failure_context,
    register_procedure,
    run_open_loop,
)
from lkbench.maneuvers.response import step_characteristics
from lkbench.results import json_safe
from lkbench.vehicle.params import VehicleParams, load_vehicle_params

MAX_TRIALS = 6


class StepSteerSpec(OpenLoopSpec):
    """Schema of an ``iso7401_step_steer`` manoeuvre file."""

    procedure: Literal["iso7401_step_steer"]
    lateral_acceleration_m_s2: Positive = 4.0
    steer_ramp_s: Positive = 0.1
    """Ramp time 0 -> amplitude [s]; ISO 7401 asks for 10 %-90 % within 0.15 s."""
    duration_s: Positive = 5.0
    steady_window_s: Positive = 1.0
    amplitude_tolerance: Annotated[float, Field(gt=0, lt=0.5)] = 0.01

    @model_validator(mode="after")
    def _fits(self) -> StepSteerSpec:
        if self.steer_start_s + self.steer_ramp_s + self.steady_window_s > self.duration_s:
            raise ValueError("duration_s leaves no steady window after the step")
        if 0.8 * self.steer_ramp_s > 0.15:
            raise ValueError("steer_ramp_s: ISO 7401 needs 10 %-90 % of the step within 0.15 s")
        if self.sample_time_s > self.steer_ramp_s / 4:
            raise ValueError("sample_time_s must resolve the ramp (at most steer_ramp_s / 4)")
        return self


def linear_amplitude_deg(vehicle: VehicleParams, speed: float, ay: float) -> float:
    """Steering-wheel angle [deg] for the steady ``ay`` [m/s^2] of the linear single-track
    model: delta = (l/u^2 + K) a_y."""
    delta = (vehicle.wheelbase / speed**2 + vehicle.understeer_gradient) * ay
    return math.degrees(delta) * vehicle.steering_ratio


def step_metrics(spec: StepSteerSpec, run: pd.DataFrame, amplitude_deg: float) -> dict[str, float]:
    """ISO 7401 step-response metrics of one run (module docstring)."""
    t = run["time_s"].to_numpy()
    t0 = spec.steer_start_s + 0.5 * spec.steer_ramp_s  # the linear ramp's 50 % instant
    steady_from = spec.duration_s - spec.steady_window_s
    result: dict[str, float] = {"steering_wheel_amplitude_deg": amplitude_deg}
    for name, unit, gain_unit in (("yaw_rate", "deg_s", "1_s"), ("ay", "m_s2", "m_s2_deg")):
        c = step_characteristics(t, run[f"{name}_{unit}"].to_numpy(), t0, steady_from)
        result[f"{name}_steady_{unit}"] = c.steady
        result[f"{name}_gain_{gain_unit}"] = c.steady / amplitude_deg
        result[f"{name}_response_time_s"] = c.response_time
        result[f"{name}_peak_response_time_s"] = c.peak_response_time
        result[f"{name}_overshoot_pct"] = 100.0 * c.overshoot
    result["sideslip_steady_deg"] = float(run["sideslip_deg"][t >= steady_from].mean())
    return result


def _calibrated_run(
    maneuver: Maneuver, model: ModelSpec, amplitude: float
) -> tuple[pd.DataFrame, dict[str, float]]:
    """Trial runs from ``amplitude`` [deg] until the steady a_y is on target."""
    spec: StepSteerSpec = maneuver.spec
    target = spec.lateral_acceleration_m_s2
    for trial in range(1, MAX_TRIALS + 1):
        with failure_context(f"trial {trial} at {amplitude:.2f} deg"):
            run = run_open_loop(maneuver, model, ramp_step(
                amplitude, spec.steer_start_s, spec.steer_ramp_s), spec.duration_s)
        metrics = step_metrics(spec, run, amplitude)
        achieved = abs(metrics["ay_steady_m_s2"])
        if abs(achieved / target - 1.0) <= spec.amplitude_tolerance:
            return run, {**metrics, "trials": float(trial)}
        if achieved == 0.0:
            break
        amplitude *= target / achieved
    raise RunFailed(f"no amplitude gives a_y = {target} m/s^2 within {trial} trials "
                    f"(last {achieved:.3f} m/s^2)")


def run_step_steer(maneuver: Maneuver, model: ModelSpec, folder: Path) -> dict[str, Any]:
    """Both directions on one model; CSVs and a figure into ``folder``."""
    spec: StepSteerSpec = maneuver.spec
    vehicle = load_vehicle_params(maneuver.vehicle_file)
    target = spec.lateral_acceleration_m_s2
    summary: dict[str, Any] = {}
    runs: dict[str, pd.DataFrame] = {}
    first_trial = linear_amplitude_deg(vehicle, spec.speed_m_s, target)
    for direction in spec.directions:
        amplitude = direction_sign(direction) * first_trial
        with failure_context(direction):
            run, metrics = _calibrated_run(maneuver, model, amplitude)
        run.to_csv(folder / f"{model.label}_{direction}.csv", index=False)
        runs[direction] = run
        summary[direction] = json_safe(metrics)
    _plot(spec, model.label, runs, folder / f"{model.label}.png")
    return summary


def _plot(spec: StepSteerSpec, label: str, runs: dict[str, pd.DataFrame], path: Path) -> None:
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for direction, run in runs.items():
        t = run["time_s"]
        axes[0].plot(t, run["steering_wheel_deg"], label=direction)
        axes[1].plot(t, run["yaw_rate_deg_s"], label=direction)
        axes[2].plot(t, run["ay_m_s2"], label=direction)
    axes[0].set(ylabel="steering wheel [deg]",
                title=f"ISO 7401 step steer, {label}, {spec.speed_m_s * 3.6:.0f} km/h")
    axes[1].set(ylabel="yaw rate [deg/s]")
    axes[2].set(ylabel="lateral acc. [m/s$^2$]", xlabel="time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right")
    fig.savefig(path, dpi=110)


register_procedure("iso7401_step_steer", StepSteerSpec, run_step_steer)
