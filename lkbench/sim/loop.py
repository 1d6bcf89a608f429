"""The closed loop: plant -> sensors -> controller -> steering limits -> plant.

One run is a pure function of (scenario, plant, controller, seed): it returns the
logged time series; the metrics are computed from it (``lkbench.sim.metrics``).
Each control period of ``1/rate_hz`` seconds: the sensors read the current state,
the controller returns a road-wheel angle, the steering limits act on it and the
plant advances by one period holding that angle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from lkbench.errors import LkbenchError, RunFailed
from lkbench.interfaces import Plant, Pose, VehicleState
from lkbench.registry import (
    ControllerContext,
    default_plant,
)
from lkbench.scenario.config import Scenario
from lkbench.scenario.sensors import Sensors
from lkbench.sim import guard
from lkbench.sim.steering import SteeringLimiter

ProgressCallback = Callable[[int, int], None]
"""Called as progress(steps_done, steps_total)."""
Observer = Callable[[float, Plant], None]
"""Called as observer(time_s, plant) at every control instant, when the plant is in the
state of that time's row of the time series (before the step that follows it)."""

BASE_COLUMNS = (
    "time_s", "x_m", "y_m", "yaw_rad", "vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ay_m_s2",
    "steer_cmd_rad", "steer_rad", "lane_station_m", "lane_offset_m", "lane_curvature_1_m",
    "lane_shift_m", "heading_error_rad", "meas_lateral_offset_cg_m", "meas_yaw_error_cg_rad",
    "meas_preview_offset_m", "meas_preview_yaw_error_rad", "meas_target_heading_rad",
)  # fmt: skip


@dataclass(frozen=True)
class RunSetup:
    """The resolved choice of plant, controller and seed for one run."""

    plant: str
    controller: str
    seed: int


def resolve_setup(
    scenario: Scenario, controller: str | None, plant: str | None, seed: int | None
) -> RunSetup:
    spec = scenario.spec
    chosen_controller = controller or spec.controller
    if chosen_controller is None:
        raise LkbenchError(f"{scenario.source}: no controller given")
    return RunSetup(
        plant=plant or spec.plant or default_plant(),
        controller=chosen_controller,
        seed=spec.seed if seed is None else seed,
    )


def simulate(
    scenario: Scenario,
    setup: RunSetup,
    progress: ProgressCallback | None = None,
    observer: Observer | None = None,
) -> pd.DataFrame:
    """Run the closed loop and return the time series (one row per control period).

    ``observer``, if given, sees the plant at every row's time (e.g. to record its motion).
    """
    spec = scenario.spec
    context = scenario.plant_context(setup.plant)
    nominal = context.vehicle
    plant = guard.build_plant(setup.plant, context)
    dt = scenario.control_dt
    controller = guard.build_controller(
        setup.controller,
        ControllerContext(
            vehicle=nominal,
            speed=spec.speed_m_s,
            preview_distance=spec.control.preview_distance_m,
            control_dt=dt,
            options=spec.controllers.get(setup.controller, {}),
            source=scenario.source,
        )
    )
    lane = scenario.lane_reference()
    sensors = Sensors(
        lane,
        spec.control.preview_distance_m,
        spec.noise.position_m,
        math.radians(spec.noise.yaw_deg),
        np.random.default_rng(setup.seed),
    )
    limiter = SteeringLimiter(
        math.radians(spec.control.max_steer_deg), math.radians(spec.control.max_steer_rate_deg_s)
    )
    start = lane.road.at(0.0)
    state = plant.reset(Pose(start.x, start.y, start.heading), spec.speed_m_s)
    controller.reset()
    limiter.reset()

    n_steps = max(1, round(spec.duration_s / dt))
    log = np.empty((n_steps, len(BASE_COLUMNS)))
    extras: dict[str, np.ndarray] = {}
    for k in range(n_steps):
        t = k * dt
        measurement = sensors.measure(state.pose, state.vx, t)
        command = controller.update(measurement, dt)
        geometry = lane.geometry(state.pose, t)
        if abs(geometry.offset) > spec.max_lane_offset_m:
            raise RunFailed(f"{scenario.name}: {setup.controller} on {setup.plant} diverged: "
                            f"the CG is {geometry.offset:+.2f} m from the lane at t={t:.2f} s "
                            f"(limit max_lane_offset_m = {spec.max_lane_offset_m} m)")
        log[k] = (
            t, state.x, state.y, state.yaw, state.vx, state.vy, state.yaw_rate, state.ay,
            command, state.steer, geometry.station, geometry.offset, geometry.curvature,
            lane.shift(t), geometry.heading_error, measurement.lateral_offset_cg,
            measurement.yaw_error_cg, measurement.preview_offset, measurement.preview_yaw_error,
            measurement.target_heading,
        )  # fmt: skip
        _record_extra(extras, state, k, n_steps)
        if observer is not None:
            observer(t, plant)
        state = plant.step(limiter.apply(command, dt), dt)
        _check_finite(state, setup, t + dt)
        if progress is not None:
            progress(k + 1, n_steps)
    frame = pd.DataFrame(log, columns=list(BASE_COLUMNS))
    for name, values in extras.items():
        frame[name] = values
    return frame


def _record_extra(extras: dict[str, np.ndarray], state: VehicleState, k: int, n: int) -> None:
    for name, value in state.extra.items():
        if name not in extras:
            extras[name] = np.full(n, np.nan)
        extras[name][k] = value


def _check_finite(state: VehicleState, setup: RunSetup, t: float) -> None:
    values = (state.x, state.y, state.yaw, state.vx, state.vy, state.yaw_rate, state.ay)
    if not all(math.isfinite(v) for v in values):
        raise RunFailed(f"plant {setup.plant!r} diverged (non-finite state) at t={t:.3f} s")
