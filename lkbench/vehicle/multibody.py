"""The multi-body plant: the MuJoCo full-vehicle model behind the ``Plant`` protocol.

Per ``step(delta, dt)`` (control rate): the road-wheel angle command is mapped to rack
travel through the rack -> mean road-wheel angle table measured at build time, the
speed controller sets the rear drive torques or the four brakes, and ``mj_step`` runs
dt/timestep physics steps natively (the tires, their rolling resistance and the
aerodynamic drag run inside MuJoCo, see ``tire.py`` and ``resistance.py``). No Python
runs per physics step.

Reported CG: the chassis-fixed point at the vehicle's total CG in the design position.
Frames: ISO 8855; the "vehicle axes" of ``VehicleState`` are the horizontal axes turned
by the chassis yaw (x forward, y left).
"""

from __future__ import annotations

import bisect
import copy
import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field

from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.interfaces import Pose, VehicleState
from lkbench.validation import StrictModel, validate
from lkbench.vehicle import tire, validity
from lkbench.vehicle.chassis_state import OUTPUTS, ChassisStateReader
from lkbench.vehicle.context import PlantContext
from lkbench.vehicle.kinematics import LateralAcceleration
from lkbench.vehicle.mjcf import WHEELS, build_model, lumped_inertia
from lkbench.vehicle.params import Perturbation
from lkbench.vehicle.vehicle_file import VehicleFile

LOAD_KEYS = tuple(f"fz_{wheel[-2:]}_n" for wheel in WHEELS)
TRAVEL_KEYS = tuple(f"travel_{wheel[-2:]}_m" for wheel in WHEELS)
_loads_of = operator.itemgetter(*LOAD_KEYS)
_travel_of = operator.itemgetter(*TRAVEL_KEYS)
SIGNAL_KEYS = OUTPUTS[6:-1]
"""The extras of a state read (``chassis_state.OUTPUTS``): road-wheel angles, loop gap,
wheel travels."""
EQUALITY_ROWS = {
    mujoco.mjtEq.mjEQ_CONNECT: 3,
    mujoco.mjtEq.mjEQ_WELD: 6,
    mujoco.mjtEq.mjEQ_JOINT: 1,
    mujoco.mjtEq.mjEQ_TENDON: 1,
}
"""Constraint rows of each equality type (equality rows come first in mjData.efc_*)."""
DRIVEN = ("drive_rl", "drive_rr")
BRAKES = tuple(f"brake_{wheel[-2:]}" for wheel in WHEELS)
MIN_BRAKE_SPIN_RAD_S = 1.0
"""The brake actuators give ctrl * spin rate: ctrl is the brake torque over the spin rate
at the control instant, not below this [rad/s] (0.3 m/s: the plant runs at >= 5 m/s)."""
SETTLE_BLOCK_S = 0.002
"""Settling checks the kinetic energy every block [s] (kinetic damping)."""
TIRE_LAWS = {
    "pac2002": tire.TireLaw.PAC2002,
    "magic_formula": tire.TireLaw.MAGIC,
    "fiala": tire.TireLaw.FIALA,
    "linear": tire.TireLaw.LINEAR,
}
SOLVERS = {
    "pgs": mujoco.mjtSolver.mjSOL_PGS,
    "newton": mujoco.mjtSolver.mjSOL_NEWTON,
    "cg": mujoco.mjtSolver.mjSOL_CG,
}
INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
JACOBIANS = {
    "auto": mujoco.mjtJacobian.mjJAC_AUTO,
    "dense": mujoco.mjtJacobian.mjJAC_DENSE,
    "sparse": mujoco.mjtJacobian.mjJAC_SPARSE,
}
TABLE_RELAX_S = 0.3
"""Settling time [s] of each point of the steering table (from the settled car)."""
MIN_TIMESTEP_S = 1e-4
"""Smallest physics step [s]: the results converge to 0.003 % at half the default 1 ms
(docs/model.md); below 0.1 ms a run costs over ten times the default for nothing."""
RELAXATION_TIMESTEP_S = 0.0005
"""Largest physics step [s] with tire relaxation: at 1 ms the relaxed tire no longer damps
the 90 Hz wheel-camber mode, which grows (measured for sigma 0.2-1 m at 10-40 m/s; 0.5 ms
is stable over sigma 0.05-2 m and 10-60 m/s, docs/model.md)."""
MAX_PI_GAIN = 0.5
"""The speed PI runs once per control period dt: its bandwidth times dt must stay below
this (a discrete PI of gain 2 omega dt on m dv/dt = F is stable for omega dt < 1)."""


