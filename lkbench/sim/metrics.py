"""The metrics of the paper's Tables 1-4, computed from a run's time series.

Definitions (docs/metrics.md gives the reasoning):

- ``delta_max_deg``: max |road-wheel angle| over the run: the steering input, the command
  after the steering limits (``steer_applied_rad``), not the multi-body wheels' response.
- ``yaw_rate_max_deg_s``: max |yaw rate| over the run.
- ``a_y_max_m_s2``: max |lateral acceleration| of the CG over the run.
- A *lane change* is a lane step (``[lane_step]``) or, without one, a road with exactly
  one lane-shift segment; its *new lane* is the target lane after the step, or the
  centre line after the shift (continued straight back through the shift).
- ``t_s_s``: from the event (lane step time; the CG entering the road's shift; else the
  CG entering the first curved segment) to the instant after which the CG's lateral
  offset stays within a band of +-``settling_band_m`` around its final value (reading
  ``settle``), or to the first instant it is within it (reading ``reach``, lane changes
  only). Final value: 0 from the new lane for a lane change; the steady-window mean on
  a curve. NaN if it never settles (reaches).
- ``y_e_max_m``: reading ``overshoot`` (default on a lane change): overshoot of the CG
  past the new lane (0 if none); reading ``tracking_error`` (default otherwise): max
  |lateral offset from the target lane| after the event.
- ``delta_std_deg``, ``y_e_mean_m``: standard deviation of the steering input and mean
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

from lkbench.scenario.config import LANE_CHANGE_READINGS, Scenario
from lkbench.scenario.gates import Gate, gate_metrics
from lkbench.scenario.road import RoadPoint, Shift
from lkbench.vehicle.footprint import Footprint, load_footprint
from lkbench.vehicle.params import GRAVITY, load_vehicle_params

TRACKING_METRICS = ("delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s", "a_y_max_m_s2")
STEADY_METRICS = ("delta_std_deg", "y_e_mean_m")
VALIDITY_METRICS = ("a_y_over_mu_g_max", "friction_exceeded_fraction")


@dataclass(frozen=True)
class RoadShift:
    """A lane change built into the road: a lane shift by ``offset`` [m] (left > 0) that
    starts at station ``start_m`` [m] and ends at ``end``, where the new lane begins."""

    start_m: float
    offset: float
    end: RoadPoint


@dataclass(frozen=True)
class MetricSettings:
    """Band [m] for the settling time; station [m] where the steady window starts; the
    lane change (a step at ``lane_step_time`` [s] by ``lane_step_offset`` [m], or a
    ``road_shift``); the readings of y_e max and t_s (docs/metrics.md); the gates of a
    gated course with the vehicle's footprint and steering ratio [-]; mu g [m/s^2], the
    friction limit of the lateral acceleration (None: not checked)."""

    settling_band: float = 0.07
    steady_from: float | None = None
    lane_step_time: float | None = None
    lane_step_offset: float = 0.0
    gates: tuple[Gate, ...] = ()
    footprint: Footprint | None = None
    steering_ratio: float = 1.0
    road_shift: RoadShift | None = None
    y_e_max: str | None = None
    t_s: str = "settle"
    friction_limit: float | None = None


def compute_metrics(frame: pd.DataFrame, settings: MetricSettings) -> dict[str, float]:
    """All applicable metrics of one run; names carry their units."""
    offset = frame["lane_offset_m"].to_numpy()
    steer = frame["steer_applied_rad"].to_numpy()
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
        metrics.update(_event_metrics(frame, settings, event, steady_mean))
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


def _event_metrics(
    frame: pd.DataFrame, settings: MetricSettings, event: float, steady_mean: float
) -> dict[str, float]:
    """t_s [s] and y_e max [m] from the event at ``event`` [s], in the settings' readings."""
    t = frame["time_s"].to_numpy()
    after = t >= event
    if not after.any():  # the event lies after the last sample: nothing to judge
        return {"t_s_s": math.nan, "y_e_max_m": math.nan}
    offset = frame["lane_offset_m"].to_numpy()[after]
    new_lane = _offset_from_new_lane(frame, settings)
    y_reading = settings.y_e_max or ("overshoot" if new_lane is not None else "tracking_error")
    if new_lane is None and {y_reading, settings.t_s} & set(LANE_CHANGE_READINGS):
        raise ValueError(f"the readings {LANE_CHANGE_READINGS} need a lane change")
    signal, target = (offset, steady_mean) if new_lane is None else (new_lane[after], 0.0)
    timing = reach_time if settings.t_s == "reach" else settling_time
    if y_reading == "overshoot":
        y_e_max = max(0.0, float(np.max(_lane_change_sign(settings) * signal)))
    else:
        y_e_max = float(np.max(np.abs(offset)))
    return {"t_s_s": timing(t[after], signal, target, settings.settling_band),
            "y_e_max_m": y_e_max}


def _lane_change_sign(settings: MetricSettings) -> float:
    """+1 for a lane change to the left, -1 to the right."""
    shift = settings.road_shift
    return math.copysign(1.0, shift.offset if shift is not None else settings.lane_step_offset)


def _offset_from_new_lane(frame: pd.DataFrame, settings: MetricSettings) -> np.ndarray | None:
    """Signed offset [m] (left > 0) of the CG from the new lane of a lane change, else None.

    Lane step: the offset from the target lane (the new lane from the step time on). Road
    shift: past the shift's end the offset from the centre line; before it the distance
    from the straight line that continues the new lane backwards from the shift's end.
    """
    if settings.lane_step_time is not None:
        return frame["lane_offset_m"].to_numpy()
    shift = settings.road_shift
    if shift is None:
        return None
    end = shift.end
    x, y = frame["x_m"].to_numpy(), frame["y_m"].to_numpy()
    line = -(x - end.x) * math.sin(end.heading) + (y - end.y) * math.cos(end.heading)
    past = frame["lane_station_m"].to_numpy() >= end.s
    return np.where(past, frame["lane_offset_m"].to_numpy(), line)


def reach_time(t: np.ndarray, signal: np.ndarray, target: float, band: float) -> float:
    """Time from t[0] to the first sample within target +- band; NaN if none is."""
    inside = np.nonzero(np.abs(signal - target) <= band)[0]
    return float(t[inside[0]] - t[0]) if inside.size else math.nan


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
    if settings.road_shift is not None:
        entered = frame["lane_station_m"].to_numpy() >= settings.road_shift.start_m
    else:
        entered = frame["lane_curvature_1_m"].to_numpy() != 0.0
    first = np.nonzero(entered)[0]
    return float(frame["time_s"].iloc[first[0]]) if first.size else None


def road_shift_of(scenario: Scenario) -> RoadShift | None:
    """The lane shift that is ``scenario``'s lane change (``ScenarioSpec.road_shift_index``)."""
    index = scenario.spec.road_shift_index
    if index is None:
        return None
    segment = scenario.build_road().segments[index]
    assert isinstance(segment, Shift)  # road_shift_index points at a shift segment
    return RoadShift(segment.start.s, segment.offset, segment.at(segment.length))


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
        road_shift=road_shift_of(scenario),
        y_e_max=spec.metrics.y_e_max,
        t_s=spec.metrics.t_s,
        friction_limit=vehicle.friction * GRAVITY,
    )
