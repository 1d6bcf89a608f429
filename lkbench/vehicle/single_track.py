"""Linear single-track (bicycle, 2-DOF) vehicle model with planar kinematics.

Paper Eqs. (1)-(7), corrected (docs/model.md): with per-tire cornering stiffness C and
two tires per axle,

    m (v' + u r) = 2 (F_f + F_r),        I_z r' = 2 (a F_f - b F_r),
    F_f = C_f alpha_f,  alpha_f = delta - (v + a r)/u,
    F_r = C_r alpha_r,  alpha_r = (b r - v)/u,

where u is the constant longitudinal speed, v the lateral velocity of the CG and r the
yaw rate, all in vehicle axes (ISO 8855). The pose (X, Y, yaw) follows from
X' = u cos(yaw) - v sin(yaw), Y' = u sin(yaw) + v cos(yaw), yaw' = r. Integration:
classical fixed-step Runge-Kutta 4 with the steering angle held over the step, in
substeps of at most ``max_step_s`` and short enough for RK4 to be stable at the speed.

Validity: the linear tires know no friction limit, so the plant flags every sample whose
|a_y| exceeds mu*g (extra signal ``friction_exceeded``, 1 or 0). The option
``tire_law = "fiala"`` saturates each tire instead: the Fiala brush law on the static
axle load, F = C alpha (1 - s + s^2/3) with s = |C alpha| / (3 mu F_z), mu F_z from s = 1
on (the multi-body plant's Fiala law for pure side slip).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from lkbench.errors import LkbenchError
from lkbench.interfaces import Pose, VehicleState
from lkbench.validation import StrictModel, validate
from lkbench.vehicle.context import PlantContext
from lkbench.vehicle.kinematics import LateralAcceleration
from lkbench.vehicle.params import GRAVITY, VehicleParams

RK4_STABLE_STEP = 2.0
"""RK4 is stable on a real eigenvalue lambda for h |lambda| < 2.78; substeps keep h
|lambda| below 2.0."""
MIN_STEP_S = 1e-4
"""Shortest RK4 step [s] (as ``max_step_s``): lateral dynamics that need a shorter one
(absurd tire or mass data; the sedan at 1 m/s needs 12 ms) are refused at reset."""


class SingleTrackOptions(StrictModel):
    """Options of the ``single_track`` plant (scenario table ``[plants.single_track]``)."""

    max_step_s: float = Field(default=0.002, ge=MIN_STEP_S)
    """Longest RK4 substep [s]; below 0.1 ms a run costs 20 times the default for an
    error already below 1e-9 (RK4 at 2 ms)."""
    tire_law: Literal["linear", "fiala"] = "linear"
    """``linear``: the paper's model (no friction limit); ``fiala``: saturating tires."""
    min_speed_m_s: float = Field(default=1.0, gt=0)
    """Below this speed [m/s] the slip angles (v + a r)/u are not defined well: reset
    refuses it."""


@dataclass
class _State:
    x: float
    y: float
    yaw: float
    v: float
    r: float