class MultibodyOptions(StrictModel):
    """``[plants.multibody]`` options of a scenario."""

    timestep_s: float = Field(default=0.001, ge=MIN_TIMESTEP_S)
    """Physics step [s]; at most half the stiffest constraint time constant (``solref``) of
    the MJCF, and ``RELAXATION_TIMESTEP_S`` with tire relaxation (checked when built)."""
    tire_law: Literal["pac2002", "magic_formula", "fiala", "linear"] = "pac2002"
    """``pac2002`` (default): the vehicle's ``.tir`` Magic Formula (load-dependent, combined
    slip, aligning moment on the steering); the others are simple laws with the ``.tir``'s
    values at the static loads, the single-track model's tires (docs/model.md)."""
    speed_bandwidth_rad_s: float = Field(default=2.0, gt=0.0, le=20.0)
    """Closed-loop bandwidth of the speed controller (critically damped PI) [rad/s]; a car's
    speed loop needs no more than 20 rad/s (and the PI at most 0.5/dt, checked per step)."""
    min_speed_m_s: float = Field(default=5.0, gt=0.0)
    """Below this speed the tire slips are not defined well: reset refuses it."""
    settle_time_s: float = Field(default=2.0, gt=0.0, le=10.0)
    """Time [s] the car settles at rest when built; 2 s settles the sedan to 0.001 % of its
    weight (10 s is ample for any car, and the settled loads are checked)."""
    max_sideslip_deg: float = Field(default=15.0, gt=0.0, le=90.0)
    """A run whose sideslip angle of the CG exceeds this [deg] is stopped: the car spins."""
    solver: Literal["pgs", "newton", "cg"] = "pgs"
    """MuJoCo constraint solver. The constraints are equalities only; all three give the
    same J-turn to 1e-6 relative, PGS (dual, 21 rows) is the cheapest at 71 DOF."""
    integrator: Literal["implicitfast", "implicit", "euler", "rk4"] = "implicitfast"
    """MuJoCo integrator. The first three are first order in the timestep, ``rk4`` fourth
    order at about four times the cost (docs/model.md, numerical error)."""
    jacobian: Literal["auto", "dense", "sparse"] = "dense"
    """Constraint Jacobian storage: the same answers to round-off; dense is 10 % faster for
    this 71-DOF car with 21 equality rows than the sparse one MuJoCo picks (auto)."""
    solver_iterations: int = Field(default=100, ge=1, le=1000)
    """Largest number of constraint-solver iterations per physics step."""
    max_rack_travel_m: float = Field(default=0.04, gt=0.0)
    """Rack end stop [m] either way: a command beyond the angle it gives is held there."""
    coast_from_s: float | None = Field(default=None, ge=0.0)
    """From this time [s] on neither the drive nor the brakes act (the car coasts, as with
    the throttle released, slowed by its road load); None: the speed is held throughout."""


@dataclass(frozen=True)
class _Build:
    """Expensive, reusable results of building one (perturbed) vehicle."""

    model: mujoco.MjModel
    """Shared template: every plant works on its own copy."""
    settled_qpos: np.ndarray
    cg_local: np.ndarray
    """CG in the chassis frame [m]."""
    rack_travel: np.ndarray
    """Rack positions [m] of the steering table, with ``mean_angle`` increasing."""
    mean_angle: np.ndarray
    """Mean road-wheel angle [rad] at ``rack_travel``."""
    design_heights: tuple[float, ...]
    """Wheel-centre heights above the chassis origin in the design position [m]."""


def _interp(x: float, xp: Sequence[float], fp: Sequence[float]) -> float:
    """``numpy.interp`` of one float on lists (the same value to the last bit, a third of
    the time): ``fp`` at ``x`` by linear interpolation in increasing ``xp``, held beyond."""
    if x != x:  # NaN
        return x
    if x <= xp[0]:
        return fp[0]
    if x >= xp[-1]:
        return fp[-1]
    j = bisect.bisect_right(xp, x) - 1
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


