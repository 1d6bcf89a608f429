"""The closed loop: plant -> sensors -> controller -> steering limits -> plant.

One run is a pure function of (scenario, plant, controller, seed): it returns the
logged time series; the metrics are computed from it (``lkbench.sim.metrics``).
Each control period of ``1/rate_hz`` seconds: the sensors read the current state
(and report the angle applied over the last period), the controller returns a
road-wheel angle, the steering limits act on it and the plant advances by one period
holding that angle. ``ClosedLoop`` is that loop without
the controller, stepped one period at a time; ``simulate`` drives it with a controller,
the Gymnasium environment (``lkbench.envs``) with an agent's actions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pandas as pd

from lkbench.errors import LkbenchError, RunFailed
from lkbench.interfaces import Measurement, Plant, Pose, SteeringLimits, VehicleState
from lkbench.registry import (
    ControllerContext,
    default_plant,
)
from lkbench.scenario.config import Scenario
from lkbench.scenario.sensors import LaneGeometry, Sensors
from lkbench.sim import guard
from lkbench.sim.steering import SteeringLimiter
from lkbench.vehicle.params import load_vehicle_params

ProgressCallback = Callable[[int, int], None]
"""Called as progress(steps_done, steps_total)."""
Observer = Callable[[float, Plant], None]
"""Called as observer(time_s, plant) at every control instant, when the plant is in the
state of that time's row of the time series (before the step that follows it)."""

