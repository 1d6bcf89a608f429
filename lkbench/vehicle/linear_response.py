"""Time responses of the linear single-track model by exact discretisation (scipy lsim).

An independent route to the responses the plants compute step by step: the state-space
matrices of :func:`single_track_matrices` integrated by
``scipy.signal.lsim`` (matrix exponential, input linear between samples), with no
part of the ``single_track`` plant's Runge-Kutta code. Vehicle axes, ISO 8855.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from lkbench.vehicle.params import VehicleParams


def single_track_matrices(vehicle: VehicleParams, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear single-track model d/dt [v, γ] = A [v, γ] + B δ at forward speed u [m/s].

    Per-tire cornering stiffness, two tires per axle: m(v' + uγ) = 2(F_f + F_r),
    I_z γ' = 2(a F_f − b F_r), F_f = C_f (δ − (v + aγ)/u), F_r = C_r (bγ − v)/u.
    """
    if not speed > 0.0:
        raise ValueError(f"design speed must be > 0 m/s (got {speed})")
    m, iz, a, b = vehicle.mass, vehicle.yaw_inertia, vehicle.a, vehicle.b
    cf, cr = vehicle.cornering_stiffness_front, vehicle.cornering_stiffness_rear
    u = speed
    a_mat = np.array(
        [
            [-2 * (cf + cr) / (m * u), -u - 2 * (a * cf - b * cr) / (m * u)],
            [-2 * (a * cf - b * cr) / (iz * u), -2 * (a**2 * cf + b**2 * cr) / (iz * u)],
        ]
    )
    b_mat = np.array([[2 * cf / m], [2 * a * cf / iz]])
    return a_mat, b_mat


@dataclass(frozen=True)
class LinearResponse:
    """Outputs at the sample times: lateral velocity v [m/s], yaw rate r [rad/s],
    lateral acceleration a_y = v' + u r [m/s^2], yaw [rad] and the global CG
    position X, Y [m] (start at the origin heading along X)."""

    t: np.ndarray
    v: np.ndarray
    yaw_rate: np.ndarray
    ay: np.ndarray
    yaw: np.ndarray
    x: np.ndarray
    y: np.ndarray


def linear_response(
    vehicle: VehicleParams, speed: float, t: np.ndarray, road_wheel_angle: np.ndarray
) -> LinearResponse:
    """Response to the road-wheel angle [rad] sampled at ``t`` [s] (from rest, t[0] = 0)."""
    a, b = single_track_matrices(vehicle, speed)
    c = np.vstack([np.eye(2), a[0] + np.array([0.0, speed])])
    d = np.array([[0.0], [0.0], [b[0, 0]]])
    _, outputs, _ = signal.lsim((a, b, c, d), road_wheel_angle, t)
    v, r, ay = outputs.T
    yaw = _cumulative(t, r)
    x = _cumulative(t, speed * np.cos(yaw) - v * np.sin(yaw))
    y = _cumulative(t, speed * np.sin(yaw) + v * np.cos(yaw))
    return LinearResponse(t, v, r, ay, yaw, x, y)


def _cumulative(t: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Trapezoidal running integral of ``rate`` from t[0]."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
