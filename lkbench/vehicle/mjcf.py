"""The multi-body vehicle: vehicle file -> compiled MuJoCo model, and the lumped
rigid-body parameters derived from it.

``build_model`` makes the vehicle's ``MjSpec`` -- the scene with the car of its subsystem
files written into it (``assembly.add_vehicle``), or the vehicle file's complete MJCF --
adds a brake on every wheel, the bump and rebound stops of the
``[suspension]`` table, the tire element (``tire.py``, parameters from the ``.tir`` file
at the static loads, ``tire_params``, with the rolling resistance of ``[resistance]``), the
drag at the centre of pressure (``resistance.py``) and optionally a point mass on the
chassis (the mass perturbation), and compiles. ``lumped_inertia`` sums the bodies of a
compiled model in the design position: this is the single source of m, I_z, a, b and the
CG height used by the single-track model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from lkbench.errors import LkbenchError
from lkbench.vehicle import assembly, resistance, tire
from lkbench.vehicle.vehicle_file import VehicleFile

WHEELS = ("wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr")
"""Wheel bodies, in the order of every per-wheel array."""
REQUIRED_NAMES = {
    mujoco.mjtObj.mjOBJ_BODY: ("chassis", "rear_axle", "knuckle_fl", "knuckle_fr", *WHEELS),
    mujoco.mjtObj.mjOBJ_JOINT: ("chassis", "rear_axle", *(f"{w}_spin" for w in WHEELS)),
    mujoco.mjtObj.mjOBJ_EQUALITY: ("rack_drive",),
    mujoco.mjtObj.mjOBJ_ACTUATOR: ("drive_rl", "drive_rr"),
}
"""Elements lkbench reads by name (the plants, the lumped parameters, the footprint)."""
FREE_JOINTS = ("chassis", "rear_axle")
"""Joints that must be free joints (the plant places the car through them)."""
ADDED_MASS_BODY = "added_mass"
POINT_MASS_INERTIA = 1e-9
"""Principal inertia [kg m^2] given to the added point mass (MuJoCo needs > 0)."""
STOP_ANCHOR_HEIGHT_M = 1.0
"""Each stop is a spatial tendon from a chassis site this high [m] above the design wheel
centre to the wheel centre: its length is this minus the wheel travel along the chassis
z axis, to (dx^2 + dy^2) / (2 * 1 m) for an in-plane wheel displacement (dx, dy) from the
design position (0.2 mm at 20 mm)."""


@dataclass(frozen=True)
class LumpedInertia:
    """Rigid-body summary of the whole vehicle in the design position (chassis frame).

    ``cg`` (x, y, z) [m] of the total CG; ``yaw_inertia`` [kg m^2] about the vertical
    through it; axle x positions and tracks [m] from the wheel centres;
    ``wheel_centre_height`` [m] mean design height of the wheel centres.
    """

    mass: float
    yaw_inertia: float
    cg: tuple[float, float, float]
    front_axle_x: float
    rear_axle_x: float
    track_front: float
    track_rear: float
    wheel_centre_height: float

    @property
    def a(self) -> float:
        """CG to front axle [m]."""
        return self.front_axle_x - self.cg[0]

    @property
    def b(self) -> float:
        """CG to rear axle [m]."""
        return self.cg[0] - self.rear_axle_x


def static_wheel_loads(lumped: LumpedInertia, gravity: float) -> tuple[float, float]:
    """Static load [N] of one front and one rear tire of the rigid car on level ground:
    m g b / (2 l) and m g a / (2 l) (``gravity`` [m/s^2])."""
    weight = lumped.mass * gravity / (2.0 * (lumped.a + lumped.b))
    return weight * lumped.b, weight * lumped.a


def tire_params(
    vehicle: VehicleFile, loads: tuple[float, float], cornering_stiffness_scale: float = 1.0
) -> list[tire.TireParams]:
    """Tire parameters per wheel (order of ``WHEELS``) from the vehicle's ``.tir``.

    Each axle's tire is the file's with LKY times the axle factor (``lky_front``,
    ``lky_rear``) and ``cornering_stiffness_scale``, LMUX and LMUY times
    ``friction_scale``. The simple laws, which know no load dependence, get the
    cornering stiffness C_alpha and relaxation length at the axle's static load ``loads``
    (front, rear) [N per tire] (the single-track model's C_f, C_r) and the other values
    (C_kappa, mu, E) at the file's nominal load FNOMIN LFZO.
    """
    t = vehicle.spec.tire

    def one(lky: float, fz: float) -> tire.TireParams:
        tir = vehicle.tir.scaled(lky * cornering_stiffness_scale, t.friction_scale)
        nominal = tir.nominal_load
        return tire.TireParams(
            cornering_stiffness=tir.cornering_stiffness(fz),
            longitudinal_stiffness=tir.longitudinal_stiffness(nominal),
            friction=tir.lateral_friction(nominal),
            unloaded_radius=tir.unloaded_radius,
            radial_stiffness=tir.vertical_stiffness,
            radial_damping=tir.vertical_damping,
            relaxation_length=tir.relaxation_length(fz) if t.relaxation else 0.0,
            shape_factor=tir.lateral_shape,
            curvature_factor=tir.lateral_curvature(nominal),
            rolling_resistance=vehicle.spec.resistance.rolling_resistance_coefficient,
            pac2002=tir.vector(),
        )

    front = one(t.lky_front, loads[0])
    rear = one(t.lky_rear, loads[1])
    return [front, front, rear, rear]


def _mjcf_error(path: Path, exc: Exception) -> LkbenchError:
    """MuJoCo's multi-line parse/compile message as one line naming the file."""
    message = "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return LkbenchError(f"{path}: {message}")


def vehicle_spec(vehicle: VehicleFile) -> mujoco.MjSpec:
    """The vehicle as the MJCF describes it, before lkbench's additions: the scene with the
    car of the subsystem files in it, or the vehicle file's complete MJCF."""
    path = vehicle.scene_path or vehicle.mjcf_path
    assert path is not None
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise _mjcf_error(path, exc) from None
    if vehicle.subsystems is not None:
        assembly.add_vehicle(spec, vehicle.subsystems, vehicle.tir)
    return spec


def _base_spec(vehicle: VehicleFile) -> mujoco.MjSpec:
    spec = vehicle_spec(vehicle)
    design = _compile(spec, vehicle)
    _check_names(design, vehicle)
    _add_brakes(spec)
    _add_stops(spec, vehicle, _wheel_centres(design))
    centre = vehicle.spec.resistance.centre_of_pressure_m
    resistance.add_drag(spec, "chassis", lumped_inertia(design).cg if centre is None else centre)
    tire.add_tires(spec, len(WHEELS))
    return spec


def _compile(spec: mujoco.MjSpec, vehicle: VehicleFile) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise _mjcf_error(vehicle.model_path, exc) from None


def _add_brakes(spec: mujoco.MjSpec) -> None:
    """A brake ``brake_<corner>`` on every wheel spin: torque -ctrl * spin rate [N m] (ctrl
    in N m s/rad), so that a brake only opposes the spin and fades as the wheel locks;
    the plant sets ctrl = brake torque / spin rate at every control step."""
    for wheel in WHEELS:
        spec.add_actuator(name=f"brake_{wheel.removeprefix('wheel_')}", target=f"{wheel}_spin",
                          trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_AFFINE,
                          gainprm=[0.0, 0.0, -1.0] + [0.0] * 7)


def _wheel_centres(model: mujoco.MjModel) -> np.ndarray:
    """Wheel-centre positions [m] (``WHEELS`` order) in the design position, where the
    chassis frame is the world frame."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return np.array([data.xpos[model.body(w).id] for w in WHEELS])


def _add_stops(spec: mujoco.MjSpec, vehicle: VehicleFile, centres: np.ndarray) -> None:
    """A bump and rebound stop per wheel: a tendon spring with a deadband between the
    lengths at ``bump_travel_m`` up and ``rebound_travel_m`` down (see
    ``STOP_ANCHOR_HEIGHT_M``), ``stop_stiffness_n_m`` outside it."""
    suspension = vehicle.spec.suspension
    height = STOP_ANCHOR_HEIGHT_M
    for wheel, centre in zip(WHEELS, centres, strict=True):
        corner = wheel.removeprefix("wheel_")
        spec.body("chassis").add_site(name=f"stop_anchor_{corner}",
                                      pos=centre + np.array([0.0, 0.0, height]))
        spec.body(wheel).add_site(name=f"stop_wheel_{corner}")
        stop = spec.add_tendon(
            name=f"stop_{corner}", stiffness=[suspension.stop_stiffness_n_m, 0.0, 0.0],
            springlength=[height - suspension.bump_travel_m,
                          height + suspension.rebound_travel_m],
            width=0.006, rgba=[0.9, 0.6, 0.1, 0.3],
        )
        stop.wrap_site(f"stop_anchor_{corner}")
        stop.wrap_site(f"stop_wheel_{corner}")


def _check_names(model: mujoco.MjModel, vehicle: VehicleFile) -> None:
    """Every element of ``REQUIRED_NAMES`` is there and the free joints are free."""
    for kind, names in REQUIRED_NAMES.items():
        missing = [n for n in names if mujoco.mj_name2id(model, kind, n) < 0]
        if missing:
            what = str(kind).split("_")[-1].lower()
            raise LkbenchError(f"{vehicle.model_path}: no {what} named {', '.join(missing)} "
                               "(lkbench needs the elements of the sedan's layout, "
                               "docs/model.md)")
    for name in FREE_JOINTS:
        if model.jnt_type[model.joint(name).id] != mujoco.mjtJoint.mjJNT_FREE:
            raise LkbenchError(f"{vehicle.model_path}: joint {name} is not a free joint")


def lumped_inertia(model: mujoco.MjModel) -> LumpedInertia:
    """Total mass, CG and yaw inertia of ``model`` in its design position (qpos0)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mass = model.body_mass[1:]
    pos = data.xipos[1:]
    total = float(mass.sum())
    cg = mass @ pos / total
    # I_zz of each body in world axes: e_z^T R diag(I) R^T e_z
    rot_z = data.ximat[1:].reshape(-1, 3, 3)[:, 2, :]
    own = np.einsum("bi,bi->b", rot_z**2, model.body_inertia[1:])
    offset = ((pos[:, :2] - cg[:2]) ** 2).sum(axis=1)
    yaw_inertia = float((own + mass * offset).sum())
    centres = np.array([data.xpos[model.body(w).id] for w in WHEELS])
    return LumpedInertia(
        mass=total,
        yaw_inertia=yaw_inertia,
        cg=(float(cg[0]), float(cg[1]), float(cg[2])),
        front_axle_x=float(centres[:2, 0].mean()),
        rear_axle_x=float(centres[2:, 0].mean()),
        track_front=float(centres[0, 1] - centres[1, 1]),
        track_rear=float(centres[2, 1] - centres[3, 1]),
        wheel_centre_height=float(centres[:, 2].mean()),
    )


def build_model(
    vehicle: VehicleFile,
    *,
    added_mass: float = 0.0,
    added_mass_position: tuple[float, float, float] = (0.0, 0.0, 0.0),
    cornering_stiffness_scale: float = 1.0,
    timestep: float | None = None,
    law: tire.TireLaw = tire.TireLaw.PAC2002,
    min_speed: float = 5.0,
) -> mujoco.MjModel:
    """Compile the vehicle, optionally perturbed.

    ``added_mass`` [kg] is a point mass fixed to the chassis at ``added_mass_position``
    (x, y, z) [m] from the *nominal* CG, vehicle axes; ``cornering_stiffness_scale``
    multiplies every tire's cornering stiffness (LKY); ``timestep`` [s] overrides the
    MJCF's; ``law`` and ``min_speed`` [m/s] configure the tires (see ``tire.configure``).
    The simple laws' tire parameters are taken at the static loads of the unperturbed car
    (:func:`tire_params`), as the single-track model's.
    """
    spec = _base_spec(vehicle)
    if timestep is not None:
        spec.option.timestep = timestep
    nominal = _compile(spec, vehicle)
    gravity = float(np.linalg.norm(nominal.opt.gravity))
    nominal_lumped = lumped_inertia(nominal)
    tires = tire_params(vehicle, static_wheel_loads(nominal_lumped, gravity),
                        cornering_stiffness_scale)
    if added_mass > 0.0:
        nominal_cg = np.array(nominal_lumped.cg)
        spec.body("chassis").add_body(
            name=ADDED_MASS_BODY,
            pos=nominal_cg + np.asarray(added_mass_position, dtype=float),
            mass=added_mass,
            ipos=[0.0, 0.0, 0.0],
            inertia=[POINT_MASS_INERTIA] * 3,
            explicitinertial=True,
        )
    model = _compile(spec, vehicle) if added_mass > 0.0 else nominal
    tire.configure(model, WHEELS, tires, law, min_speed)
    resistance.configure(model, vehicle.spec.resistance.drag_constant)
    return model