def _equality_rows(model: mujoco.MjModel) -> list[tuple[int, int]]:
    """(first row, rows) in mjData.efc_* of every equality, in equality order."""
    rows, start = [], 0
    for eq in range(model.neq):
        size = EQUALITY_ROWS[mujoco.mjtEq(model.eq_type[eq])]
        rows.append((start, size))
        start += size
    return rows


def _state_reader(model: mujoco.MjModel, data: mujoco.MjData, cg_local: Sequence[float],
                  design_heights: Sequence[float]) -> ChassisStateReader:
    """The state read of ``data``: the loops are every equality but the rack drive."""
    rack = model.equality("rack_drive").id
    rows = _equality_rows(model)
    chassis = model.joint("chassis").id
    return ChassisStateReader(
        data, [model.body("chassis").id, *_knuckles(model), *_wheel_ids(model)],
        (int(model.jnt_qposadr[chassis]), int(model.jnt_dofadr[chassis])), rows[rack][0],
        [row for eq, row in enumerate(rows) if eq != rack], cg_local, design_heights)


def _signals(reader: ChassisStateReader) -> dict[str, float]:
    """``OUTPUTS`` of a read of ``reader`` now, by name."""
    reader.read()
    return dict(zip(OUTPUTS, reader.values.tolist(), strict=True))


def _knuckles(model: mujoco.MjModel) -> tuple[int, int]:
    return (model.body("knuckle_fl").id, model.body("knuckle_fr").id)


def _relax(model: mujoco.MjModel, data: mujoco.MjData, duration: float) -> None:
    """Let the car at rest settle for ``duration`` [s] by kinetic damping.

    The motion is free, but whenever the kinetic energy has passed a peak all
    velocities are set to zero: the car ends near the minimum of its potential energy,
    the static equilibrium, much faster than with any physical damping.
    """
    block = max(1, round(SETTLE_BLOCK_S / model.opt.timestep))
    previous = 0.0
    for _ in range(max(1, round(duration / SETTLE_BLOCK_S))):
        mujoco.mj_step(model, data, nstep=block)
        mujoco.mj_energyVel(model, data)
        kinetic = float(data.energy[1])
        if kinetic < previous:
            data.qvel[:] = 0.0
            kinetic = 0.0
        previous = kinetic
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def _compile(
    vehicle: VehicleFile, perturbation: Perturbation, options: MultibodyOptions
) -> mujoco.MjModel:
    model = build_model(
        vehicle,
        added_mass=perturbation.added_mass,
        added_mass_position=perturbation.added_mass_position,
        cornering_stiffness_scale=perturbation.cornering_stiffness_scale,
        timestep=options.timestep_s,
        law=tire.TireLaw.VERTICAL,
        min_speed=options.min_speed_m_s,
    )
    model.opt.solver = SOLVERS[options.solver]
    model.opt.integrator = INTEGRATORS[options.integrator]
    model.opt.jacobian = JACOBIANS[options.jacobian]
    model.opt.iterations = options.solver_iterations
    return model


def _build_options(options: MultibodyOptions) -> MultibodyOptions:
    """``options`` with the keys that do not change the build (tire law, speed control)
    at their defaults: plants that differ only there share one cached build."""
    return options.model_copy(update={
        key: MultibodyOptions.model_fields[key].default
        for key in ("tire_law", "speed_bandwidth_rad_s", "coast_from_s", "max_sideslip_deg")
    })


def limits(vehicle: VehicleFile, options: MultibodyOptions) -> validity.Limits:
    """The stops and limits the plant checks its states against."""
    suspension = vehicle.spec.suspension
    return validity.Limits(suspension.bump_travel_m, suspension.rebound_travel_m,
                           suspension.stop_crush_m, math.radians(options.max_sideslip_deg))


def _wheel_ids(model: mujoco.MjModel) -> list[int]:
    return [model.body(w).id for w in WHEELS]


