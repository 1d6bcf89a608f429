"""The metrics of the paper's Tables 1-4, computed from a run's time series.

Definitions (docs/metrics.md gives the reasoning):

- ``delta_max_deg``: max |road-wheel angle| over the run.
- ``yaw_rate_max_deg_s``: max |yaw rate| over the run.
- ``a_y_max_m_s2``: max |lateral acceleration| of the CG over the run.
- ``t_s_s``: settling time, from the event (lane step time, else the time the CG enters
  the first curved segment) to the last instant the CG's lateral offset lies outside a
  band of +-``settling_band_m`` around its final value (0 for a lane change; the
  steady-window mean on a curve). NaN if it never settles.
- ``y_e_max_m``: lane change: overshoot of the CG beyond the centre of the target lane
  (0 if none); curve: max |lateral offset| of the CG after the event.
- ``delta_std_deg``, ``y_e_mean_m``: standard deviation of the road-wheel angle and mean
  lateral offset of the CG over the steady window (lane station >= ``steady_from_m``);
  the offset is signed positive towards the *outside* of the curve.
- On a gated course (ISO 3888-1): ``lkbench.scenario.gates.gate_metrics`` (gates passed,
  clearances to the cone lines, deviations from the gate centres, entry speed) and
  ``steering_wheel_max_deg``, the peak road-wheel angle times the steering ratio.
- Physical validity: ``a_y_over_mu_g_max``, max |a_y| / (mu g) over the run (mu of the
  vehicle file), and ``friction_exceeded_fraction``, the fraction of samples with
  |a_y| > mu g: no tire can give that, so such a run is flagged (a linear single-track
  model can; ``plants.single_track.tire_law = "fiala"`` saturates).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from lkbench.scenario.config import Scenario
from lkbench.scenario.gates import Gate, gate_metrics
from lkbench.vehicle.footprint import Footprint, load_footprint
from lkbench.vehicle.params import GRAVITY, load_vehicle_params

TRACKING_METRICS = ("delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s", "a_y_max_m_s2")
STEADY_METRICS = ("delta_std_deg", "y_e_mean_m")
VALIDITY_METRICS = ("a_y_over_mu_g_max", "friction_exceeded_fraction")


@dataclass(frozen=True)
class MetricSettings:
    """Band [m] for the settling time; station [m] where the steady window starts; the
    gates of a gated course with the vehicle's footprint and steering ratio [-]; mu g
    [m/s^2], the friction limit of the lateral acceleration (None: not checked)."""

    settling_band: float = 0.07
    steady_from: float | None = None
    lane_step_time: float | None = None
    lane_step_offset: float = 0.0
    gates: tuple[Gate, ...] = ()
    footprint: Footprint | None = None
    steering_ratio: float = 1.0
    friction_limit: float | None = None


def compute_metrics(frame: pd.DataFrame, settings: MetricSettings) -> dict[str, float]:
    """All applicable metrics of one run; names carry their units."""
    t = frame["time_s"].to_numpy()
    offset = frame["lane_offset_m"].to_numpy()
    steer = frame["steer_rad"].to_numpy()
    metrics = {
        "delta_max_deg": math.degrees(float(np.max(np.abs(steer)))),
        "yaw_rate_max_deg_s": math.degrees(float(np.max(np.abs(frame["yaw_rate_rad_s"])))),
        "a_y_max_m_s2": float(np.max(np.abs(frame["ay_m_s2"]))),
    }
    steady = _steady_mask(frame, settings)
    outward = -np.sign(frame["lane_curvature_1_m"].to_numpy())
    outward[outward == 0.0] = 1.0
    steady_mean = 0.0
    if steady is not None:
        metrics["delta_std_deg"] = math.degrees(float(np.std(steer[steady])))
        metrics["y_e_mean_m"] = float(np.mean(outward[steady] * offset[steady]))
        steady_mean = float(np.mean(offset[steady]))

    event = _event_time(frame, settings)
    if event is not None:
        metrics.update(_after_event(t >= event, t, offset, steady_mean, settings))
    if settings.friction_limit is not None:
        ratio = np.abs(frame["ay_m_s2"].to_numpy()) / settings.friction_limit
        metrics["a_y_over_mu_g_max"] = float(np.max(ratio))
        metrics["friction_exceeded_fraction"] = float(np.mean(ratio > 1.0))
    ordered = {name: metrics[name] for name in (*TRACKING_METRICS, *STEADY_METRICS,
                                                *VALIDITY_METRICS) if name in metrics}
    if settings.gates and settings.footprint is not None:
        ordered["steering_wheel_max_deg"] = settings.steering_ratio * metrics["delta_max_deg"]
        ordered.update(gate_metrics(frame, settings.gates, settings.footprint))
    return ordered


def _after_event(
    after: np.ndarray, t: np.ndarray, offset: np.ndarray, steady_mean: float,
    settings: MetricSettings,
) -> dict[str, float]:
    """``t_s_s`` and ``y_e_max_m`` over the samples ``after`` the event; NaN if there are
    none (the event lies after the last sample: there is nothing to judge)."""
    if not after.any():
        return {"t_s_s": math.nan, "y_e_max_m": math.nan}
    step = settings.lane_step_time is not None
    target = 0.0 if step else steady_mean
    settling = settling_time(t[after], offset[after], target, settings.settling_band)
    if step:
        beyond = math.copysign(1.0, settings.lane_step_offset) * offset[after]
        return {"t_s_s": settling, "y_e_max_m": max(0.0, float(np.max(beyond)))}
    return {"t_s_s": settling, "y_e_max_m": float(np.max(np.abs(offset[after])))}


def friction_flag(metrics: Mapping[str, Any]) -> str:
    """"|a_y| > mu*g in 2.1 % of samples (max 1.17 mu*g)" for a run that asked more of its
    tires than friction gives, else "" (also for metrics without the validity ones)."""
    fraction = metrics.get("friction_exceeded_fraction")
    if not isinstance(fraction, float) or not fraction > 0.0:
        return ""
    return (f"|a_y| > mu*g in {100 * fraction:.3g} % of samples "
            f"(max {metrics['a_y_over_mu_g_max']:.3g} mu*g)")


def settling_time(t: np.ndarray, signal: np.ndarray, target: float, band: float) -> float:
    """Time from t[0] to the last sample outside target +- band; NaN if the last one is."""
    outside = np.nonzero(np.abs(signal - target) > band)[0]
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last == len(t) - 1:
        return math.nan
    return float(t[last + 1] - t[0])


def _steady_mask(frame: pd.DataFrame, settings: MetricSettings) -> np.ndarray | None:
    if settings.steady_from is None:
        return None
    mask = frame["lane_station_m"].to_numpy() >= settings.steady_from
    return mask if mask.any() else None


def _event_time(frame: pd.DataFrame, settings: MetricSettings) -> float | None:
    if settings.lane_step_time is not None:
        return settings.lane_step_time
    curved = np.nonzero(frame["lane_curvature_1_m"].to_numpy() != 0.0)[0]
    return float(frame["time_s"].iloc[curved[0]]) if curved.size else None


def settings_for(scenario: Scenario) -> MetricSettings:
    """The metric settings a scenario defines."""
    spec = scenario.spec
    step = spec.lane_step
    course = scenario.course
    vehicle = load_vehicle_params(scenario.vehicle_file)
    return MetricSettings(
        settling_band=spec.metrics.settling_band_m,
        steady_from=spec.metrics.steady_from_m,
        lane_step_time=step.time_s if step else None,
        lane_step_offset=step.offset_m if step else 0.0,
        gates=course.gates if course else (),
        footprint=(load_footprint(scenario.vehicle_file, spec.perturbation.to_perturbation())
                   if course else None),
        steering_ratio=vehicle.steering_ratio,
        friction_limit=vehicle.friction * GRAVITY,
    )
