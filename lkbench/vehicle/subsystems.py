"""Schemas and loading of the subsystem files of a vehicle (``[subsystems]`` of the vehicle
file): chassis, front suspension, rear suspension, steering.

Every position is a point of the chassis frame in the design position (ISO 8855: x
forward, y left, z up; origin on the road under the centre of the front axle) [m]. A
suspension or steering file gives its *left* side only (y > 0); the right side is its
mirror image (``lkbench.vehicle.mirror``). ``lkbench.vehicle.assembly`` builds the MuJoCo
model from these data; docs/vehicle.md lists every key and its source.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, TypeVar

from pydantic import AfterValidator, BeforeValidator, Field, field_validator

from lkbench.validation import StrictModel, parse_toml, read_text, validate


def _tuple(value: object) -> object:
    """A TOML array as a tuple (strict validation takes no list for a tuple)."""
    return tuple(value) if isinstance(value, list) else value


Triple = Annotated[tuple[float, float, float], BeforeValidator(_tuple)]
Point = Triple
"""A point [m] of the chassis frame in the design position."""
LEVER = {"ry": "z", "rz": "y"}
"""Rotation of an A-arm bushing pair -> the radial direction its two bushings then move in."""


def _principal(value: tuple[float, float, float]) -> tuple[float, float, float]:
    a, b, c = value
    if min(a, b, c) <= 0 or a + b < c or b + c < a or a + c < b:
        raise ValueError("principal moments must be > 0 and each at most the sum of the "
                         "other two")
    return value


Moments = Annotated[Triple, AfterValidator(_principal)]
"""Principal moments of inertia [kg m^2] (> 0, triangle inequality)."""


class RigidBody(StrictModel):
    """Mass [kg], centre of mass (chassis frame, design position) [m] and principal moments of
    inertia [kg m^2] about it, along the axes of the body's frame (see each subsystem)."""

    mass_kg: float = Field(gt=0)
    cg_m: Point
    inertia_kg_m2: Moments


class Wheel(StrictModel):
    """A wheel with its tire (the tire's radius is the ``.tir`` file's); its centre of mass
    is the wheel centre, its spin axis the chassis y axis at design."""

    width_m: float = Field(gt=0)
    """Width of the wheel as drawn [m]: a cylinder of the tire's unloaded radius; the car's
    plan-view outline (``lkbench.vehicle.footprint``) and so the ISO 3888 cone layout take
    its outer faces."""
    mass_kg: float = Field(gt=0)
    inertia_kg_m2: Moments
    """Principal moments [kg m^2] about x, y (the spin axis) and z."""
    bearing_damping_n_m_s_rad: float = Field(ge=0)
    """Viscous drag of the wheel bearing on the spin [N m s/rad]."""


class Spring(StrictModel):
    """A coil spring along the line between its two hardpoints."""

    stiffness_n_m: float = Field(gt=0)
    free_length_m: float = Field(gt=0)
    """Length at zero force [m]: longer than the design length by the static preload."""


class Damper(StrictModel):
    """A shock absorber along the line between its two hardpoints (linear)."""

    damping_n_s_m: float = Field(gt=0)


class Bushing(StrictModel):
    """Six stiffnesses and six dampings of one rubber bushing, in the bushing frame (x =
    the bushing axis, the pivot axis of the arm or link)."""

    stiffness_x_n_m: float = Field(gt=0)
    stiffness_y_n_m: float = Field(gt=0)
    stiffness_z_n_m: float = Field(gt=0)
    stiffness_rx_n_m_rad: float = Field(gt=0)
    stiffness_ry_n_m_rad: float = Field(gt=0)
    stiffness_rz_n_m_rad: float = Field(gt=0)
    damping_x_n_s_m: float = Field(ge=0)
    damping_y_n_s_m: float = Field(ge=0)
    damping_z_n_s_m: float = Field(ge=0)
    damping_rx_n_m_s_rad: float = Field(ge=0)
    damping_ry_n_m_s_rad: float = Field(ge=0)
    damping_rz_n_m_s_rad: float = Field(ge=0)

    def stiffness(self, axis: str) -> float:
        """Stiffness along/about bushing ``axis`` (x, y, z, rx, ry, rz) [N/m, N m/rad]."""
        unit = "n_m_rad" if axis.startswith("r") else "n_m"
        return float(getattr(self, f"stiffness_{axis}_{unit}"))

    def damping(self, axis: str) -> float:
        """Damping along/about ``axis`` [N s/m, N m s/rad]."""
        unit = "n_m_s_rad" if axis.startswith("r") else "n_s_m"
        return float(getattr(self, f"damping_{axis}_{unit}"))


class BushingPair(Bushing):
    """The two equal bushings of an A-arm mount, ``spacing_m`` apart on the pivot axis,
    which the model lumps into one 6-DOF element at the pivot (docs/model.md)."""

    spacing_m: float = Field(ge=0)

    def stiffness(self, axis: str) -> float:
        """Of the lumped pair: twice one bushing's, plus for a rotation about y (z) the
        radial stiffness along z (y) of both bushings at the lever spacing/2."""
        radial = super().stiffness(LEVER[axis]) if axis in LEVER else 0.0
        return self._pair(super().stiffness(axis), radial)

    def damping(self, axis: str) -> float:
        """Of the lumped pair, as :meth:`stiffness`."""
        radial = super().damping(LEVER[axis]) if axis in LEVER else 0.0
        return self._pair(super().damping(axis), radial)

    def _pair(self, one: float, radial: float) -> float:
        return 2.0 * one + 2.0 * radial * (self.spacing_m / 2.0) ** 2


