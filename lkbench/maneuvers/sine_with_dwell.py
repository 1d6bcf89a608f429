"""Sine with dwell (FMVSS No. 126, S7.6 and S5.2): yaw stability and responsiveness.

As run here (docs/maneuvers/sine-with-dwell.md): first the slowly increasing steer
(SIS), a steering-wheel ramp at 13.5 deg/s at 80 km/h in each direction, gives
delta_0.3g, the steering-wheel angle at 0.3 g by a linear fit of angle on lateral
acceleration between 0.1 g and 0.375 g, averaged over the directions. Then one
sine-with-dwell run per amplitude (the FMVSS series ``fmvss_amplitudes``: 1.5, 2.0, ...
times delta_0.3g up to the greater of 6.5 delta_0.3g and 270 deg) and direction: a
0.7 Hz sine whose second peak is held for a 0.5 s dwell. Per run:

- BOS, beginning of steer: the instant the profile's |steering-wheel angle| reaches 5 deg;
  COS, completion of steer: the instant the steering wheel is back at zero;
- peak yaw rate: the first local peak of the yaw rate after the steering angle changes
  sign (the peak that the reversal produces);
- yaw-rate ratios YRR_1.0 and YRR_1.75: yaw rate 1.0 s and 1.75 s after COS over the
  peak yaw rate (limits 35 % and 20 %);
- lateral displacement: of the CG, 1.07 s after BOS, towards the initial steer, in the
  initial path's axes (limit 1.83 m at factors >= 5, for a gross vehicle mass up to
  3500 kg).

A run that spins out (``spin_sideslip_deg``) ends early; its ratios are undefined and it
fails. The ``worst_*`` ratios of a direction are over the runs that did not spin out.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from pydantic import Field, model_validator
from scipy.signal import find_peaks

from lkbench.errors import RunFailed
from lkbench.interfaces import VehicleState
from lkbench.maneuvers.open_loop import ModelSpec, SteeringProfile, ramp_step
from lkbench.maneuvers.procedure import (
    Maneuver,
    OpenLoopSpec,
    Positive,
    direction_sign,
    failure_context,
    register_procedure,
    run_open_loop,
)
from lkbench.results import json_safe
from lkbench.vehicle.params import GRAVITY

BOS_ANGLE_DEG = 5.0
"""Steering-wheel angle [deg] that marks the beginning of steer."""


class SineWithDwellSpec(OpenLoopSpec):
    """Schema of a ``sine_with_dwell`` manoeuvre file (defaults: FMVSS 126)."""

    procedure: Literal["sine_with_dwell"]
    sis_rate_deg_s: Positive = 13.5
    sis_duration_s: Positive = 6.0
    sis_fit_from_g: Positive = 0.1
    sis_fit_to_g: Positive = 0.375
    frequency_hz: Positive = 0.7
    dwell_s: Annotated[float, Field(ge=0)] = 0.5
    amplitude_factors: list[Positive] | None = None
    """Amplitudes as multiples of delta_0.3g, increasing; None: the FMVSS 126 series
    (``fmvss_amplitudes``)."""
    after_steer_s: Annotated[float, Field(ge=1.75)] = 2.0
    """Simulated time after COS [s]; covers the 1.75 s ratio."""
    yaw_rate_ratio_1_0_max: Positive = 0.35
    yaw_rate_ratio_1_75_max: Positive = 0.20
    lateral_displacement_min_m: Positive = 1.83
    displacement_from_factor: Positive = 5.0
    spin_sideslip_deg: Annotated[float, Field(gt=0, le=90)] = 30.0
    """A run ends as spun out once the CG sideslip angle exceeds this [deg]."""
    dwell_plant_options: dict[str, dict[str, Any]] = Field(default_factory=dict)
    """Plant name -> options added for the sine-with-dwell runs only, not for the SIS
    (FMVSS 126 holds the speed in the SIS and releases the throttle for the dwell)."""

    @model_validator(mode="after")
    def _consistent(self) -> SineWithDwellSpec:
        if not self.sis_fit_from_g < 0.3 < self.sis_fit_to_g:
            raise ValueError("the SIS fit range must contain 0.3 g (sis_fit_from_g < 0.3 < "
                             "sis_fit_to_g)")
        plants = {m.plant for m in self.models}
        unknown = sorted(set(self.dwell_plant_options) - plants)
        if unknown:
            raise ValueError(f"dwell_plant_options: {unknown[0]!r} is not the plant of a model "
                             f"(models on: {', '.join(sorted(plants))})")
        factors = self.amplitude_factors
        if factors is not None and (not factors or any(
                b <= a for a, b in itertools.pairwise(factors))):
            raise ValueError("amplitude_factors must be a non-empty, increasing list")
        return self

    def plant_option_sets(self, index: int, model: ModelSpec) -> list[tuple[str, dict[str, Any]]]:
        """The model's own options, and those of its dwell runs."""
        sets = super().plant_option_sets(index, model)
        if model.plant in self.dwell_plant_options:
            sets.append((f"dwell_plant_options.{model.plant}",
                         dict(model.options) | self.dwell_plant_options[model.plant]))
        return sets


