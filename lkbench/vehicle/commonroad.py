"""The ``commonroad_mb`` plant: CommonRoad's 29-state multi-body model as a third opinion.

The equations are CommonRoad's own (``vehiclemodels.vehicle_dynamics_mb``, the optional
extra ``lkbench[commonroad]``), fed with lkbench's vehicle (``commonroad_params``;
docs/vehicle.md lists the mapping). Per ``step(delta, dt)``: the road-wheel angle is set
as CommonRoad's steering state and held (steering velocity input 0, so the model's
0.4 rad/s steering-rate limit does not act: the closed loop has its own actuator
limits); a PI speed controller, as the multi-body plant's, gives the acceleration input
once per control period; classical RK4 integrates in fixed substeps of ``timestep_s``.

CommonRoad's model has one tire parameter set for all four wheels, but lkbench's axles
have their own cornering stiffness: the parameter object handed to the model answers
``p.tire`` with the front axle's coefficients for the front wheels and the rear's for
the rear. The model reads ``p.tire`` 16 times per call, in the wheel order LF, RF, LR,
RR four times over (commonroad-vehicle-models 3.0.x); every call is checked to have read
it so, else the plant stops with an error.

Frames: CommonRoad's equations are written with y to the right (its left wheels run at
u + r T/2); read in ISO 8855 axes, as lkbench reads the position, yaw, velocities and
steering, its car is the mirror image of itself: CommonRoad's left wheels are lkbench's
right ones and its roll angle is minus lkbench's. Reported: CommonRoad's reference point
is the CG; vx, vy its velocity in vehicle axes (x[3], x[10]), ay the sprung mass's
lateral acceleration; ``extra`` has ``roll_rad`` (sprung mass, ISO: > 0 leaning right)
and the four vertical tire loads ``fz_*_n``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

from pydantic import Field

from lkbench.errors import LkbenchError, RunFailed
from lkbench.interfaces import Pose, VehicleState
from lkbench.validation import StrictModel, validate
from lkbench.vehicle.commonroad_params import CommonRoadValues, commonroad_values
from lkbench.vehicle.context import PlantContext

EXTRA = "commonroad"
WHEEL_ORDER = ("front", "front", "rear", "rear")
"""Axle of each of the model's four reads of ``p.tire`` in one pass (LF, RF, LR, RR)."""
TIRE_READS = 16
"""Reads of ``p.tire`` per call of vehicle_dynamics_mb: 4 tire functions x 4 wheels."""
RK4_STABLE_STEP = 2.0
"""Substeps keep h |lambda| below 2.0 (RK4 is stable on a real eigenvalue for 2.78)."""
MAX_PI_GAIN = 0.5
"""The speed PI runs once per control period dt: bandwidth * dt must stay below this."""
ISO_LOAD_KEYS = ("fz_fr_n", "fz_fl_n", "fz_rr_n", "fz_rl_n")
"""lkbench's names of CommonRoad's wheels LF, RF, LR, RR (the mirror image, see above)."""
# state indices of CommonRoad's MB model
STEER, VX, YAW, YAW_RATE, ROLL, PITCH, VY, Z_S = 2, 3, 4, 5, 6, 8, 10, 11
ROLL_F, Z_F, ROLL_R, Z_R = 13, 16, 18, 21


class CommonRoadOptions(StrictModel):
    """Options of the ``commonroad_mb`` plant (scenario table ``[plants.commonroad_mb]``)."""

    timestep_s: float = Field(default=0.002, ge=1e-4, le=0.005)
    """Longest RK4 step [s], shortened at reset for the wheel-spin mode (``_spin_mode``).
    At 2 ms the yaw rate of a J-turn and of a 100 deg sine steer at 22 m/s agree with
    0.25 ms to 1e-7 of its peak (4 ms: 2e-6); 5 ms is near the RK4 limit of the spin mode
    at 22 m/s."""
    speed_bandwidth_rad_s: float = Field(default=2.0, gt=0.0, le=20.0)
    """Closed-loop bandwidth of the speed PI (critically damped) [rad/s], as the
    multi-body plant's."""
    max_sideslip_deg: float = Field(default=15.0, gt=0.0, le=90.0)
    """A run whose sideslip angle of the CG exceeds this [deg] is stopped: the car spins
    (as on the multi-body plant; CommonRoad's slips divide by wheel speeds that a spin
    takes to zero)."""
    min_speed_m_s: float = Field(default=5.0, gt=0.0)
    """Below this speed the slips are ill-defined (CommonRoad switches to a kinematic
    model below 0.1 m/s): reset refuses it."""


