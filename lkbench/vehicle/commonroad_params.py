"""lkbench's vehicle as parameters of CommonRoad's multi-body model (``commonroad_mb``).

CommonRoad's 29-state model (``vehiclemodels.vehicle_dynamics_mb``) describes a car by a
sprung mass, two unsprung axle masses, a wheel rate and an auxiliary roll stiffness per
axle, roll-centre heights and one Magic Formula tire. ``commonroad_values`` derives these
from the compiled MJCF (masses, inertias, hardpoints, spring and stabilizer rates) and
the vehicle file (tire); docs/vehicle.md lists every value and what is left at
CommonRoad's ``parameters_vehicle2`` defaults. Nothing here imports CommonRoad.

Frames: design position of the MJCF, chassis frame = world (x forward, y left, z up,
origin on the road under the front axle).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from lkbench.errors import LkbenchError
from lkbench.vehicle.mjcf import build_model, lumped_inertia, tire_params
from lkbench.vehicle.params import GRAVITY, Perturbation, load_vehicle_params
from lkbench.vehicle.tire import TireParams
from lkbench.vehicle.vehicle_file import VehicleFile

UNSPRUNG = ("wheel_", "knuckle_", "rear_axle")
"""Bodies (name prefixes) that move with the wheels."""
HALF_UNSPRUNG = ("lower_arm_", "upper_arm_", "lower_link_", "upper_link_")
"""Links between body and wheel: half their mass counts as unsprung (the usual rule)."""
NO_OFFSETS = ("p_hx1", "p_vx1", "p_hy1", "p_hy3", "p_vy1", "p_vy3")
"""Pure-slip shifts (ply steer, conicity, camber thrust) set to zero: lkbench's tire has
none, and CommonRoad's camber thrust sign(gamma) p_vy1 F_z jumps by 7 % of the load as
the camber passes zero."""


@dataclass(frozen=True)
class AxleTire:
    """Magic Formula coefficients that differ between the axles (CommonRoad names)."""

    p_ky1: float
    """Cornering stiffness / vertical load [1/rad], negative in CommonRoad's slip sign."""
    p_kx1: float
    """Longitudinal slip stiffness / vertical load [-]."""


@dataclass(frozen=True)
class CommonRoadValues:
    """The mapped parameters: ``body`` by CommonRoad's field names (SI units), the
    tire coefficients shared by all wheels in ``tire`` and per axle in ``front``/``rear``."""

    body: dict[str, float]
    tire: dict[str, float]
    front: AxleTire
    rear: AxleTire


def _weights(model: mujoco.MjModel) -> np.ndarray:
    """Unsprung fraction of every body (0 for the world body)."""
    weights = np.zeros(model.nbody)
    for body in range(1, model.nbody):
        name = model.body(body).name
        if name.startswith(UNSPRUNG):
            weights[body] = 1.0
        elif name.startswith(HALF_UNSPRUNG):
            weights[body] = 0.5
    return weights


def _mass_properties(
    data: mujoco.MjData, model: mujoco.MjModel, weights: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], CG [m] and inertia tensor about the CG [kg m^2] (world axes) of the
    bodies counted with ``weights``."""
    mass = weights * model.body_mass
    total = float(mass.sum())
    cg = mass @ data.xipos / total
    inertia = np.zeros((3, 3))
    for body in np.flatnonzero(mass):
        rot = data.ximat[body].reshape(3, 3)
        d = data.xipos[body] - cg
        own = rot @ np.diag(model.body_inertia[body]) @ rot.T
        inertia += weights[body] * own + mass[body] * (d @ d * np.eye(3) - np.outer(d, d))
    return total, cg, inertia


def _point(data: mujoco.MjData, model: mujoco.MjModel, kind: str, name: str) -> np.ndarray:
    """World position of the site or body ``name`` in the design position."""
    try:
        if kind == "site":
            return data.site_xpos[model.site(name).id].copy()
        return data.xpos[model.body(name).id].copy()
    except KeyError:
        raise LkbenchError(f"commonroad_mb plant: the vehicle has no {kind} {name!r} (the "
                           "mapping reads the hardpoints of the sedan's layout)") from None


def _tendon(model: mujoco.MjModel, name: str, attribute: str) -> float:
    """Stiffness or damping (``attribute``) of the tendon ``name``."""
    try:
        tendon = model.tendon(name).id
    except KeyError:
        raise LkbenchError(f"commonroad_mb plant: the vehicle has no tendon {name!r}") from None
    return float(np.atleast_1d(getattr(model, f"tendon_{attribute}")[tendon])[0])


def _intersect(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Intersection of the 2-D lines p1 + s d1 and p2 + t d2."""
    s = np.linalg.solve(np.column_stack([d1, -d2]), p2 - p1)[0]
    return p1 + s * d1