@lru_cache(maxsize=8)
def _build(vehicle_path: str, perturbation: Perturbation, options: MultibodyOptions) -> _Build:
    vehicle = VehicleFile(Path(vehicle_path))
    model = _compile(vehicle, perturbation, options)
    tire.install()
    data = mujoco.MjData(model)
    rack_eq = model.equality("rack_drive").id
    mujoco.mj_kinematics(model, data)
    design = wheel_heights_of(data, model)
    lumped = lumped_inertia(model)  # design position: chassis frame = world
    reader = _state_reader(model, data, lumped.cg, design)
    _relax(model, data, options.settle_time_s)
    if data.warning.number.any() or not np.isfinite(data.qpos).all():
        raise LkbenchError(
            f"multibody plant: unstable while settling at timestep {options.timestep_s} s"
        )
    weight = lumped.mass * float(np.linalg.norm(model.opt.gravity))
    signals = _signals(reader)
    validity.check_settled(
        tire.TireOutputs(model, data).fz, weight, signals["loop_closure_max_m"],
        [signals[key] for key in TRAVEL_KEYS], WHEELS, limits(vehicle, options))
    settled = data.qpos.copy()

    travel = np.linspace(-options.max_rack_travel_m, options.max_rack_travel_m, 17)
    angles = []
    for x in travel:
        data.qpos[:] = settled
        model.eq_data[rack_eq, 0] = x
        _relax(model, data, TABLE_RELAX_S)
        signals = _signals(reader)
        angles.append(np.mean([signals["steer_fl_rad"], signals["steer_fr_rad"]]))
    model.eq_data[rack_eq, 0] = 0.0
    mean_angle = np.array(angles)
    if not np.all(np.diff(mean_angle) < 0):
        raise LkbenchError("steering table: road-wheel angle is not monotonic in rack travel")
    return _Build(model, settled, np.array(lumped.cg), travel[::-1].copy(),
                  mean_angle[::-1].copy(), tuple(design))