def sine_with_dwell(amplitude_deg: float, start_s: float, frequency_hz: float,
                    dwell_s: float) -> SteeringProfile:
    """Steering-wheel angle [deg]: sine up to its second peak, dwell there, then back to 0."""
    period = 1.0 / frequency_hz
    omega = 2.0 * math.pi * frequency_hz

    def profile(t: float) -> float:
        tau = t - start_s
        if tau <= 0.0:
            return 0.0
        if tau <= 0.75 * period:
            return amplitude_deg * math.sin(omega * tau)
        if tau <= 0.75 * period + dwell_s:
            return -amplitude_deg
        if tau <= period + dwell_s:
            return amplitude_deg * math.sin(omega * (tau - dwell_s))
        return 0.0

    return profile


def completion_of_steer(spec: SineWithDwellSpec) -> float:
    """COS [s]: the end of the steering profile."""
    return spec.steer_start_s + 1.0 / spec.frequency_hz + spec.dwell_s


def beginning_of_steer(spec: SineWithDwellSpec, amplitude_deg: float) -> float:
    """BOS [s]: the instant the profile's |steering-wheel angle| reaches 5 deg."""
    if abs(amplitude_deg) < BOS_ANGLE_DEG:
        return math.nan
    omega = 2.0 * math.pi * spec.frequency_hz
    return spec.steer_start_s + math.asin(BOS_ANGLE_DEG / abs(amplitude_deg)) / omega


def fmvss_amplitudes(delta_03g: float) -> list[float]:
    """FMVSS 126 S7.9 series [deg]: 1.5 A, 2.0 A, ... in steps of 0.5 A (A = delta_0.3g)
    up to the final amplitude, the greater of 6.5 A and 270 deg, but 300 deg if 6.5 A
    exceeds 300 deg; the final amplitude is always run."""
    final = 300.0 if 6.5 * delta_03g > 300.0 else max(6.5 * delta_03g, 270.0)
    series = []
    factor = 1.5
    while factor * delta_03g < final - 1e-9:
        series.append(factor * delta_03g)
        factor += 0.5
    return [*series, final]


def delta_at_03g(run: pd.DataFrame, fit_from_g: float, fit_to_g: float) -> float:
    """Steering-wheel angle [deg] at 0.3 g from one SIS run (linear fit of |angle| on
    |a_y| between ``fit_from_g`` and ``fit_to_g``; the run must reach ``fit_to_g``). The
    angle is the logged one, the angle the wheel held when a_y was sampled."""
    ay = run["ay_m_s2"].abs().to_numpy() / GRAVITY
    window = (ay >= fit_from_g) & (ay <= fit_to_g)
    if ay.max() < fit_to_g or window.sum() < 3:
        raise RunFailed(f"a_y reaches {ay.max():.3f} g, not the end "
                        f"of the fit range {fit_to_g} g (lengthen sis_duration_s)")
    slope, intercept = np.polyfit(ay[window], run["steering_wheel_deg"].abs()[window], 1)
    return float(slope * 0.3 + intercept)


def swd_metrics(
    spec: SineWithDwellSpec, run: pd.DataFrame, amplitude_deg: float
) -> dict[str, float]:
    """BOS, peak yaw rate, YRR at 1.0 s and 1.75 s, lateral displacement (module docstring)."""
    t = run["time_s"].to_numpy()
    sign = math.copysign(1.0, amplitude_deg)
    yaw_rate = run["yaw_rate_deg_s"].to_numpy()
    bos = beginning_of_steer(spec, amplitude_deg)
    cos_ = completion_of_steer(spec)
    reversal = spec.steer_start_s + 0.5 / spec.frequency_hz
    after = np.flatnonzero(t >= reversal)
    reversed_rate = -sign * yaw_rate[after]
    peaks, _ = find_peaks(reversed_rate, height=0.0)
    k_peak = int(after[peaks[0]] if peaks.size else after[np.argmax(reversed_rate)])
    peak = float(yaw_rate[k_peak])

    def at(time: float, values: np.ndarray) -> float:
        """Interpolated value; NaN after the run's end (a spin-out ended it)."""
        return float(np.interp(time, t, values)) if time <= t[-1] + 1e-9 else math.nan

    return {
        "amplitude_deg": amplitude_deg,
        "bos_s": bos,
        "cos_s": cos_,
        "yaw_rate_peak_deg_s": peak,
        "yaw_rate_peak_time_s": float(t[k_peak]),
        "yaw_rate_ratio_1_0": at(cos_ + 1.0, yaw_rate) / peak if peak else math.nan,
        "yaw_rate_ratio_1_75": at(cos_ + 1.75, yaw_rate) / peak if peak else math.nan,
        "lateral_displacement_m": sign * at(bos + 1.07, run["y_m"].to_numpy()),
    }