@dataclass(frozen=True)
class Axle:
    """One axle's suspension as CommonRoad sees it."""

    wheel_rate: float
    """Spring rate at the wheel [N/m], per side."""
    wheel_damping: float
    """Shock absorber rate at the wheel [N s/m], per side."""
    extra_roll_stiffness: float
    """Roll stiffness [N m/rad] beyond the wheel rates' K T^2/2 (a stabilizer > 0)."""
    roll_centre_height: float
    """Height of the roll centre above the road [m]."""


def _strut_ratio(data: mujoco.MjData, model: mujoco.MjModel, strut: str, lever: float,
                 pivot: np.ndarray) -> float:
    """Strut travel per wheel travel of the spring or shock ``strut`` on the lower arm:
    its lower end's lateral lever from the ``pivot`` over the wheel's ``lever``, times the
    cosine of its inclination from the vertical (its ends are sites ``<strut>_low_fl`` and
    ``<strut>_top_fl``)."""
    low = _point(data, model, "site", f"{strut}_low_fl")
    axis = _point(data, model, "site", f"{strut}_top_fl") - low
    return float((low[1] - pivot[1]) / lever * abs(axis[2]) / np.linalg.norm(axis))


def _front_axle(data: mujoco.MjData, model: mujoco.MjModel, track: float) -> Axle:
    """Front double wishbone (left side).

    Wheel rates k r^2 with r the strut ratio (``_strut_ratio``; the wheel moves with the
    lower ball joint). The stabilizer's torque k_bar (q_l + q_r) on the lower-arm angles
    q = z / r_b (r_b the ball joint's lateral lever) gives k_bar (T / r_b)^2 per rad of
    body roll. Roll centre: the line from the contact patch through the front-view
    instant centre of the wishbones, at y = 0.
    """
    pivot = _point(data, model, "body", "lower_arm_fl")
    ball = _point(data, model, "site", "lbj_fl")
    lever = ball[1] - pivot[1]
    spring = _strut_ratio(data, model, "spring", lever, pivot)
    shock = _strut_ratio(data, model, "shock", lever, pivot)
    upper_pivot = _point(data, model, "body", "upper_arm_fl")
    upper_ball = _point(data, model, "site", "ubj_fl")
    centre = _intersect(pivot[1:], ball[1:] - pivot[1:], upper_pivot[1:],
                        upper_ball[1:] - upper_pivot[1:])
    patch_y = track / 2.0
    slope = centre[1] / (centre[0] - patch_y)
    return Axle(
        wheel_rate=_tendon(model, "spring_fl", "stiffness") * spring**2,
        wheel_damping=_tendon(model, "shock_fl", "damping") * shock**2,
        extra_roll_stiffness=_tendon(model, "stabilizer_front", "stiffness")
        * (track / lever) ** 2,
        roll_centre_height=float(-slope * patch_y),
    )


def _rear_axle(data: mujoco.MjData, model: mujoco.MjModel, track: float) -> Axle:
    """Rear rigid axle on four links (left side).

    The springs stand on the axle at +-y_s: bounce rate k cos^2 theta per side (theta the
    inclination from the vertical), roll stiffness 2 k y_s^2 cos^2 theta, of which the
    wheel rate at +-T/2 gives K T^2/2: the rest is negative. The shocks: bounce damping
    c cos^2 theta per side. Roll axis: through the plan-view apex of the triangulated
    upper links, parallel to the lower links in side view; its height at the axle.
    """
    axle = _point(data, model, "body", "rear_axle")

    def vertical(strut: str) -> tuple[float, float]:
        low = _point(data, model, "site", f"{strut}_low_rl")
        axis = _point(data, model, "site", f"{strut}_top_rl") - low
        return float((axis[2] / np.linalg.norm(axis)) ** 2), float(low[1] - axle[1])

    cos2_spring, spring_y = vertical("spring")
    cos2_shock, _ = vertical("shock")
    wheel_rate = _tendon(model, "spring_rl", "stiffness") * cos2_spring
    upper_in, upper_out = (_point(data, model, "site", n) for n in ("ulp_rl", "ule_ax_rl"))
    apex_x = _intersect(upper_in[:2], upper_out[:2] - upper_in[:2],
                        np.array([0.0, axle[1]]), np.array([1.0, 0.0]))[0]
    lower_in, lower_out = (_point(data, model, "site", n) for n in ("llp_rl", "lle_ax_rl"))
    upper = upper_out - upper_in
    apex_z = upper_in[2] + upper[2] / upper[0] * (apex_x - upper_in[0])
    slope = (lower_out[2] - lower_in[2]) / (lower_out[0] - lower_in[0])
    return Axle(
        wheel_rate=wheel_rate,
        wheel_damping=_tendon(model, "shock_rl", "damping") * cos2_shock,
        extra_roll_stiffness=2.0 * wheel_rate * spring_y**2 - wheel_rate * track**2 / 2.0,
        roll_centre_height=float(apex_z + slope * (axle[0] - apex_x)),
    )