def _import_model() -> tuple[Callable[..., list[float]], Callable[..., list[float]], Any]:
    """CommonRoad's MB dynamics, its initial state and the default parameter set."""
    try:
        from vehiclemodels.init_mb import init_mb
        from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
        from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    except ImportError as exc:
        raise LkbenchError(f"plant commonroad_mb needs CommonRoad's vehicle models: pip "
                           f"install 'lkbench[{EXTRA}]' ({exc})") from None
    return vehicle_dynamics_mb, init_mb, parameters_vehicle2()


class _AxleTires:
    """CommonRoad's parameter object with a per-axle ``tire``: all fields of ``base``
    as plain attributes (fast to read), ``tire`` cycling front, front, rear, rear."""

    def __init__(self, base: Any, front: Any, rear: Any) -> None:
        self.__dict__.update(vars(base))
        self._by_read = [front if axle == "front" else rear for axle in WHEEL_ORDER]
        self.reads = 0

    @property
    def tire(self) -> Any:
        tire = self._by_read[self.reads % len(WHEEL_ORDER)]
        self.reads += 1
        return tire


def commonroad_parameters(values: CommonRoadValues, base: Any) -> _AxleTires:
    """``base`` (CommonRoad's ``parameters_vehicle2``) with the mapped ``values``."""
    tire = dataclasses.replace(base.tire, **values.tire)
    front = dataclasses.replace(tire, **dataclasses.asdict(values.front))
    rear = dataclasses.replace(tire, **dataclasses.asdict(values.rear))
    return _AxleTires(dataclasses.replace(base, **values.body), front, rear)