def passes(spec: SineWithDwellSpec, factor: float, metrics: dict[str, float]) -> bool:
    """Whether one run meets the yaw-stability and responsiveness limits (a NaN ratio,
    from a spin-out, fails)."""
    stable = (metrics["yaw_rate_ratio_1_0"] <= spec.yaw_rate_ratio_1_0_max
              and metrics["yaw_rate_ratio_1_75"] <= spec.yaw_rate_ratio_1_75_max)
    if factor < spec.displacement_from_factor:
        return stable
    return stable and metrics["lateral_displacement_m"] >= spec.lateral_displacement_min_m


def run_sine_with_dwell(maneuver: Maneuver, model: ModelSpec, folder: Path) -> dict[str, Any]:
    """SIS in each direction, then every amplitude and direction on one model; CSVs and a
    figure into ``folder``."""
    spec: SineWithDwellSpec = maneuver.spec

    def spun(state: VehicleState) -> bool:
        return abs(math.atan2(state.vy, state.vx)) > math.radians(spec.spin_sideslip_deg)

    def simulate(on: ModelSpec, profile: SteeringProfile, duration: float) -> pd.DataFrame:
        return run_open_loop(maneuver, on, profile, duration, spun)

    sis_angles = []
    for direction in spec.directions:
        with failure_context(f"slowly increasing steer, {direction}"):
            sis = simulate(model, ramp_step(
                direction_sign(direction) * spec.sis_rate_deg_s * spec.sis_duration_s,
                spec.steer_start_s, spec.sis_duration_s), spec.steer_start_s + spec.sis_duration_s)
            sis.to_csv(folder / f"{model.label}_sis_{direction}.csv", index=False)
            sis_angles.append(delta_at_03g(sis, spec.sis_fit_from_g, spec.sis_fit_to_g))
    fitted = float(np.mean(sis_angles))
    delta_03g = round(fitted, 1)  # FMVSS 126 S7.6: A to 0.1 deg
    if 1.5 * delta_03g < BOS_ANGLE_DEG:
        raise RunFailed(f"delta_0.3g = {delta_03g} deg: the series would start below the "
                        f"{BOS_ANGLE_DEG} deg that mark the beginning of steer")
    amplitudes = (fmvss_amplitudes(delta_03g) if spec.amplitude_factors is None
                  else [f * delta_03g for f in spec.amplitude_factors])
    dwell_model = model.model_copy(update={
        "options": model.options | spec.dwell_plant_options.get(model.plant, {})})
    summary: dict[str, Any] = {"delta_0_3g_deg": delta_03g, "delta_0_3g_fit_deg": fitted}
    largest: dict[str, pd.DataFrame] = {}
    duration = completion_of_steer(spec) + spec.after_steer_s
    steps = round(duration / spec.sample_time_s)
    for direction in spec.directions:
        sign = direction_sign(direction)
        rows: list[dict[str, Any]] = []
        for index, magnitude in enumerate(amplitudes):
            amplitude = sign * magnitude
            with failure_context(f"sine with dwell, {direction}, {magnitude:.1f} deg"):
                run = simulate(dwell_model, sine_with_dwell(
                    amplitude, spec.steer_start_s, spec.frequency_hz, spec.dwell_s), duration)
            run.to_csv(folder / f"{model.label}_{direction}_{index:02d}.csv", index=False)
            factor = round(magnitude / delta_03g, 9)
            metrics = swd_metrics(spec, run, amplitude)
            rows.append({"factor": factor, **json_safe(metrics), "spun_out": len(run) < steps,
                         "pass": passes(spec, factor, metrics)})
            largest[direction] = run
        summary[direction] = {
            "runs": rows, "pass": all(r["pass"] for r in rows),
            "spun_out_runs": sum(r["spun_out"] for r in rows),
            **{f"worst_{key}": max((r[key] for r in rows
                                    if not r["spun_out"] and r[key] is not None), default=None)
               for key in ("yaw_rate_ratio_1_0", "yaw_rate_ratio_1_75")},
        }  # fmt: skip
    summary["pass"] = all(summary[d]["pass"] for d in spec.directions)
    _plot(spec, model.label, largest, folder / f"{model.label}.png")
    return summary


def _plot(spec: SineWithDwellSpec, label: str, largest: dict[str, pd.DataFrame],
          path: Path) -> None:
    """The largest amplitude of each direction."""
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for direction, run in largest.items():
        t = run["time_s"]
        axes[0].plot(t, run["steering_wheel_deg"], label=direction)
        axes[1].plot(t, run["yaw_rate_deg_s"], label=direction)
        axes[2].plot(t, run["y_m"], label=direction)
    cos_ = completion_of_steer(spec)
    for ax in axes:
        for mark in (cos_ + 1.0, cos_ + 1.75):
            ax.axvline(mark, color="0.6", lw=0.8, ls="--")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right")
    axes[0].set(ylabel="steering wheel [deg]",
                title=f"Sine with dwell, {label}, {spec.speed_m_s * 3.6:.0f} km/h, largest "
                      "amplitude (dashed: COS + 1.0 s, + 1.75 s)")
    axes[1].set(ylabel="yaw rate [deg/s]")
    axes[2].set(ylabel="lateral displacement [m]", xlabel="time [s]")
    fig.savefig(path, dpi=110)


register_procedure("sine_with_dwell", SineWithDwellSpec, run_sine_with_dwell)
