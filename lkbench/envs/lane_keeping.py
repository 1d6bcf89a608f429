"""``lkbench/LaneKeeping-v0``: a scenario's closed loop as a Gymnasium environment.

The environment is the loop of ``lkbench run`` (``lkbench.sim.loop.ClosedLoop``) with the
controller replaced by the agent: one ``step`` is one control period of the scenario.
Observation, action, reward, termination, truncation and seeding are documented in
``docs/gym.md``; the numbers below are the ones that page states.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
import pandas as pd
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from lkbench.errors import LkbenchError
from lkbench.registry import ControllerContext, default_plant, unknown_plant
from lkbench.scenario.config import Scenario, load_scenario, override_strings
from lkbench.sim.loop import ClosedLoop, Instant
from lkbench.sim.metrics import compute_metrics, settings_for

OBSERVATION = (
    "lateral_offset_cg", "yaw_error_cg", "preview_offset", "preview_yaw_error",
    "target_heading", "preview_curvature", "speed", "steer_applied",
)  # fmt: skip
"""Names of the observation vector's entries, in order (the first seven are the
``Measurement`` fields of the same names; ``steer_applied`` is the loop's)."""

CURVATURE_BOUND = 1.0
"""Bound of the observed preview curvature [1/m] (a lane radius of 1 m)."""


class LaneKeepingEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One scenario of lkbench, driven by an agent that commands the road-wheel angle.

    Parameters
    ----------
    scenario : str, path-like or Scenario
        A shipped scenario's name (``"lane_change"``, ...), a TOML path, or a scenario
        from ``lkbench.load_scenario``.
    plant : str, optional
        ``"multibody"`` or ``"single_track"`` (or a registered plugin plant); default:
        the scenario's ``plant`` key, else the most faithful plant installed.
    overrides : mapping of str to value, optional
        Dotted scenario keys to set, as ``lkbench run --set`` (only with a name or path).
    offset_scale_m : float
        Lateral offset [m] at which the tracking term of the reward has fallen to 1/e.
    rate_weight : float
        Weight of the steering-rate penalty in the reward.
    render_mode : None
        No rendering mode is offered (``lkbench render`` replays multi-body runs).

    Notes
    -----
    Observation (float64, clipped to the space): the entries ``OBSERVATION`` in order;
    offsets in m, angles in rad, curvature in 1/m, speed in m/s. Action (float64, shape
    (1,)): the road-wheel angle command [rad] within ±``max_steer_deg``; it goes through
    the steering limits (angle and rate) of ``lkbench run``. Reward per step, with y [m]
    the true CG offset from the lane after the step and δ̇ [rad/s] the rate of the applied
    angle over it::

        r = exp(-(y / offset_scale_m)²) - rate_weight · (δ̇ / max_steer_rate)²

    Terminated when |y| exceeds the scenario's ``max_lane_offset_m``; truncated at the
    scenario's duration. The sensor noise is drawn from ``np_random``: ``reset(seed=s)``
    gives the noise of ``lkbench run --seed s``; the first reset without a seed uses the
    scenario's ``seed``. A plant that fails (``RunFailed``) raises out of ``step``.
    """

    def __init__(
        self,
        scenario: str | os.PathLike[str] | Scenario = "lane_change",
        plant: str | None = None,
        overrides: Mapping[str, Any] | None = None,
        offset_scale_m: float = 1.0,
        rate_weight: float = 0.1,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise LkbenchError(f"LaneKeeping-v0: render_mode {render_mode!r}: the "
                               "environment has no render modes")
        if not offset_scale_m > 0.0:
            raise LkbenchError(f"LaneKeeping-v0: offset_scale_m must be > 0, got {offset_scale_m}")
        if not rate_weight >= 0.0:
            raise LkbenchError(f"LaneKeeping-v0: rate_weight must be >= 0, got {rate_weight}")
        if isinstance(scenario, Scenario):
            if overrides:
                raise LkbenchError("LaneKeeping-v0: overrides: give them to load_scenario() "
                                   "with a Scenario")
            loaded = scenario
        else:
            loaded = load_scenario(str(scenario), override_strings(overrides))
        chosen = plant or loaded.spec.plant or default_plant()
        problem = unknown_plant(chosen)
        if problem:
            raise LkbenchError(problem)
        self.render_mode = render_mode
        self.offset_scale_m = offset_scale_m
        self.rate_weight = rate_weight
        self.loop = ClosedLoop(loaded, chosen)
        self._done = True  # until reset()

        spec = loaded.spec
        max_steer = self.loop.limiter.max_angle
        offset = spec.max_lane_offset_m + spec.control.preview_distance_m
        high = np.array([offset, math.pi, offset, math.pi, math.pi, CURVATURE_BOUND,
                         2.0 * spec.speed_m_s, max_steer])
        low = -high
        low[OBSERVATION.index("speed")] = 0.0
        self._bounds = (low, high)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Box(-max_steer, max_steer, shape=(1,), dtype=np.float64)

    @property
    def scenario(self) -> Scenario:
        """The validated scenario the environment runs."""
        return self.loop.scenario

    @property
    def control_dt(self) -> float:
        """Duration [s] of one step (the scenario's control period)."""
        return self.loop.dt

    def controller_context(self, controller: str) -> ControllerContext:
        """What ``controller`` is built from in ``lkbench run`` of this scenario and plant
        (for ``lkbench.sim.guard.build_controller``)."""
        return self.loop.controller_context(controller)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Place the vehicle at the start of the road; ``seed`` reseeds the sensor noise
        (``options`` are not used)."""
        if seed is None and self._np_random is None:
            seed = self.scenario.spec.seed
        super().reset(seed=seed)
        now = self.loop.reset(self.np_random)
        self._done = False
        return self._observation(now), self._info(now)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the road-wheel angle ``action[0]`` [rad] (through the steering limits) for
        one control period."""
        if self._done:
            raise ResetNeeded("LaneKeeping-v0: no episode is running; call reset()")
        command = float(np.asarray(action, dtype=np.float64).reshape(1)[0])
        if not math.isfinite(command):
            raise LkbenchError(f"LaneKeeping-v0: action {command} is not finite")
        before = self.loop.applied
        now = self.loop.step(command)
        rate = (self.loop.applied - before) / self.loop.dt
        reward = (math.exp(-((now.geometry.offset / self.offset_scale_m) ** 2))
                  - self.rate_weight * (rate / self.loop.limiter.max_rate) ** 2)
        terminated = self.loop.off_lane
        truncated = self.loop.steps_done == self.loop.n_steps
        self._done = terminated or truncated
        return self._observation(now), reward, terminated, truncated, self._info(now)

    def timeseries(self) -> pd.DataFrame:
        """The episode so far as ``lkbench run``'s time series (one row per step)."""
        return self.loop.timeseries()

    def metrics(self) -> dict[str, float]:
        """The metrics of ``lkbench run`` (``docs/metrics.md``) of the episode so far."""
        return compute_metrics(self.timeseries(), settings_for(self.scenario))

    def _observation(self, now: Instant) -> np.ndarray:
        m = now.measurement
        values = np.array([m.lateral_offset_cg, m.yaw_error_cg, m.preview_offset,
                           m.preview_yaw_error, m.target_heading, m.preview_curvature,
                           m.speed, self.loop.applied])
        return np.clip(values, *self._bounds)

    def _info(self, now: Instant) -> dict[str, Any]:
        return {"measurement": now.measurement, "state": now.state,
                "lane_offset_m": now.geometry.offset}