class CommonRoadPlant:
    """CommonRoad's multi-body model at a held speed; implements ``Plant``."""

    def __init__(self, values: CommonRoadValues, options: CommonRoadOptions) -> None:
        self._dynamics, self._init, base = _import_model()
        self.params: Any = commonroad_parameters(values, base)
        self.options = options
        self._x: list[float] = []
        self._step = options.timestep_s
        self._time = 0.0
        self._speed_ref = 0.0
        self._integral = 0.0
        self._accel = 0.0

    def _f(self, x: Sequence[float], accel: float) -> list[float]:
        p = self.params
        p.reads = 0
        dx = self._dynamics(list(x), [0.0, accel], p)
        if p.reads != TIRE_READS:
            raise LkbenchError(f"plant commonroad_mb: vehicle_dynamics_mb read the tire "
                               f"parameters {p.reads} times, not {TIRE_READS}: this version "
                               "of commonroad-vehicle-models is not supported")
        return dx

    def reset(self, pose: Pose, speed: float) -> VehicleState:
        if speed < self.options.min_speed_m_s:
            raise LkbenchError(f"commonroad_mb plant: speed {speed:g} m/s is below "
                               f"min_speed_m_s {self.options.min_speed_m_s:g}")
        p = self.params
        x = [float(v) for v in self._init([pose.x, pose.y, 0.0, speed, pose.yaw, 0.0, 0.0], p)]
        # static equilibrium of the sprung mass on its springs (init_mb leaves it at z = 0)
        x[PITCH] = (x[Z_R] - x[Z_F]) / (p.a + p.b)
        x[Z_S] = x[Z_F] + p.a * x[PITCH]
        self._x = x
        self._step = min(self.options.timestep_s, RK4_STABLE_STEP / self._spin_mode(speed))
        self._time = 0.0
        self._speed_ref = speed
        self._integral = 0.0
        self._accel = 0.0
        return self._report()

    def _spin_mode(self, speed: float) -> float:
        """|eigenvalue| [1/s] of the stiffest wheel-spin mode at ``speed`` [m/s]: the slip
        1 - R omega / u makes the tire a damper K_x R^2 / u on the wheel inertia (the
        model's fastest mode at low speed: 2000 1/s for the sedan at 5 m/s)."""
        p = self.params
        loads = self._tire_loads()
        slip_stiffness = max(tire.p_kx1 * load for tire, load in zip(p._by_read, loads,
                                                                      strict=True))
        return slip_stiffness * p.R_w**2 / (p.I_y_w * speed)

    def step(self, delta: float, dt: float) -> VehicleState:
        if not self._x:
            raise LkbenchError("commonroad_mb plant: step() before reset()")
        self._accel = self._speed_control(dt)
        x = self._x
        x[STEER] = delta
        n = max(1, math.ceil(dt / self._step - 1e-9))
        h = dt / n
        try:
            for _ in range(n):
                x = self._rk4(x, h)
        except (ArithmeticError, ValueError) as exc:  # a slip or load beyond its formula
            raise RunFailed(f"commonroad_mb plant diverged in the step from "
                            f"t={self._time:.3f} s ({type(exc).__name__}: {exc})") from None
        if not all(math.isfinite(v) for v in x):
            raise RunFailed(f"commonroad_mb plant diverged in the step from t={self._time:.3f} s")
        self._x = x
        self._time += dt
        state = self._report()
        self._check(state)
        return state

    def _check(self, state: VehicleState) -> None:
        """Raise RunFailed if the car spins or a wheel lifts off."""
        when = f"at t={state.time:.3f} s"
        sideslip = math.atan2(state.vy, state.vx)
        limit = self.options.max_sideslip_deg
        if abs(math.degrees(sideslip)) > limit:
            raise RunFailed(f"commonroad_mb plant: the car spins: sideslip "
                            f"{math.degrees(sideslip):+.1f}° {when} (limit max_sideslip_deg = "
                            f"{limit:g})")
        for key in ISO_LOAD_KEYS:
            if state.extra[key] <= 0.0:
                raise RunFailed(f"commonroad_mb plant: wheel {key[3:5]} lifted off {when}")

    def _rk4(self, x: list[float], h: float) -> list[float]:
        a = self._accel
        k1 = self._f(x, a)
        k2 = self._f([xi + 0.5 * h * ki for xi, ki in zip(x, k1, strict=True)], a)
        k3 = self._f([xi + 0.5 * h * ki for xi, ki in zip(x, k2, strict=True)], a)
        k4 = self._f([xi + h * ki for xi, ki in zip(x, k3, strict=True)], a)
        return [xi + h / 6.0 * (p + 2.0 * q + 2.0 * r + s)
                for xi, p, q, r, s in zip(x, k1, k2, k3, k4, strict=True)]

    def _speed_control(self, dt: float) -> float:
        """Acceleration input [m/s^2] of the critically damped speed PI for the next dt."""
        bandwidth = self.options.speed_bandwidth_rad_s
        if bandwidth * dt > MAX_PI_GAIN:
            raise LkbenchError(f"commonroad_mb plant: speed_bandwidth_rad_s {bandwidth:g} at a "
                               f"control period of {dt:g} s: the speed PI needs bandwidth * "
                               f"period <= {MAX_PI_GAIN}")
        error = self._speed_ref - self._x[VX]
        self._integral += error * dt
        return 2.0 * bandwidth * error + bandwidth**2 * self._integral

    def _tire_loads(self) -> list[float]:
        """Vertical tire loads [N] in CommonRoad's wheel order LF, RF, LR, RR (its tire
        deflection law)."""
        x, p = self._x, self.params
        loads = []
        for roll, z, track in ((x[ROLL_F], x[Z_F], p.T_f), (x[ROLL_R], x[Z_R], p.T_r)):
            common = z + p.R_w * (math.cos(roll) - 1.0)
            lever = 0.5 * track * math.sin(roll)
            loads += [(common - lever) * p.K_zt, (common + lever) * p.K_zt]
        return loads

    def _report(self) -> VehicleState:
        x = self._x
        dx = self._f(x, self._accel)
        ay = dx[VY] + x[YAW_RATE] * x[VX]
        extra = {"roll_rad": -x[ROLL]}
        extra.update(zip(ISO_LOAD_KEYS, self._tire_loads(), strict=True))
        return VehicleState(time=self._time, x=x[0], y=x[1], yaw=x[YAW], vx=x[VX], vy=x[VY],
                            yaw_rate=x[YAW_RATE], ay=ay, steer=x[STEER], extra=extra)


def make_commonroad_mb(context: PlantContext) -> CommonRoadPlant:
    """Factory: CommonRoad's MB model with ``context``'s vehicle and perturbation."""
    options = validate(CommonRoadOptions, context.options, context.source,
                       "plants.commonroad_mb")
    return CommonRoadPlant(commonroad_values(str(context.vehicle_file), context.perturbation),
                           options)