class ChassisBox(StrictModel):
    """The body's drawing: a box [m] (visual only)."""

    centre_m: Point
    half_size_m: Triple

    @field_validator("half_size_m")
    @classmethod
    def _positive(cls, value: Point) -> Point:
        if min(value) <= 0:
            raise ValueError("every half size must be > 0")
        return value


class ChassisFile(StrictModel):
    """The sprung body without the suspension and steering parts; its frame is the chassis
    frame (inertia axes: x, y, z of the car)."""

    template: Literal["rigid_chassis"]
    body: RigidBody
    box: ChassisBox


class Stabilizer(StrictModel):
    """An anti-roll bar between the lower arms of an axle."""

    stiffness_n_m_rad: float = Field(gt=0)
    """Torque per twist [N m/rad], the twist being q_l + q_r, the lower arms' rotations
    about their pivot axes (opposite wheel travel twists it, parallel travel does not)."""


class DoubleWishboneHardpoints(StrictModel):
    """Left side. The A-arms pivot about the chassis x axis (the bushing axis)."""

    lower_arm_pivot: Point
    """Centre of the lower A-arm's chassis mount (its two bushings)."""
    lower_ball_joint: Point
    upper_arm_pivot: Point
    upper_ball_joint: Point
    tie_rod_outer: Point
    """Outer tie-rod joint on the knuckle's steering arm."""
    wheel_centre: Point
    spring_chassis: Point
    spring_arm: Point
    """Lower spring seat, on the lower arm."""
    damper_chassis: Point
    damper_arm: Point


class DoubleWishboneFile(StrictModel):
    """Front double-wishbone suspension with a stabilizer bar. Inertia axes: the chassis
    axes (arm, knuckle and wheel frames are parallel to the chassis frame at design)."""

    template: Literal["double_wishbone"]
    hardpoints: DoubleWishboneHardpoints
    lower_arm: RigidBody
    upper_arm: RigidBody
    knuckle: RigidBody
    wheel: Wheel
    spring: Spring
    damper: Damper
    stabilizer: Stabilizer
    bushing: BushingPair


class FourLinkHardpoints(StrictModel):
    """Left side. Each link turns in a bushing at its chassis end, about the horizontal
    axis normal to the link; its axle end is a ball joint."""

    lower_link_chassis: Point
    lower_link_axle: Point
    upper_link_chassis: Point
    upper_link_axle: Point
    wheel_centre: Point
    spring_chassis: Point
    spring_axle: Point
    damper_chassis: Point
    damper_axle: Point


class FourLinkFile(StrictModel):
    """Rear rigid axle located by two lower and two upper links per car. Inertia axes: the
    chassis axes for the axle and the wheels; for a link its own frame (x the bushing axis,
    y along the link from the chassis to the axle)."""

    template: Literal["four_link_rigid_axle"]
    hardpoints: FourLinkHardpoints
    axle: RigidBody
    lower_link: RigidBody
    upper_link: RigidBody
    wheel: Wheel
    spring: Spring
    damper: Damper
    bushing: Bushing


class RackHardpoints(StrictModel):
    tie_rod_inner: Point
    """Left end of the rack (inner tie-rod joint); the rack runs along y through it and its
    mirror image, its centre on the centre plane."""


class Rack(RigidBody):
    damping_n_s_m: float = Field(ge=0)
    """Viscous friction of the rack in its housing [N s/m]."""


class RackSteeringFile(StrictModel):
    """Rack-and-pinion steering: a rack driven along y (the steering command sets its
    position) and a tie rod to each knuckle (held at its design length). Inertia axes: the
    chassis axes. The steering-wheel gear is the vehicle file's ``[steering] ratio``."""

    template: Literal["rack_and_pinion"]
    hardpoints: RackHardpoints
    rack: Rack


class SubsystemFiles(StrictModel):
    """``[subsystems]`` of the vehicle file: each file relative to the vehicle file."""

    chassis: str = Field(min_length=1)
    front_suspension: str = Field(min_length=1)
    rear_suspension: str = Field(min_length=1)
    steering: str = Field(min_length=1)


@dataclass(frozen=True)
class Subsystems:
    """The validated subsystem data of a vehicle."""

    chassis: ChassisFile
    front_suspension: DoubleWishboneFile
    rear_suspension: FourLinkFile
    steering: RackSteeringFile


Schema = TypeVar("Schema", bound=StrictModel)


def _load(schema: type[Schema], folder: Path, name: str, source: str, key: str) -> Schema:
    path = folder / name
    return validate(schema, parse_toml(read_text(path, source, key), str(path)), str(path))


def load_subsystems(files: SubsystemFiles, folder: Path, source: str) -> Subsystems:
    """Read and validate each file of ``files`` (relative to ``folder``); a missing file is
    an error of ``source`` (the vehicle file) at ``subsystems.<name>``, a bad value one of
    the subsystem file at its key."""

    def one(schema: type[Schema], name: str) -> Schema:
        return _load(schema, folder, getattr(files, name), source, f"subsystems.{name}")

    return Subsystems(
        chassis=one(ChassisFile, "chassis"),
        front_suspension=one(DoubleWishboneFile, "front_suspension"),
        rear_suspension=one(FourLinkFile, "rear_suspension"),
        steering=one(RackSteeringFile, "steering"),
    )