def _axle_tires(vehicle: VehicleFile, vehicle_path: str,
                scale: float) -> tuple[TireParams, TireParams]:
    """The front and rear tire of the simple laws: the ``.tir``'s at the static loads of
    the unperturbed car (``tire_params``, the single-track model's C_f, C_r)."""
    nominal = load_vehicle_params(Path(vehicle_path))
    weight = 0.5 * GRAVITY * nominal.mass / (nominal.a + nominal.b)  # per tire
    front, _, rear, _ = tire_params(vehicle, (weight * nominal.b, weight * nominal.a), scale)
    return front, rear


@lru_cache(maxsize=16)
def commonroad_values(vehicle_path: str, perturbation: Perturbation) -> CommonRoadValues:
    """CommonRoad MB parameters of the vehicle file at ``vehicle_path``, perturbed.

    The added mass is a body of the chassis (sprung); a lateral offset of it moves the
    CG sideways, which CommonRoad's symmetric model ignores. Tire: the per-tire
    cornering stiffness C of the single-track model (the ``.tir``'s at the unperturbed
    static load, times the perturbation's scale) at the static load of each axle, so
    p_ky1 = -C / F_z (CommonRoad's K_y = p_ky1 F_z).
    """
    vehicle = VehicleFile(Path(vehicle_path))
    model = build_model(vehicle, added_mass=perturbation.added_mass,
                        added_mass_position=perturbation.added_mass_position)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    lumped = lumped_inertia(model)
    unsprung = _weights(model)
    mid_wheelbase = 0.5 * (lumped.front_axle_x + lumped.rear_axle_x)
    is_front = data.xipos[:, 0] > mid_wheelbase
    sprung = np.where(np.arange(model.nbody) > 0, 1.0 - unsprung, 0.0)
    m_s, cg_s, inertia_s = _mass_properties(data, model, sprung)
    m_uf, _, inertia_uf = _mass_properties(data, model, unsprung * is_front)
    m_ur, _, inertia_ur = _mass_properties(data, model, unsprung * ~is_front)
    # CommonRoad's yaw equation balances the tire forces about its reference point, the
    # CG of the whole car: a, b are the total CG's. Its static axle loads,
    # m_s g b/l + m_u g, are lkbench's when the unsprung mass is split b : a.
    a, b = lumped.a, lumped.b
    m_u = m_uf + m_ur
    front_tire, rear_tire = _axle_tires(vehicle, vehicle_path,
                                        perturbation.cornering_stiffness_scale)
    front = _front_axle(data, model, lumped.track_front)
    rear = _rear_axle(data, model, lumped.track_rear)
    spin = model.body_inertia[model.body("wheel_rl").id][1]
    body = {
        "m": lumped.mass, "m_s": m_s, "m_uf": m_u * b / (a + b), "m_ur": m_u * a / (a + b),
        "a": a, "b": b,
        "I_Phi_s": inertia_s[0, 0], "I_y_s": inertia_s[1, 1],
        "I_z": lumped.yaw_inertia,
        "K_sf": front.wheel_rate, "K_sr": rear.wheel_rate,
        "K_sdf": front.wheel_damping, "K_sdr": rear.wheel_damping,
        # CommonRoad's auxiliary roll stiffness acts with the opposite sign (negative stiffens)
        "K_tsf": -front.extra_roll_stiffness, "K_tsr": -rear.extra_roll_stiffness,
        "T_f": lumped.track_front, "T_r": lumped.track_rear,
        "K_zt": front_tire.radial_stiffness,
        "h_cg": lumped.cg[2], "h_s": cg_s[2],
        "h_raf": front.roll_centre_height, "h_rar": rear.roll_centre_height,
        "I_uf": inertia_uf[0, 0], "I_ur": inertia_ur[0, 0], "I_y_w": float(spin),
        "R_w": lumped.wheel_centre_height,
        "D_r": -2.0 / lumped.track_rear,
    }  # fmt: skip
    load_f = 0.5 * GRAVITY * lumped.mass * b / (a + b)  # per tire
    load_r = 0.5 * GRAVITY * lumped.mass * a / (a + b)
    tire = {"p_dy1": front_tire.friction, "p_dx1": front_tire.friction,
            "p_cy1": front_tire.shape_factor, "p_ey1": front_tire.curvature_factor,
            **dict.fromkeys(NO_OFFSETS, 0.0)}
    return CommonRoadValues(
        body={k: float(v) for k, v in body.items()},
        tire=tire,
        front=AxleTire(-front_tire.cornering_stiffness / load_f,
                       front_tire.longitudinal_stiffness / load_f),
        rear=AxleTire(-rear_tire.cornering_stiffness / load_r,
                      rear_tire.longitudinal_stiffness / load_r),
    )
