"""The vehicle's MuJoCo model written into a scene from its subsystem data
(``lkbench.vehicle.subsystems``): the templates of a rigid chassis, a front double
wishbone, a rear four-link rigid axle and a rack-and-pinion steering.

Each template writes its left side from the hardpoints and adds the right side as the
mirror image of every left element (``lkbench.vehicle.mirror``). Each subsystem's elements
take their defaults from its own classes (``front_suspension``, ``front_suspension/bush_rx``,
``front_suspension/wheel``, ...; bodies carry them as ``childclass``), all under the class
``vehicle``, which holds what the whole car shares (visual-only geoms, the loop closures'
softness). The scene (road, light, simulation options) is a separate MJCF file.

Elements are added phase by phase -- bodies, joints and sites of chassis, front
suspension, steering, rear suspension; the tie rods; springs and dampers, front then rear;
the stabilizer; the loop closures of front suspension, steering and rear suspension; the
rack drive; the drive motors -- which fixes the order of the compiled model's arrays.
Names are those lkbench and its users read (``wheel_fl``, ``knuckle_fr``, ``rack_drive``,
``lower_arm_fl_rx``, ...; docs/model.md).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from lkbench.vehicle.mirror import Mirror, twin_name
from lkbench.vehicle.subsystems import (
    DoubleWishboneFile,
    FourLinkFile,
    RigidBody,
    Subsystems,
    Wheel,
)
from lkbench.vehicle.tir import TirFile

BUSHING_JOINTS = {
    "tx": (mujoco.mjtJoint.mjJNT_SLIDE, 0), "ty": (mujoco.mjtJoint.mjJNT_SLIDE, 1),
    "tz": (mujoco.mjtJoint.mjJNT_SLIDE, 2), "rx": (mujoco.mjtJoint.mjJNT_HINGE, 0),
    "ry": (mujoco.mjtJoint.mjJNT_HINGE, 1), "rz": (mujoco.mjtJoint.mjJNT_HINGE, 2),
}  # fmt: skip
"""Joint of a 6-DOF bushing (suffix of class and joint name) -> type, local axis (the
bushing frame: x the bushing axis)."""
LOOP_SOLREF = (0.002, 1.0)
"""Time constant [s] and damping ratio of every equality (loop closures, rack drive):
2 timesteps of the 1 ms default (docs/model.md, Timestep)."""
LOOP_SOLIMP = (0.99, 0.999, 0.001)
SPIN_AXIS = (0.0, 1.0, 0.0)
"""Wheel spin axis in the wheel frame (parallel to the chassis frame at design)."""

# drawing only: every geom is visual (no MuJoCo contact, no mass)
SITE_SIZE_M = 0.012
SITE_RGBA = (1.0, 0.3, 0.1, 1.0)
GEOM_RGBA = (0.6, 0.6, 0.65, 1.0)
ARM_RADIUS_M = 0.015
ARM_RGBA = (0.3, 0.3, 0.35, 1.0)
RACK_RADIUS_M = 0.02
AXLE_RADIUS_M = 0.04
CHASSIS_RGBA = (0.2, 0.35, 0.6, 0.35)
TIRE_RGBA = (0.1, 0.1, 0.1, 1.0)
SPRING_WIDTH_M = 0.02
DAMPER_WIDTH_M = 0.012
TIE_ROD_WIDTH_M = 0.01

Vec = np.ndarray


def _class(spec: mujoco.MjSpec, name: str, parent: str) -> mujoco.MjsDefault:
    return spec.add_default(name, spec.find_default(parent))


def _classes(spec: mujoco.MjSpec, subsystems: Subsystems, tir: TirFile) -> None:
    """The default classes of the vehicle and of each subsystem."""
    root = _class(spec, "vehicle", "main")
    root.geom.contype = 0
    root.geom.conaffinity = 0
    root.geom.density = 0.0
    root.geom.rgba = GEOM_RGBA
    root.site.size = [SITE_SIZE_M, *root.site.size[1:]]
    root.site.rgba = SITE_RGBA
    root.equality.solref = LOOP_SOLREF
    root.equality.solimp = [*LOOP_SOLIMP, *root.equality.solimp[len(LOOP_SOLIMP):]]
    _class(spec, "chassis", "vehicle")
    steering = _class(spec, "steering", "vehicle")
    _arm_style(steering)
    axles: Sequence[tuple[str, DoubleWishboneFile | FourLinkFile]] = (
        ("front_suspension", subsystems.front_suspension),
        ("rear_suspension", subsystems.rear_suspension),
    )
    for name, data in axles:
        _arm_style(_class(spec, name, "vehicle"))
        for suffix, (kind, axis) in BUSHING_JOINTS.items():
            joint = _class(spec, f"{name}/bush_{suffix}", name).joint
            joint.type = kind
            joint.axis = np.eye(3)[axis]
            key = suffix.removeprefix("t")
            joint.stiffness = [data.bushing.stiffness(key), 0.0, 0.0]
            joint.damping = [data.bushing.damping(key), 0.0, 0.0]
        spring = _class(spec, f"{name}/spring", name).tendon
        spring.stiffness = [data.spring.stiffness_n_m, 0.0, 0.0]
        spring.springlength = [data.spring.free_length_m] * 2
        spring.width = SPRING_WIDTH_M
        damper = _class(spec, f"{name}/damper", name).tendon
        damper.damping = [data.damper.damping_n_s_m, 0.0, 0.0]
        damper.width = DAMPER_WIDTH_M
        _wheel_class(_class(spec, f"{name}/wheel", name), data.wheel, tir)


def _arm_style(default: mujoco.MjsDefault) -> None:
    default.geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
    default.geom.size = [ARM_RADIUS_M, 0.0, 0.0]
    default.geom.rgba = ARM_RGBA


def _wheel_class(default: mujoco.MjsDefault, wheel: Wheel, tir: TirFile) -> None:
    """Spin hinge with the bearing's damping; the wheel drawn as a cylinder of the ``.tir``'s
    unloaded radius about the spin axis."""
    default.joint.type = mujoco.mjtJoint.mjJNT_HINGE
    default.joint.axis = SPIN_AXIS
    default.joint.damping = [wheel.bearing_damping_n_m_s_rad, 0.0, 0.0]
    default.geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
    default.geom.size = [tir.unloaded_radius, wheel.width_m / 2.0, 0.0]
    default.geom.alt.type = mujoco.mjtOrientation.mjORIENTATION_ZAXIS
    default.geom.alt.zaxis = SPIN_AXIS
    default.geom.rgba = TIRE_RGBA


class _Builder:
    """Adds the vehicle's elements to ``spec``; ``mirror`` makes the right side."""

    def __init__(self, spec: mujoco.MjSpec, subsystems: Subsystems) -> None:
        self.spec = spec
        self.data = subsystems
        self.mirror = Mirror(spec)

    def default(self, name: str) -> mujoco.MjsDefault:
        return self.spec.find_default(name)

    def sites(self, body: mujoco.MjsBody, cls: str, origin: Vec,
              points: Sequence[tuple[str, Vec]]) -> None:
        """Left sites at ``points`` (chassis frame) on a centre-plane body at ``origin``,
        each followed by its twin."""
        for name, point in points:
            self.mirror.site(body.add_site(self.default(cls), name=name,
                                           pos=np.asarray(point) - origin))

    def rigid(self, parent: mujoco.MjsBody, name: str, cls: str, origin: Vec,
              parent_origin: Vec, body: RigidBody,
              frame: np.ndarray | None = None) -> mujoco.MjsBody:
        """A body at ``origin`` (chassis frame) with ``body``'s inertia; ``frame``: its axes
        (columns, chassis frame), default the chassis axes."""
        axes = np.eye(3) if frame is None else frame
        child = parent.add_body(name=name, childclass=cls, pos=origin - parent_origin,
                                mass=body.mass_kg, inertia=body.inertia_kg_m2,
                                ipos=axes.T @ (np.asarray(body.cg_m) - origin),
                                explicitinertial=True)
        if frame is not None:
            child.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
            child.alt.xyaxes = np.concatenate([frame[:, 0], frame[:, 1]])
        return child

    def bushing(self, body: mujoco.MjsBody, axle: str) -> None:
        for suffix in BUSHING_JOINTS:
            body.add_joint(self.default(f"{axle}/bush_{suffix}"), name=f"{body.name}_{suffix}")

    def wheel(self, parent: mujoco.MjsBody, corner: str, axle: str, centre: Vec,
              parent_origin: Vec, wheel: Wheel) -> mujoco.MjsBody:
        cls = f"{axle}/wheel"
        body = parent.add_body(name=f"wheel_{corner}", childclass=cls,
                               pos=centre - parent_origin, mass=wheel.mass_kg,
                               inertia=wheel.inertia_kg_m2, ipos=[0.0, 0.0, 0.0],
                               explicitinertial=True)
        body.add_joint(self.default(cls), name=f"wheel_{corner}_spin")
        body.add_geom(self.default(cls))
        body.add_site(self.default(cls), name=f"wheel_center_{corner}")
        return body

    # ---------------------------------------------------------------- bodies and sites
    def chassis(self) -> mujoco.MjsBody:
        chassis = self.data.chassis
        body = self.rigid(self.spec.worldbody, "chassis", "chassis", np.zeros(3), np.zeros(3),
                          chassis.body)
        body.add_freejoint(name="chassis")
        body.add_geom(self.default("chassis"), type=mujoco.mjtGeom.mjGEOM_BOX,
                      pos=chassis.box.centre_m, size=chassis.box.half_size_m, rgba=CHASSIS_RGBA)
        return body

    def front_suspension(self, chassis: mujoco.MjsBody) -> None:
        """Double wishbone: the lower arm carries the knuckle (ball joint at the lower ball
        joint), the knuckle the wheel; the upper arm is closed onto the knuckle later."""
        cls = "front_suspension"
        data = self.data.front_suspension
        hp = {k: np.asarray(v, dtype=float) for k, v in data.hardpoints.model_dump().items()}
        zero = np.zeros(3)
        self.sites(chassis, cls, zero, [
            ("lap_fl", hp["lower_arm_pivot"]), ("uap_fl", hp["upper_arm_pivot"]),
            ("spring_top_fl", hp["spring_chassis"]), ("shock_top_fl", hp["damper_chassis"]),
        ])  # fmt: skip
        pivot, ball = hp["lower_arm_pivot"], hp["lower_ball_joint"]
        lower = self.rigid(chassis, "lower_arm_fl", cls, pivot, zero, data.lower_arm)
        self.bushing(lower, cls)
        arm = self.default(cls)
        lower.add_geom(arm, fromto=[*zero, *(ball - pivot)])
        lower.add_site(arm, name="lbj_fl", pos=ball - pivot)
        lower.add_site(arm, name="spring_low_fl", pos=hp["spring_arm"] - pivot)
        lower.add_site(arm, name="shock_low_fl", pos=hp["damper_arm"] - pivot)
        knuckle = self.rigid(lower, "knuckle_fl", cls, ball, pivot, data.knuckle)
        knuckle.add_joint(arm, name="knuckle_fl_ball", type=mujoco.mjtJoint.mjJNT_BALL)
        upper_ball, tie_rod = hp["upper_ball_joint"] - ball, hp["tie_rod_outer"] - ball
        knuckle.add_geom(arm, fromto=[*zero, *upper_ball])  # the kingpin
        steering_arm_root = upper_ball * tie_rod[2] / upper_ball[2]  # kingpin at its height
        knuckle.add_geom(arm, fromto=[*steering_arm_root, *tie_rod])
        knuckle.add_site(arm, name="ubj_kn_fl", pos=upper_ball)
        knuckle.add_site(arm, name="tro_fl", pos=tie_rod)
        self.wheel(knuckle, "fl", cls, hp["wheel_centre"], ball, data.wheel)
        pivot, ball = hp["upper_arm_pivot"], hp["upper_ball_joint"]
        upper = self.rigid(chassis, "upper_arm_fl", cls, pivot, zero, data.upper_arm)
        self.bushing(upper, cls)
        upper.add_geom(arm, fromto=[*zero, *(ball - pivot)])
        upper.add_site(arm, name="ubj_fl", pos=ball - pivot)
        self.mirror.body(lower)
        self.mirror.body(upper)

    def steering(self, chassis: mujoco.MjsBody) -> None:
        """The rack: a slide along y at the inner tie-rod points' height."""
        cls = "steering"
        rack = self.data.steering.rack
        inner = np.asarray(self.data.steering.hardpoints.tie_rod_inner, dtype=float)
        centre = np.array([inner[0], 0.0, inner[2]])
        chassis.add_site(self.default(cls), name="rack_mount", pos=centre)
        body = self.rigid(chassis, "rack", cls, centre, np.zeros(3), rack)
        body.add_joint(self.default(cls), name="rack", type=mujoco.mjtJoint.mjJNT_SLIDE,
                       axis=[0.0, 1.0, 0.0], damping=[rack.damping_n_s_m, 0.0, 0.0])
        end = inner - centre
        body.add_geom(self.default(cls), fromto=[*(-end), *end], size=[RACK_RADIUS_M, 0, 0])
        self.mirror.site(body.add_site(self.default(cls), name="rack_end_l", pos=end))

    def rear_suspension(self, chassis: mujoco.MjsBody) -> None:
        """Four links in bushings at the chassis, ball-jointed to a free rigid axle (closed
        later); the axle carries the wheels."""
        cls = "rear_suspension"
        data = self.data.rear_suspension
        hp = {k: np.asarray(v, dtype=float) for k, v in data.hardpoints.model_dump().items()}
        zero = np.zeros(3)
        self.sites(chassis, cls, zero, [
            ("llp_rl", hp["lower_link_chassis"]), ("ulp_rl", hp["upper_link_chassis"]),
            ("spring_top_rl", hp["spring_chassis"]), ("shock_top_rl", hp["damper_chassis"]),
        ])  # fmt: skip
        for link, site, body in (("lower_link", "lle_rl", data.lower_link),
                                 ("upper_link", "ule_rl", data.upper_link)):
            start, end = hp[f"{link}_chassis"], hp[f"{link}_axle"]
            self.mirror.body(self.link(chassis, f"{link}_rl", site, start, end, body))
        centre = hp["wheel_centre"]
        origin = np.array([centre[0], 0.0, centre[2]])
        axle = self.rigid(self.spec.worldbody, "rear_axle", cls, origin, zero, data.axle)
        axle.add_freejoint(name="rear_axle")
        axle.add_geom(self.default(cls), fromto=[*(origin - centre), *(centre - origin)],
                      size=[AXLE_RADIUS_M, 0.0, 0.0])
        self.sites(axle, cls, origin, [
            ("lle_ax_rl", hp["lower_link_axle"]), ("ule_ax_rl", hp["upper_link_axle"]),
            ("spring_low_rl", hp["spring_axle"]), ("shock_low_rl", hp["damper_axle"]),
        ])  # fmt: skip
        self.mirror.body(self.wheel(axle, "rl", cls, centre, origin, data.wheel))

    def link(self, chassis: mujoco.MjsBody, name: str, site: str, start: Vec, end: Vec,
             body: RigidBody) -> mujoco.MjsBody:
        """A link from ``start`` (bushing) to ``end`` (ball joint); frame: y along the link,
        x (the bushing axis) horizontal and normal to it."""
        along = end - start
        length = float(np.linalg.norm(along))
        y = along / length
        x = np.cross(y, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        frame = np.column_stack([x, y, np.cross(x, y)])
        cls = "rear_suspension"
        link = self.rigid(chassis, name, cls, start, np.zeros(3), body, frame)
        self.bushing(link, cls)
        link.add_geom(self.default(cls), fromto=[0.0, 0.0, 0.0, 0.0, length, 0.0])
        link.add_site(self.default(cls), name=site, pos=[0.0, length, 0.0])
        return link

    # ------------------------------------------------------- force elements, constraints
    def spatial(self, name: str, cls: str, sites: tuple[str, str],
                **attributes: object) -> None:
        """A spatial tendon through two left sites, and its twin."""
        tendon = self.spec.add_tendon(self.default(cls), name=name, **attributes)
        for site in sites:
            tendon.wrap_site(site)
        self.mirror.tendon(tendon)

    def springs_and_dampers(self, axle: str, corner: str) -> None:
        for kind, name in (("spring", "spring"), ("damper", "shock")):
            self.spatial(f"{name}_{corner}", f"{axle}/{kind}",
                         (f"{name}_top_{corner}", f"{name}_low_{corner}"))

    def stabilizer(self) -> None:
        """A fixed tendon on the lower arms' bushing torsions: twist q_l - (the right arm's
        rotation in the mirror image of the left's) [rad]."""
        left = "lower_arm_fl_rx"
        bar = self.spec.add_tendon(
            self.default("front_suspension"), name="stabilizer_front",
            stiffness=[self.data.front_suspension.stabilizer.stiffness_n_m_rad, 0.0, 0.0])
        bar.wrap_joint(left, 1.0)
        right = twin_name(left)
        bar.wrap_joint(right, -self.mirror.sign(right))

    def closure(self, name: str, cls: str, sites: tuple[str, str]) -> None:
        """A ball joint between two left sites (connect), and its twin."""
        self.mirror.equality(self.spec.add_equality(
            self.default(cls), name=name, type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_SITE, name1=sites[0], name2=sites[1]))


def add_vehicle(spec: mujoco.MjSpec, subsystems: Subsystems, tir: TirFile) -> None:
    """Write the vehicle of ``subsystems`` (wheels drawn after ``tir``) into ``spec``."""
    _classes(spec, subsystems, tir)
    build = _Builder(spec, subsystems)
    chassis = build.chassis()
    build.front_suspension(chassis)
    build.steering(chassis)
    build.rear_suspension(chassis)
    build.spatial("tie_rod_fl", "steering", ("rack_end_l", "tro_fl"), width=TIE_ROD_WIDTH_M)
    build.springs_and_dampers("front_suspension", "fl")
    build.springs_and_dampers("rear_suspension", "rl")
    build.stabilizer()
    build.closure("ubj_fl", "front_suspension", ("ubj_fl", "ubj_kn_fl"))
    build.mirror.equality(spec.add_equality(
        build.default("steering"), name="tie_rod_fl", type=mujoco.mjtEq.mjEQ_TENDON,
        name1="tie_rod_fl"))
    build.closure("lower_link_rl", "rear_suspension", ("lle_rl", "lle_ax_rl"))
    build.closure("upper_link_rl", "rear_suspension", ("ule_rl", "ule_ax_rl"))
    spec.add_equality(build.default("steering"), name="rack_drive",
                      type=mujoco.mjtEq.mjEQ_JOINT, name1="rack")
    for corner in ("rl", twin_name("rl")):
        spec.add_actuator(build.default("rear_suspension"), name=f"drive_{corner}",
                          target=f"wheel_{corner}_spin", trntype=mujoco.mjtTrn.mjTRN_JOINT)
