"""LQR on the lateral error dynamics with curvature feed-forward (Rajamani 2012, Ch. 2-3).

Error states (vehicle relative to the lane, left > 0), at the CG:
x = [e1, e1', e2, e2'], e1 the lateral offset of the CG from the lane, e2 the vehicle
yaw minus the lane heading. With per-tire cornering stiffness C_f, C_r (two per axle)
and constant speed u, the single-track model gives x' = A x + B1 delta + B2 yaw_rate_des
(Rajamani Eq. 2.45). The gain K is the discrete-time LQR of (A, B1) held over one
control period (zero-order hold at ``control_dt``); the feed-forward is the steering
that makes e1 vanish in steady cornering at curvature kappa (Rajamani Eq. 3.12):

    delta_ff = l kappa + K_us m u^2 kappa ... written out in ``feedforward``,

and delta = -K x + delta_ff. e1' and e2' are not measured. e1' is taken kinematically as
u sin(e2) (the sideslip part, a few cm/s in these manoeuvres, is neglected): a
difference of e1 would turn the lane step of a lane change into a huge spike. e2' is the
difference of the measured e2 through a first-order low-pass filter (time constant
``rate_filter_s``). The curvature is read at the controller's own preview distance
u T_p (``preview_time_s``, default 0.2 s; ``lkbench.control.preview``), not at the
scenario's L: the feed-forward then leads a curve by T_p, about the time the steering
takes to build up the lateral acceleration, instead of by L/u (2.5 s at L = 54 m).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.linalg import expm, solve_discrete_are

from lkbench.control.context import ControllerContext
from lkbench.control.preview import preview_distance
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate
from lkbench.vehicle.params import VehicleParams


class LqrOptions(StrictModel):
    """Weights of the cost sum(x'Qx + R delta^2), Q = diag(q_offset, 0, q_heading, 0); the
    time constant [s] of the e2' filter; the preview time T_p [s] of the feed-forward."""

    q_offset_1_m2: float = Field(default=1.0, ge=0)
    q_heading_1_rad2: float = Field(default=1.0, ge=0)
    r_steer_1_rad2: float = Field(default=200.0, gt=0)
    rate_filter_s: float = Field(default=0.05, gt=0)
    preview_time_s: float = Field(default=0.2, ge=0, le=5.0)


def error_dynamics(p: VehicleParams, u: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B1) of Rajamani Eq. (2.45) for the states [e1, e1', e2, e2'] at speed u [m/s]."""
    cf, cr, m, iz, a, b = (p.cornering_stiffness_front, p.cornering_stiffness_rear, p.mass,
                           p.yaw_inertia, p.a, p.b)
    A = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -2 * (cf + cr) / (m * u), 2 * (cf + cr) / m, 2 * (-cf * a + cr * b) / (m * u)],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, -2 * (cf * a - cr * b) / (iz * u), 2 * (cf * a - cr * b) / iz,
         -2 * (cf * a**2 + cr * b**2) / (iz * u)],
    ])  # fmt: skip
    B1 = np.array([[0.0], [2 * cf / m], [0.0], [2 * cf * a / iz]])
    return A, B1


def discrete_lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                      dt: float) -> np.ndarray:
    """K of u = -K x for the zero-order-hold discretisation of (A, B) at ``dt`` [s]."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    phi = expm(block * dt)
    Ad, Bd = phi[:n, :n], phi[:n, n:]
    P = solve_discrete_are(Ad, Bd, Q, R)
    return np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def feedforward(p: VehicleParams, u: float, k3: float, curvature: float) -> float:
    """Steady-state steering [rad] that zeroes e1 on curvature [1/m] (Rajamani Eq. 3.12).

    delta_ff = l k + K_us u^2 k - k3 (b k - a m u^2 k / (2 C_r l)); K_us per-tire.
    """
    l = p.wheelbase  # noqa: E741  (the wheelbase symbol of the equations)
    ay = u * u * curvature
    return (l * curvature + p.understeer_gradient * ay
            - k3 * (p.b * curvature - p.a * p.mass * ay / (2 * p.cornering_stiffness_rear * l)))


class LqrController:
    """Implements ``Controller``; reads ahead at ``preview_distance`` [m] = u T_p."""

    def __init__(self, params: VehicleParams, speed: float, dt: float,
                 options: LqrOptions) -> None:
        A, B = error_dynamics(params, speed)
        Q = np.diag([options.q_offset_1_m2, 0.0, options.q_heading_1_rad2, 0.0])
        self.gain = discrete_lqr_gain(A, B, Q, np.array([[options.r_steer_1_rad2]]), dt)[0]
        self.params, self.speed = params, speed
        self.tau = options.rate_filter_s
        self.preview_distance = preview_distance(speed, options.preview_time_s)
        self.tuning = options.model_dump()
        self.reset()

    def reset(self) -> None:
        self._last_heading: float | None = None
        self._heading_rate = 0.0

    def update(self, measurement: Measurement, dt: float) -> float:
        e1, e2 = -measurement.lateral_offset_cg, -measurement.yaw_error_cg
        if self._last_heading is not None:
            raw = (e2 - self._last_heading) / dt
            self._heading_rate += dt / (self.tau + dt) * (raw - self._heading_rate)
        self._last_heading = e2
        x = np.array([e1, self.speed * np.sin(e2), e2, self._heading_rate])
        ff = feedforward(self.params, self.speed, float(self.gain[2]),
                         measurement.preview_curvature)
        return float(-self.gain @ x) + ff


def make_lqr(context: ControllerContext) -> LqrController:
    options = validate(LqrOptions, context.options, context.source, "controllers.lqr")
    return LqrController(context.vehicle, context.speed, context.control_dt, options)