def wheel_heights_of(data: mujoco.MjData, model: mujoco.MjModel) -> list[float]:
    """Wheel-centre heights above the chassis origin along its z axis [m], ``WHEELS`` order."""
    return validity.wheel_heights(data, model.body("chassis").id, _wheel_ids(model))


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class MultibodyPlant:
    """Full-vehicle MuJoCo plant (Plant protocol). See the module docstring."""

    def __init__(
        self, vehicle_file: VehicleFile, perturbation: Perturbation, options: MultibodyOptions
    ) -> None:
        build = _build(str(vehicle_file.path), perturbation, _build_options(options))
        tire.install()
        self.options = options
        self.limits = limits(vehicle_file, options)
        powertrain, brake = vehicle_file.spec.powertrain, vehicle_file.spec.brake
        self._max_torque = powertrain.max_drive_torque_n_m
        self._max_power = powertrain.max_drive_power_w
        self._max_brake = brake.max_brake_torque_n_m
        front, rear = 0.5 * brake.front_share, 0.5 * (1.0 - brake.front_share)
        self._brake_split = np.array([front, front, rear, rear])
        self._resistance = vehicle_file.spec.resistance
        self.model = copy.deepcopy(build.model)
        self.data = mujoco.MjData(self.model)
        self._build = build
        self._law = TIRE_LAWS[options.tire_law]
        self.tires = tire.TireOutputs(self.model, self.data)
        self._tire_loads = self.tires.fz  # a view into mjData.userdata
        m = self.model
        self._timestep = m.opt.timestep
        self._chassis = m.body("chassis").id
        self._reader = _state_reader(m, self.data, build.cg_local.tolist(), build.design_heights)
        self._rack_eq = m.equality("rack_drive").id
        self._rack_data = m.eq_data[self._rack_eq]  # a view: [0] is the rack's target [m]
        self._ctrl = self.data.ctrl  # a view
        self._mean_angle = build.mean_angle.tolist()
        self._rack_travel = build.rack_travel.tolist()
        self._rack_per_angle = np.gradient(build.rack_travel, build.mean_angle).tolist()
        self._steering_ratio = vehicle_file.spec.steering.ratio
        self._free_adr = [m.jnt_qposadr[m.joint(j).id] for j in ("chassis", "rear_axle")]
        self._free_dof = [m.jnt_dofadr[m.joint(j).id] for j in ("chassis", "rear_axle")]
        self._spin_dof = [m.jnt_dofadr[m.joint(f"{w}_spin").id] for w in WHEELS]
        self._drive = [m.actuator(a).id for a in DRIVEN]
        self._brakes = [m.actuator(a).id for a in BRAKES]
        lumped = lumped_inertia(m)
        self._radius_r = lumped.wheel_centre_height
        total_mass = lumped.mass
        self._weight = total_mass * float(np.linalg.norm(m.opt.gravity))
        self._bearing_damping = float(m.dof_damping[self._spin_dof].sum())
        bandwidth = options.speed_bandwidth_rad_s
        # F = (kp + ki/s) e on m dv/dt = F: critically damped at the bandwidth
        self._kp = 2.0 * total_mass * bandwidth
        self._ki = total_mass * bandwidth**2
        self._speed_ref = 0.0
        self._speed_integral = 0.0
        self._drive_torque = 0.0
        self._brake_torque = 0.0
        self._at_lock = False
        self._state: VehicleState | None = None
        self._ay = LateralAcceleration()

    # ------------------------------------------------------------------ protocol
    def reset(self, pose: Pose, speed: float) -> VehicleState:
        """Place the settled vehicle at ``pose`` (CG), rolling straight at ``speed`` [m/s]."""
        if speed < self.options.min_speed_m_s:
            raise LkbenchError(
                f"multibody plant: speed {speed} m/s is below min_speed_m_s "
                f"{self.options.min_speed_m_s}"
            )
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self._build.settled_qpos
        mujoco.mj_kinematics(m, d)
        rot = d.xmat[self._chassis].reshape(3, 3)
        cg = d.xpos[self._chassis] + rot @ self._build.cg_local
        turn = np.array(
            [[math.cos(pose.yaw), -math.sin(pose.yaw), 0.0],
             [math.sin(pose.yaw), math.cos(pose.yaw), 0.0],
             [0.0, 0.0, 1.0]]
        )  # fmt: skip
        target = np.array([pose.x, pose.y, cg[2]])
        heading = speed * np.array([math.cos(pose.yaw), math.sin(pose.yaw), 0.0])
        for adr, dof in zip(self._free_adr, self._free_dof, strict=True):
            d.qpos[adr : adr + 3] = turn @ (d.qpos[adr : adr + 3] - cg) + target
            quat = np.empty(4)
            mujoco.mju_mulQuat(quat, _yaw_quat(pose.yaw), d.qpos[adr + 3 : adr + 7])
            d.qpos[adr + 3 : adr + 7] = quat
            d.qvel[dof : dof + 3] = heading
        tire.set_law(m, tire.TireLaw.VERTICAL)
        mujoco.mj_forward(m, d)
        d.qvel[self._spin_dof] = speed / self.tires.loaded_radius
        self.tires.reset()
        tire.set_law(m, self._law)
        self._rack_data[0] = 0.0
        self._at_lock = False
        d.ctrl[:] = 0.0
        self._speed_ref = speed
        # the car rolls at a steady speed: the PI starts holding the road load
        self._speed_integral = self._road_load(speed) / self._ki
        self._drive_torque = self._brake_torque = 0.0
        mujoco.mj_forward(m, d)
        self._state = self._read_state(None, 0.0, d.time)
        return self._state

    def step(self, delta: float, dt: float) -> VehicleState:
        """Hold road-wheel angle ``delta`` [rad] for ``dt`` [s]; return the new state."""
        if self._state is None:
            raise LkbenchError("multibody plant: step() before reset()")
        m, d = self.model, self.data
        nstep = round(dt / self._timestep)
        if nstep < 1 or abs(nstep * self._timestep - dt) > 1e-9 * max(dt, 1.0):
            raise LkbenchError(
                f"multibody plant: dt {dt} s is not a multiple of the timestep {self._timestep} s"
            )
        lock = min(max(delta, self._mean_angle[0]), self._mean_angle[-1])
        self._at_lock = lock != delta
        self._rack_data[0] = _interp(lock, self._mean_angle, self._rack_travel)
        coast_from = self.options.coast_from_s
        torque = 0.0
        if coast_from is None or d.time < coast_from - 1e-9:
            torque = self._speed_control(dt)
        braked = self._brake_torque  # the brakes' ctrl holds it (0: all zero)
        self._drive_torque, self._brake_torque = max(torque, 0.0), max(-torque, 0.0)
        self._ctrl[self._drive[0]] = self._ctrl[self._drive[1]] = 0.5 * self._drive_torque
        if self._brake_torque or braked:
            spin = np.maximum(np.abs(d.qvel[self._spin_dof]), MIN_BRAKE_SPIN_RAD_S)
            self._ctrl[self._brakes] = self._brake_torque * self._brake_split / spin
        start = d.time
        mujoco.mj_step(m, d, nstep=nstep)
        # mj_step leaves the body poses (xpos, xmat) at the start of its last step, one
        # step behind qpos and qvel: the state is read from poses of the same instant
        mujoco.mj_kinematics(m, d)
        self._state = self._read_state(self._state, dt, start)
        self.validate(self._state)
        return self._state

    def validate(self, state: VehicleState) -> None:
        """Raise RunFailed if ``state`` (one of this plant's) breaks a limit of
        ``lkbench.vehicle.validity``: loop closure, lift-off, suspension travel, spin."""
        extra = state.extra
        validity.check_state(_loads_of(extra), extra["loop_closure_max_m"], _travel_of(extra),
                             state.vy, state.vx, WHEELS, self.limits, state.time)

    def _road_load(self, speed: float) -> float:
        """Force [N] that holds the car at ``speed`` [m/s] straight ahead: rolling
        resistance f_r m g, drag k v^2 and the wheel bearings' damping (spin joints)."""
        resistance = self._resistance
        return (resistance.rolling_resistance_coefficient * self._weight
                + resistance.drag_constant * speed**2
                + self._bearing_damping * speed / self._radius_r**2)

    def _speed_control(self, dt: float) -> float:
        """Wheel torque [N m] of the speed PI for the next ``dt``: > 0 drives the rear
        wheels (both), < 0 brakes all four (``[brake]`` split).

        Limited by the vehicle file's drive torque and power and its brake torque; the
        integral does not wind up while the torque is held at a limit.
        """
        assert self._state is not None
        if self.options.speed_bandwidth_rad_s * dt > MAX_PI_GAIN:
            raise LkbenchError(
                f"multibody plant: speed_bandwidth_rad_s {self.options.speed_bandwidth_rad_s} "
                f"at a control period of {dt} s: the speed PI needs bandwidth * period "
                f"<= {MAX_PI_GAIN}")
        vx = self._state.vx
        error = self._speed_ref - vx
        integral = self._speed_integral + error * dt
        torque = (self._kp * error + self._ki * integral) * self._radius_r
        highest = min(self._max_torque, self._max_power * self._radius_r / max(vx, 1e-3))
        held = min(max(torque, -self._max_brake), highest)
        if held == torque:
            self._speed_integral = integral
        return held

    @property
    def speed_reference(self) -> float:
        """Speed [m/s] the speed controller holds: the reset speed, or what is set here
        between steps (lower: the controller brakes)."""
        return self._speed_ref

    @speed_reference.setter
    def speed_reference(self, speed: float) -> None:
        self._speed_ref = speed

    # ------------------------------------------------------------------ signals
    def _steering_wheel_torque(self, rack_force: float, mean_angle: float) -> float:
        """The steering-wheel torque [N m] at ``rack_force`` [N] and the mean road-wheel
        angle ``mean_angle`` [rad] (docs/model.md, "Steering load").

        ``rack_force`` is the force the steering drive applies to the rack along the
        chassis y axis (left > 0), the rack drive equality's constraint force; it holds
        the tie-rod forces of the aligning moments, rack damping and inertia. The torque is
        the one a driver applies at the wheel of an unassisted, frictionless steering gear
        with the overall ratio i_s, by virtual work F dx = T d(delta_H) with delta_H =
        i_s delta_mean: T = F (dx/d delta) / i_s, dx/d delta the local slope of the
        steering table. Positive counter-clockwise
        (towards a left turn, ISO 8855): a left steady turn needs T > 0.
        """
        slope = _interp(mean_angle, self._mean_angle, self._rack_per_angle)
        return rack_force * slope / self._steering_ratio

    @property
    def qpos(self) -> np.ndarray:
        """A copy of the generalized positions (MuJoCo ``qpos``: free joints as world
        position [m] and unit quaternion, other joints in m or rad): with the model, the
        pose of every body of the car."""
        return self.data.qpos.copy()

    def _check(self, start: float) -> None:
        """Raise RunFailed on any MuJoCo warning in the step from time ``start`` [s] (NaN,
        inf or huge values in qpos, qvel or qacc included: MuJoCo flags them, and resets
        the state and its clock, in its own checks). The simulation diverged: a result
        of the run, not bad input."""
        counts = self.data.warning.number
        if counts.any():
            kinds = [str(mujoco.mjtWarning(i)).split(".")[-1] for i in np.flatnonzero(counts)]
            raise RunFailed(f"multibody plant diverged: MuJoCo warning {', '.join(kinds)} "
                            f"in the step from t={start:.3f} s")

    def _read_state(self, before: VehicleState | None, dt: float, start: float
                    ) -> VehicleState:
        """The state now (``chassis_state``); ``before`` is the state one control period
        ``dt`` [s] ago (None at reset), from which a_y follows
        (``lkbench.vehicle.kinematics``); ``start`` [s] the start of the step, for
        :meth:`_check`.

        The extras: the tire loads, the road-wheel angles, the largest loop-closure gap
        (the residual of every loop equality: the gap of each ball joint and the length
        change of each tie rod; the rack drive is not a loop), the wheel travels, the
        drive and brake torques, whether the steering is at its lock, the rack force and
        the steering-wheel torque.
        """
        if self._reader.read():
            self._check(start)
        x, y, yaw, vx, vy, yaw_rate, *signals, rack_force = self._reader.values.tolist()
        steer = 0.5 * (signals[0] + signals[1])
        extra = dict(zip(LOAD_KEYS, self._tire_loads.tolist(), strict=True))
        extra.update(zip(SIGNAL_KEYS, signals, strict=True))
        extra["drive_torque_n_m"] = self._drive_torque
        extra["brake_torque_n_m"] = self._brake_torque
        extra["steer_at_lock"] = float(self._at_lock)
        extra["rack_force_n"] = rack_force
        extra["steering_wheel_torque_n_m"] = self._steering_wheel_torque(rack_force, steer)
        return VehicleState(time=self.data.time, x=x, y=y, yaw=yaw, vx=vx, vy=vy,
                            yaw_rate=yaw_rate, ay=self._ay.update(before, vx, vy, yaw, dt),
                            steer=steer, extra=extra)


