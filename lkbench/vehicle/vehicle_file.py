"""Schema and loading of the vehicle parameter file (``vehicle_mjcf/vehicle.toml``).

The file holds what the MJCF does not: tire, steering and bushing data, the name of the
MJCF file (relative to the parameter file) that holds topology, hardpoints, masses and
inertias, and the name of the tire property file (``.tir``, ``lkbench.vehicle.tir``).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from lkbench.data import default_vehicle_file, vehicle_dir
from lkbench.errors import ConfigError
from lkbench.validation import StrictModel, read_bytes, read_toml, validate
from lkbench.vehicle.tir import TirFile, read_tir

VEHICLE_DIR = vehicle_dir()
"""Folder of the vehicle files shipped with lkbench."""
DEFAULT_VEHICLE_FILE = default_vehicle_file()
"""The vehicle a scenario gets when it names none."""


def resolve_vehicle_file(value: str | None, base_dir: Path) -> Path:
    """The vehicle file a config names (relative to ``base_dir``, the config's folder), or
    the default one if it names none."""
    if value is None:
        return DEFAULT_VEHICLE_FILE
    path = Path(value)
    return path if path.is_absolute() else base_dir / path


class TireSchema(StrictModel):
    """The tires: a PAC2002 property file and what the vehicle does with it."""

    tir: str = Field(min_length=1)
    """The ``.tir`` file (relative to the vehicle file), the same tire on every wheel."""
    lky_front: float = Field(gt=0)
    """Factor on the file's LKY at the front axle: the steering compliance (docs/vehicle.md)."""
    lky_rear: float = Field(gt=0)
    """Factor on the file's LKY at the rear axle."""
    friction_scale: float = Field(default=1.0, gt=0)
    """Factor on LMUX and LMUY: the road's friction relative to the tire test's."""
    relaxation: bool = False
    """Lag the lateral slip by the file's relaxation length sigma_alpha (PTY1, PTY2)."""


class SteeringSchema(StrictModel):
    ratio: float = Field(gt=0)


class PowertrainSchema(StrictModel):
    """Limits of the rear-axle drive that holds the speed (both driven wheels together)."""

    max_drive_torque_n_m: float = Field(gt=0)
    """Largest driving torque at the driven wheels [N m]."""
    max_drive_power_w: float = Field(gt=0)
    """Largest driving power at the wheels [W]."""


class BrakeSchema(StrictModel):
    """Friction brakes on all four wheels."""

    max_brake_torque_n_m: float = Field(gt=0)
    """Largest brake torque of all four wheels together [N m]."""
    front_share: float = Field(ge=0, le=1)
    """Fraction of the brake torque on the front axle (split equally left/right)."""


class ResistanceSchema(StrictModel):
    """Rolling resistance of the tires and aerodynamic drag of the body."""

    rolling_resistance_coefficient: float = Field(ge=0, lt=0.1)
    """f_r: rolling-resistance force / vertical load, per tire [-]."""
    drag_coefficient: float = Field(ge=0, lt=2)
    """C_d, referred to ``frontal_area_m2`` [-]."""
    frontal_area_m2: float = Field(ge=0)
    """A [m^2]."""
    air_density_kg_m3: float = Field(gt=0, lt=2)
    """rho [kg/m^3]."""
    centre_of_pressure_m: tuple[float, float, float] | None = None
    """Where the drag acts, (x, y, z) [m] in the chassis frame of the design position
    (origin on the road under the front-axle centre); None: the design CG."""

    @property
    def drag_constant(self) -> float:
        """rho C_d A / 2 [kg/m]: the drag is this times the squared airspeed."""
        return 0.5 * self.air_density_kg_m3 * self.drag_coefficient * self.frontal_area_m2


class SuspensionSchema(StrictModel):
    """Wheel travel from the design position to the stops, along the chassis z axis, and
    the stops (linear springs at the wheel beyond that travel)."""

    bump_travel_m: float = Field(gt=0)
    """Up (compression) to the bump stop [m]."""
    rebound_travel_m: float = Field(gt=0)
    """Down (extension) to the rebound stop [m]."""
    stop_stiffness_n_m: float = Field(gt=0)
    """Rate of each stop at the wheel centre [N/m]."""
    stop_crush_m: float = Field(gt=0)
    """How far a stop compresses before it is solid [m]: a wheel beyond its travel plus
    this fails the run (the model has nothing for a solid stop)."""


class BushingSchema(StrictModel):
    """Six stiffnesses and six dampings of one bushing, in the bushing frame, and the
    spacing [m] of the two bushings of an A-arm mount."""

    a_arm_spacing_m: float = Field(ge=0)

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

    def stiffness(self, axis: str, a_arm: bool = False) -> float:
        """Stiffness along/about bushing ``axis`` (x, y, z, rx, ry, rz) [N/m, N m/rad].

        ``a_arm``: of the lumped pair of an A-arm mount.
        """
        return self._value("stiffness", axis, a_arm)

    def damping(self, axis: str, a_arm: bool = False) -> float:
        """Damping along/about ``axis`` [N s/m, N m s/rad], as :meth:`stiffness`."""
        return self._value("damping", axis, a_arm)

    def _value(self, kind: str, axis: str, a_arm: bool) -> float:
        def one(name: str) -> float:
            unit = {"stiffness": ("n_m", "n_m_rad"), "damping": ("n_s_m", "n_m_s_rad")}[kind]
            return getattr(self, f"{kind}_{name}_{unit[len(name) - 1]}")

        if not a_arm:
            return one(axis)
        # two bushings at +-s/2 on the x axis: a rotation about y (z) by phi displaces
        # them by -+ s/2 phi along z (y)
        lever = {"ry": "z", "rz": "y"}.get(axis)
        arm = 2.0 * one(lever) * (self.a_arm_spacing_m / 2.0) ** 2 if lever else 0.0
        return 2.0 * one(axis) + arm


class VehicleFileSchema(StrictModel):
    """Schema of ``vehicle_mjcf/vehicle.toml``."""

    mjcf: str = Field(min_length=1)
    tire: TireSchema
    steering: SteeringSchema
    powertrain: PowertrainSchema
    brake: BrakeSchema
    resistance: ResistanceSchema
    suspension: SuspensionSchema
    bushing: BushingSchema


class VehicleFile:
    """A validated vehicle parameter file, the MJCF and the tire file it names."""

    def __init__(self, path: Path = DEFAULT_VEHICLE_FILE) -> None:
        self.path = path
        self.spec = validate(VehicleFileSchema, read_toml(path), str(path))
        self.mjcf_path = path.parent / self.spec.mjcf
        if b"<!DOCTYPE" in read_bytes(self.mjcf_path, str(path), "mjcf"):
            # MuJoCo's parser skips a DTD: its entities would stay unexpanded text
            raise ConfigError(str(path), "mjcf", f"{self.mjcf_path}: has a <!DOCTYPE> (XML "
                              "entities are not accepted)")
        self.tir_path = path.parent / self.spec.tire.tir
        self.tir: TirFile = read_tir(self.tir_path, str(path), "tire.tir")
