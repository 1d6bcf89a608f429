"""Schema and loading of the vehicle parameter file (``vehicle_mjcf/vehicle.toml``).

The file names the car's subsystem files (``[subsystems]``, ``lkbench.vehicle.subsystems``:
hardpoints, masses, inertias, springs, dampers, bushings) and the scene they are built
into, or instead a complete MJCF (``mjcf``); and it holds what lkbench adds to either:
the tire property file (``.tir``, ``lkbench.vehicle.tir``) and its axle factors, the
steering gear, drive and brake limits, road load and suspension stops. File names are
relative to the vehicle file.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, model_validator

from lkbench.data import default_vehicle_file, vehicle_dir
from lkbench.errors import ConfigError
from lkbench.validation import StrictModel, read_bytes, read_toml, validate
from lkbench.vehicle.subsystems import SubsystemFiles, Subsystems, Triple, load_subsystems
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
    centre_of_pressure_m: Triple | None = None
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


class VehicleFileSchema(StrictModel):
    """Schema of ``vehicle_mjcf/vehicle.toml``: the car either from ``[subsystems]`` built
    into ``scene``, or from ``mjcf``, a complete MJCF of the user's (docs/vehicle.md)."""

    mjcf: str | None = Field(default=None, min_length=1)
    scene: str | None = Field(default=None, min_length=1)
    subsystems: SubsystemFiles | None = None
    tire: TireSchema
    steering: SteeringSchema
    powertrain: PowertrainSchema
    brake: BrakeSchema
    resistance: ResistanceSchema
    suspension: SuspensionSchema

    @model_validator(mode="before")
    @classmethod
    def _moved(cls, data: object) -> object:
        if isinstance(data, dict) and "bushing" in data:
            raise ValueError("bushing: the bushings are in the [bushing] tables of the "
                             "suspension files now (with mjcf: joint stiffness and damping "
                             "in the MJCF; docs/vehicle.md)")
        return data

    @model_validator(mode="after")
    def _one_model(self) -> VehicleFileSchema:
        if self.mjcf is not None and (self.subsystems is not None or self.scene is not None):
            raise ValueError("mjcf: give either mjcf (a complete MJCF) or [subsystems] and "
                             "scene, not both")
        if self.mjcf is None and (self.subsystems is None or self.scene is None):
            missing = "subsystems" if self.subsystems is None else "scene"
            raise ValueError(f"{missing}: required key is missing (or give mjcf, a complete "
                             "MJCF)")
        return self


class VehicleFile:
    """A validated vehicle parameter file, with the subsystem files and scene or the MJCF
    it names, and its tire file.

    ``model_path`` is the file a MuJoCo message about the model names: the MJCF, or the
    vehicle file itself for a car built from subsystems.
    """

    def __init__(self, path: Path = DEFAULT_VEHICLE_FILE) -> None:
        self.path = path
        self.spec = validate(VehicleFileSchema, read_toml(path), str(path))
        self.subsystems: Subsystems | None = None
        self.scene_path: Path | None = None
        self.mjcf_path: Path | None = None
        if self.spec.mjcf is not None:
            self.mjcf_path = self._xml(self.spec.mjcf, "mjcf")
        else:
            assert self.spec.subsystems is not None and self.spec.scene is not None
            self.scene_path = self._xml(self.spec.scene, "scene")
            self.subsystems = load_subsystems(self.spec.subsystems, path.parent, str(path))
        self.model_path = self.mjcf_path or path
        self.tir_path = path.parent / self.spec.tire.tir
        self.tir: TirFile = read_tir(self.tir_path, str(path), "tire.tir")

    def _xml(self, name: str, key: str) -> Path:
        xml = self.path.parent / name
        if b"<!DOCTYPE" in read_bytes(xml, str(self.path), key):
            # MuJoCo's parser skips a DTD: its entities would stay unexpanded text
            raise ConfigError(str(self.path), key, f"{xml}: has a <!DOCTYPE> (XML "
                              "entities are not accepted)")
        return xml