@lru_cache(maxsize=8)
def _stiffest_constraint(vehicle_path: str) -> float:
    """Smallest time constant [s] of the vehicle's soft equality constraints (``solref``)."""
    model = build_model(VehicleFile(Path(vehicle_path)))
    timeconst = model.eq_solref[:, 0]
    return float(timeconst[timeconst > 0].min()) if (timeconst > 0).any() else math.inf


def _options(context: PlantContext) -> MultibodyOptions:
    """The validated options, with a timestep the model can be integrated at."""
    options = validate(MultibodyOptions, context.options, context.source, "plants.multibody")
    vehicle = VehicleFile(context.vehicle_file)
    key, step = "plants.multibody.timestep_s", options.timestep_s
    limit = _stiffest_constraint(str(vehicle.path)) / 2.0
    if step > limit:
        raise ConfigError(context.source, key, f"must be at most {limit:g} s, half the "
                          f"stiffest constraint time constant (solref) of "
                          f"{vehicle.model_path.name}: beyond it MuJoCo softens the "
                          f"constraints and the car does not hold together (got {step:g})")
    if vehicle.spec.tire.relaxation and step > RELAXATION_TIMESTEP_S:
        raise ConfigError(context.source, key, f"must be at most {RELAXATION_TIMESTEP_S:g} s "
                          f"with tire relaxation (tire.relaxation = true in "
                          f"{vehicle.path.name}): at larger steps a wheel vibration grows "
                          f"(got {step:g})")
    return options


def make_multibody(context: PlantContext) -> MultibodyPlant:
    """Factory: the multi-body plant of ``context.vehicle_file`` with the perturbation."""
    return MultibodyPlant(VehicleFile(context.vehicle_file), context.perturbation,
                          _options(context))


def replay_model(context: PlantContext) -> mujoco.MjModel:
    """The model a multi-body plant of ``context`` simulates, compiled but not settled:
    enough to replay its recorded ``qpos`` (``lkbench render``)."""
    return _compile(VehicleFile(context.vehicle_file), context.perturbation, _options(context))
