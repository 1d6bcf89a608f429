"""The reported a_y (lkbench.vehicle.kinematics) against two independent readings of the same
run: the second difference of the logged CG positions, and v r in the steady turn."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from lkbench.api import run
from lkbench.interfaces import VehicleState
from lkbench.vehicle.kinematics import LateralAcceleration, period_lateral_acceleration


def _state(vx: float, vy: float, yaw: float) -> VehicleState:
    return VehicleState(0.0, 0.0, 0.0, yaw, vx, vy, 0.0, 0.0, 0.0)


def test_the_period_mean_of_a_uniform_turn_is_its_centripetal_acceleration() -> None:
    speed, yaw_rate, dt, sideslip = 22.0, 0.3, 0.01, 0.02
    vx, vy = speed * math.cos(sideslip), speed * math.sin(sideslip)
    before = _state(vx, vy, 3.1)  # across the +-pi wrap of the yaw
    after = _state(vx, vy, 3.1 + yaw_rate * dt)
    exact = vx * yaw_rate * (1.0 - (yaw_rate * dt) ** 2 / 24.0)
    assert period_lateral_acceleration(before, vx, vy, after.yaw, dt) == pytest.approx(
        exact, rel=1e-9)


def test_the_reported_value_is_not_half_a_period_late() -> None:
    """A linear ramp a(t) = j t: the line through two period means gives j t exactly."""
    jerk, dt, speed = 2.0, 0.01, 20.0
    estimate = LateralAcceleration()
    assert estimate.update(None, speed, 0.0, 0.0, 0.0) == 0.0  # a run starts rolling straight
    before, reported = _state(speed, 0.0, 0.0), []
    for k in range(1, 6):  # straight heading, v_y(t) = j t^2 / 2
        vy = jerk * (k * dt) ** 2 / 2.0
        reported.append(estimate.update(before, speed, vy, 0.0, dt))
        before = _state(speed, vy, 0.0)
    assert reported[1:] == pytest.approx([jerk * k * dt for k in range(2, 6)], rel=1e-9)


def _second_difference_ay(frame: pd.DataFrame) -> np.ndarray:
    """e_y(yaw_k) . (p_(k+1) - 2 p_k + p_(k-1)) / dt^2 from the logged CG positions."""
    t = frame["time_s"].to_numpy()
    dt = t[1] - t[0]
    x, y, yaw = (frame[c].to_numpy() for c in ("x_m", "y_m", "yaw_rad"))
    ax = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
    ay = (y[2:] - 2 * y[1:-1] + y[:-2]) / dt**2
    return -np.sin(yaw[1:-1]) * ax + np.cos(yaw[1:-1]) * ay


@pytest.mark.parametrize("plant", ["single_track", "multibody"])
def test_ay_agrees_with_the_logged_positions_and_the_steady_turn(plant: str) -> None:
    frame = run("circle_300", controller="cubic", plant=plant).timeseries
    reported = frame["ay_m_s2"].to_numpy()[1:-1]
    from_positions = _second_difference_ay(frame)
    peak = np.max(np.abs(reported))
    # O(dt^2) readings of one signal: they agree to 1 % of the peak at every sample
    assert np.max(np.abs(reported - from_positions)) < 0.01 * peak
    assert np.max(np.abs(from_positions)) == pytest.approx(peak, rel=0.01)
    # the steady turn on the 300 m circle: a_y = vx r = vx^2 / R
    last = frame.iloc[-1]
    assert last["ay_m_s2"] == pytest.approx(last["vx_m_s"] * last["yaw_rate_rad_s"], rel=2e-3)