class SingleTrackPlant:
    """The 2-DOF model at constant longitudinal speed; implements ``Plant``."""

    def __init__(
        self, params: VehicleParams, max_step: float = 0.002, tire_law: str = "linear",
        min_speed: float = 1.0,
    ) -> None:
        self.params = params
        self.max_step = max_step
        self.min_speed = min_speed
        self._saturating = tire_law == "fiala"
        self._state = _State(0.0, 0.0, 0.0, 0.0, 0.0)
        self._speed = 0.0
        self._time = 0.0
        self._reported: VehicleState | None = None
        self._ay = LateralAcceleration()
        self._stable_step = max_step
        m, iz, a, b = params.mass, params.yaw_inertia, params.a, params.b
        cf, cr = params.cornering_stiffness_front, params.cornering_stiffness_rear
        self._cf_m, self._cr_m = 2.0 * cf / m, 2.0 * cr / m
        self._cf_iz, self._cr_iz = 2.0 * a * cf / iz, 2.0 * b * cr / iz
        self.friction_limit = params.friction * GRAVITY
        """mu g [m/s^2]: the largest lateral acceleration the tires can give."""
        # 3 mu F_z / C per tire, F_z the static load: the slip at which a Fiala tire slides
        weight = m * GRAVITY
        self._slide_f = 3.0 * params.friction * weight * b / (2.0 * (a + b)) / cf
        self._slide_r = 3.0 * params.friction * weight * a / (2.0 * (a + b)) / cr

    def _lateral_dynamics(self, v: float, r: float, delta: float) -> tuple[float, float]:
        """Lateral acceleration a_y [m/s^2] and yaw acceleration r' [rad/s^2]."""
        u, p = self._speed, self.params
        alpha_f = delta - (v + p.a * r) / u
        alpha_r = (p.b * r - v) / u
        if self._saturating:  # F = C alpha_eff: the Fiala force as an effective slip
            alpha_f *= _fiala_ratio(abs(alpha_f) / self._slide_f)
            alpha_r *= _fiala_ratio(abs(alpha_r) / self._slide_r)
        ay = self._cf_m * alpha_f + self._cr_m * alpha_r
        return ay, self._cf_iz * alpha_f - self._cr_iz * alpha_r

    def _derivatives(self, s: _State, delta: float) -> tuple[float, float, float, float, float]:
        u = self._speed
        ay, r_dot = self._lateral_dynamics(s.v, s.r, delta)
        c, sn = math.cos(s.yaw), math.sin(s.yaw)
        return (u * c - s.v * sn, u * sn + s.v * c, s.r, ay - u * s.r, r_dot)

    def _report(self, delta: float, before: VehicleState | None, dt: float) -> VehicleState:
        """The state now, road-wheel angle ``delta`` [rad] held; a_y follows from the
        period ``dt`` [s] since ``before`` (``lkbench.vehicle.kinematics``; None: at reset)."""
        s = self._state
        ay = self._ay.update(before, self._speed, s.v, s.yaw, dt)
        self._reported = VehicleState(
            time=self._time,
            x=s.x,
            y=s.y,
            yaw=s.yaw,
            vx=self._speed,
            vy=s.v,
            yaw_rate=s.r,
            ay=ay,
            steer=delta,
            extra={"friction_exceeded": float(abs(ay) > self.friction_limit)},
        )
        return self._reported

    def reset(self, pose: Pose, speed: float) -> VehicleState:
        if speed < self.min_speed:
            raise LkbenchError(f"single-track plant: speed {speed:g} m/s is below "
                               f"min_speed_m_s {self.min_speed:g}: the slip angles "
                               "(v + a r)/u are not defined well")
        self._state = _State(pose.x, pose.y, pose.yaw, 0.0, 0.0)
        self._speed = speed
        self._time = 0.0
        fastest = self._fastest_mode()
        if RK4_STABLE_STEP / fastest < MIN_STEP_S:
            raise LkbenchError(
                f"single-track plant: its fastest lateral mode, {fastest:.3g} 1/s at "
                f"{speed:g} m/s, needs RK4 steps of {RK4_STABLE_STEP / fastest:.3g} s, shorter "
                f"than {MIN_STEP_S:g} s: check the tire and mass data")
        self._stable_step = min(self.max_step, RK4_STABLE_STEP / fastest)
        return self._report(0.0, None, 0.0)

    def _fastest_mode(self) -> float:
        """Largest |eigenvalue| [1/s] of the linear lateral dynamics at the speed (the
        Fiala law's slope never exceeds the linear one)."""
        u, p = self._speed, self.params
        jacobian = np.array([
            [-(self._cf_m + self._cr_m) / u, (p.b * self._cr_m - p.a * self._cf_m) / u - u],
            [-(self._cf_iz - self._cr_iz) / u, -(p.a * self._cf_iz + p.b * self._cr_iz) / u],
        ])  # fmt: skip
        return float(np.max(np.abs(np.linalg.eigvals(jacobian))))

    def step(self, delta: float, dt: float) -> VehicleState:
        n = max(1, math.ceil(dt / self._stable_step - 1e-9))
        h = dt / n
        for _ in range(n):
            self._state = self._rk4(self._state, delta, h)
        self._time += dt
        return self._report(delta, self._reported, dt)

    def _rk4(self, s: _State, delta: float, h: float) -> _State:
        def shifted(k: tuple[float, ...], f: float) -> _State:
            return _State(s.x + f * k[0], s.y + f * k[1], s.yaw + f * k[2],
                          s.v + f * k[3], s.r + f * k[4])

        k1 = self._derivatives(s, delta)
        k2 = self._derivatives(shifted(k1, h / 2), delta)
        k3 = self._derivatives(shifted(k2, h / 2), delta)
        k4 = self._derivatives(shifted(k3, h), delta)
        incr = [(a + 2 * b + 2 * c + d) * h / 6 for a, b, c, d in zip(k1, k2, k3, k4, strict=True)]
        return shifted(tuple(incr), 1.0)


def _fiala_ratio(s: float) -> float:
    """F / (C alpha) of the Fiala law at s = |C alpha| / (3 mu F_z)."""
    return 1.0 - s + s * s / 3.0 if s < 1.0 else 1.0 / (3.0 * s)


def steady_state_yaw_rate(params: VehicleParams, speed: float, delta: float) -> float:
    """Analytic steady yaw rate r = u delta / (l + K u^2) [rad/s] of the linear model."""
    return speed * delta / (params.wheelbase + params.understeer_gradient * speed**2)


def make_single_track(context: PlantContext) -> SingleTrackPlant:
    options = validate(
        SingleTrackOptions, context.options, context.source, "plants.single_track"
    )
    return SingleTrackPlant(context.perturbation.apply(context.vehicle), options.max_step_s,
                            options.tire_law, options.min_speed_m_s)