BASE_COLUMNS = (
    "time_s", "x_m", "y_m", "yaw_rad", "vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ay_m_s2",
    "steer_cmd_rad", "steer_applied_rad", "steer_rad", "lane_station_m", "lane_offset_m",
    "lane_curvature_1_m", "lane_shift_m", "heading_error_rad", "meas_lateral_offset_cg_m",
    "meas_yaw_error_cg_rad", "meas_preview_offset_m", "meas_preview_yaw_error_rad",
    "meas_target_heading_rad",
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


def steering_limits(scenario: Scenario) -> SteeringLimits:
    """The steering actuator's limits of ``scenario``'s ``[control]`` table."""
    control = scenario.spec.control
    return SteeringLimits(math.radians(control.max_steer_deg),
                          math.radians(control.max_steer_rate_deg_s))


def controller_context(scenario: Scenario, controller: str) -> ControllerContext:
    """What the controller named ``controller`` of a run of ``scenario`` is designed from:
    the nominal vehicle, speed, preview distance, control period, its options and the
    steering limits."""
    spec = scenario.spec
    return ControllerContext(
        vehicle=load_vehicle_params(scenario.vehicle_file),
        speed=spec.speed_m_s,
        preview_distance=spec.control.preview_distance_m,
        control_dt=scenario.control_dt,
        options=spec.controllers.get(controller, {}),
        source=scenario.source,
        steering=steering_limits(scenario),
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
    return simulate_run(scenario, setup, progress, observer).timeseries


class SimulatedRun(NamedTuple):
    """The ``timeseries`` of a run and the ``tuning`` of its controller: its own
    parameters (``Controller``) and ``preview_distance_m``, the distance [m] at which the
    sensors read ahead."""

    timeseries: pd.DataFrame
    tuning: dict[str, float]


def simulate_run(
    scenario: Scenario,
    setup: RunSetup,
    progress: ProgressCallback | None = None,
    observer: Observer | None = None,
) -> SimulatedRun:
    """:func:`simulate`, with the controller's tuning."""
    loop = ClosedLoop(scenario, setup.plant)
    controller = guard.build_controller(setup.controller,
                                        loop.controller_context(setup.controller))
    preview = controller.preview_distance()
    now = loop.reset(np.random.default_rng(setup.seed), preview)
    controller.reset()
    for k in range(loop.n_steps):
        command = controller.update(now.measurement, loop.dt)  # a finite float, or RunFailed
        if loop.off_lane:
            raise RunFailed(f"{scenario.name}: {setup.controller} on {setup.plant} diverged: "
                            f"the CG is {now.geometry.offset:+.2f} m from the lane at "
                            f"t={now.time:.2f} s (limit max_lane_offset_m = "
                            f"{scenario.spec.max_lane_offset_m} m)")
        if observer is not None:
            observer(now.time, loop.plant)
        now = loop.step(command)
        if progress is not None:
            progress(k + 1, loop.n_steps)
    return SimulatedRun(loop.timeseries(),
                        {"preview_distance_m": loop.preview_distance, **controller.tuning()})


class Instant(NamedTuple):
    """The loop at one control instant ``time`` [s]: the plant's ``state``, the sensors'
    ``measurement`` of it and the true (noise-free) ``geometry`` of the CG to the lane
    (a named tuple: one is made per control period)."""

    time: float
    state: VehicleState
    measurement: Measurement
    geometry: LaneGeometry


class ClosedLoop:
    """Plant, sensors and steering limits of a scenario, stepped one control period at a
    time; the controller stays outside (``simulate`` runs one, ``lkbench.envs`` an agent).

    :meth:`reset` places the vehicle at the start of the road and returns the first
    instant; :meth:`step` logs the current instant with the command as one row of the time
    series, holds the limited command for one period and returns the next instant.

    Attributes
    ----------
    plant : Plant
        The simulated plant (built once, reset by every :meth:`reset`).
    vehicle : VehicleParams
        The nominal vehicle, the one controllers are designed for.
    dt : float
        Control period [s].
    n_steps : int
        Control periods in the scenario's duration.
    limiter : SteeringLimiter
        The steering limits every command goes through.
    applied : float
        Road-wheel angle [rad] the plant held over the last period (after the limits).
    preview_distance : float
        Distance [m] ahead of the CG at which the sensors read (set by :meth:`reset`).
    now : Instant
        The current instant.
    """

    def __init__(self, scenario: Scenario, plant: str) -> None:
        spec = scenario.spec
        context = scenario.plant_context(plant)
        self.scenario = scenario
        self.plant_name = plant
        self.vehicle = context.vehicle
        self.plant = guard.build_plant(plant, context)
        self.dt = scenario.control_dt
        self.n_steps = max(1, round(spec.duration_s / self.dt))
        limits = steering_limits(scenario)
        self.limiter = SteeringLimiter(limits.max_angle, limits.max_rate)
        self.applied = 0.0
        self.preview_distance = spec.control.preview_distance_m

    def controller_context(self, controller: str) -> ControllerContext:
        """What ``controller`` is built from in this loop."""
        return controller_context(self.scenario, controller)

    def reset(self, rng: np.random.Generator, preview_distance: float | None = None) -> Instant:
        """Start a run whose sensor noise is drawn from ``rng``, the sensors reading ahead at
        ``preview_distance`` [m] (default: the scenario's); return its first instant."""
        spec = self.scenario.spec
        self._lane = self.scenario.lane_reference()
        self.preview_distance = (spec.control.preview_distance_m if preview_distance is None
                                 else preview_distance)
        self._sensors = Sensors(
            self._lane,
            self.preview_distance,
            spec.noise.position_m,
            math.radians(spec.noise.yaw_deg),
            rng,
        )
        start = self._lane.road.at(0.0)
        state = self.plant.reset(Pose(start.x, start.y, start.heading), spec.speed_m_s)
        self.limiter.reset()
        self.applied = 0.0
        self._k = 0
        self._log = np.empty((self.n_steps, len(BASE_COLUMNS)))
        self._extras: dict[str, np.ndarray] = {}
        self.now = self._observe(state)
        return self.now

    def step(self, command: float) -> Instant:
        """Log the current instant with road-wheel angle ``command`` [rad], hold it through
        the steering limits for one period and return the next instant."""
        if self._k >= self.n_steps:
            raise LkbenchError(f"{self.scenario.name}: the run is over after "
                               f"{self.n_steps} steps; reset() starts another")
        k, t, lane, log = self._k, self.now.time, self._lane, self._log
        state, geometry, measurement = self.now.state, self.now.geometry, self.now.measurement
        self.applied = self.limiter.apply(command, self.dt)
        log[k] = (
            t, state.x, state.y, state.yaw, state.vx, state.vy, state.yaw_rate, state.ay,
            command, self.applied, state.steer, geometry.station, geometry.offset,
            geometry.curvature,
            lane.shift(t), geometry.heading_error, measurement.lateral_offset_cg,
            measurement.yaw_error_cg, measurement.preview_offset, measurement.preview_yaw_error,
            measurement.target_heading,
        )  # fmt: skip
        _record_extra(self._extras, state, k, self.n_steps)
        state = self.plant.step(self.applied, self.dt)
        _check_finite(state, self.plant_name, t + self.dt)
        self._k += 1
        self.now = self._observe(state)
        return self.now

    @property
    def steps_done(self) -> int:
        """Control periods stepped since :meth:`reset`."""
        return self._k

    @property
    def off_lane(self) -> bool:
        """The CG is now farther from the lane than the scenario's ``max_lane_offset_m``."""
        return abs(self.now.geometry.offset) > self.scenario.spec.max_lane_offset_m

    def timeseries(self) -> pd.DataFrame:
        """The rows logged since :meth:`reset` (columns ``BASE_COLUMNS``, then the
        plant's extra signals)."""
        frame = pd.DataFrame(self._log[: self._k], columns=list(BASE_COLUMNS))
        for name, values in self._extras.items():
            frame[name] = values[: self._k]
        return frame

    def _observe(self, state: VehicleState) -> Instant:
        time = self._k * self.dt
        pose = state.pose
        geometry = self._lane.geometry(pose, time)
        measurement = self._sensors.measure(pose, state.vx, time, self.applied, geometry)
        return Instant(time, state, measurement, geometry)


def _record_extra(extras: dict[str, np.ndarray], state: VehicleState, k: int, n: int) -> None:
    for name, value in state.extra.items():
        if name not in extras:
            extras[name] = np.full(n, np.nan)
        extras[name][k] = value


def _check_finite(state: VehicleState, plant: str, t: float) -> None:
    values = (state.x, state.y, state.yaw, state.vx, state.vy, state.yaw_rate, state.ay)
    if not all(map(math.isfinite, values)):
        raise RunFailed(f"plant {plant!r} diverged (non-finite state) at t={t:.3f} s")
