"""Scenario files: schema, loading, ``--set`` overrides and conversion to run objects.

A scenario is a TOML file (the shipped ones: ``scenarios/``; see README). Validation is
strict: unknown keys, wrong types, non-finite numbers and out-of-range values are errors
that name the file and the dotted key.
"""

from __future__ import annotations

import copy
import json
import math
import re
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from lkbench.data import scenario_dir
from lkbench.errors import ConfigError, LkbenchError
from lkbench.scenario.double_lane_change import DoubleLaneChange, layout
from lkbench.scenario.road import Arc, Clothoid, Line, Road, RoadPoint, Segment, Shift, chain
from lkbench.scenario.sensors import LaneReference
from lkbench.validation import (
    MAX_DEPTH,
    StrictModel,
    nesting_depth,
    read_toml,
    tomllib,
    validate,
)
from lkbench.vehicle.context import PlantContext
from lkbench.vehicle.footprint import load_footprint
from lkbench.vehicle.params import Perturbation, load_vehicle_params
from lkbench.vehicle.vehicle_file import resolve_vehicle_file

SCENARIO_DIR = scenario_dir()
"""Folder of the scenario files shipped with lkbench (names resolve here)."""

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class LineSpec(StrictModel):
    type: Literal["line"]
    length_m: Positive

    def build(self, start: RoadPoint) -> Segment:
        return Line(self.length_m, start)


class ArcSpec(StrictModel):
    """Circular arc; ``radius_m`` > 0 and ``turn`` gives the side of the centre."""

    type: Literal["arc"]
    length_m: Positive
    radius_m: Positive
    turn: Literal["left", "right"] = "left"

    def build(self, start: RoadPoint) -> Segment:
        return Arc(self.length_m, start, (1.0 if self.turn == "left" else -1.0) / self.radius_m)


class ClothoidSpec(StrictModel):
    """Curvature changes linearly along the segment (signed, left > 0) [1/m]."""

    type: Literal["clothoid"]
    length_m: Positive
    curvature_start_1_m: float
    curvature_end_1_m: float

    def build(self, start: RoadPoint) -> Segment:
        return Clothoid(self.length_m, start, self.curvature_start_1_m, self.curvature_end_1_m)


class ShiftSpec(StrictModel):
    """Lane shift by ``offset_m`` (left > 0) over ``length_m`` along the start heading."""

    type: Literal["shift"]
    length_m: Positive
    offset_m: float

    def build(self, start: RoadPoint) -> Segment:
        return Shift(self.length_m, start, self.offset_m)


SegmentSpec = Annotated[
    LineSpec | ArcSpec | ClothoidSpec | ShiftSpec, Field(discriminator="type")
]


class RoadSpec(StrictModel):
    """Centre line from the origin along +X, as chained segments."""

    start_x_m: float = 0.0
    start_y_m: float = 0.0
    start_heading_deg: float = 0.0
    segments: list[SegmentSpec] = Field(min_length=1)


class DoubleLaneChangeSpec(StrictModel):
    """ISO 3888-1 cone layout and path, generated from the vehicle's width
    (``lkbench.scenario.double_lane_change``); replaces ``[road]``."""

    lane_offset_m: Positive = 3.5
    """Section 3's right-hand cone line to the left of section 1's [m]."""
    approach_m: Positive = 50.0
    """Straight from the start to section 1 [m]."""
    exit_m: Positive = 50.0
    """Straight after section 5 [m]."""


class LaneStepSpec(StrictModel):
    """At ``time_s`` the target lane becomes the one ``offset_m`` to the left (< 0: right)."""

    time_s: NonNegative
    offset_m: float

    @model_validator(mode="after")
    def _non_zero(self) -> LaneStepSpec:
        if self.offset_m == 0.0:
            raise ValueError("offset_m must be non-zero")
        return self


class ControlSpec(StrictModel):
    """Settings shared by every controller and the steering actuator."""

    rate_hz: Positive = 100.0
    preview_distance_m: Positive = 20.0
    max_steer_deg: Positive = 30.0
    max_steer_rate_deg_s: Positive = 30.0


class NoiseSpec(StrictModel):
    """Uniform sensor noise on the measured pose: +-position_m on X and Y, +-yaw_deg on yaw."""

    position_m: NonNegative = 0.0
    yaw_deg: NonNegative = 0.0


MAX_ADDED_MASS_KG = 5000.0
"""Three times the sedan: beyond any payload (the multi-body car sits on its bump stops
from ~700 kg on and is refused at its settled start)."""
MAX_ADDED_MASS_OFFSET_M = 5.0
"""The added point mass stays within ~5 m of the CG: inside the outline of a car."""
MAX_STIFFNESS_SCALE = 5.0
"""Cornering stiffness varies with load, inflation and road by well under a factor 2; at
5 the single-track model at its 1 m/s minimum speed still integrates in 2 ms steps."""
AddedMassOffset = Annotated[
    float, Field(ge=-MAX_ADDED_MASS_OFFSET_M, le=MAX_ADDED_MASS_OFFSET_M)
]


class PerturbationSpec(StrictModel):
    """Model error of the simulated vehicle; controllers are designed on the nominal one.
    The bounds are physical (the constants above say why)."""

    added_mass_kg: Annotated[float, Field(ge=0, le=MAX_ADDED_MASS_KG)] = 0.0
    added_mass_x_m: AddedMassOffset = 0.0
    added_mass_y_m: AddedMassOffset = 0.0
    added_mass_z_m: AddedMassOffset = 0.0
    cornering_stiffness_scale: Annotated[float, Field(gt=0, le=MAX_STIFFNESS_SCALE)] = 1.0

    def to_perturbation(self) -> Perturbation:
        return Perturbation(
            added_mass=self.added_mass_kg,
            added_mass_position=(self.added_mass_x_m, self.added_mass_y_m, self.added_mass_z_m),
            cornering_stiffness_scale=self.cornering_stiffness_scale,
        )


class MetricsSpec(StrictModel):
    """Metric windows (see docs/metrics.md)."""

    settling_band_m: Positive = 0.07
    steady_from_m: NonNegative | None = None


class ScenarioSpec(StrictModel):
    """Schema of a scenario file."""

    name: str = Field(min_length=1)
    description: str = ""
    duration_s: Positive
    speed_m_s: Positive
    seed: Annotated[int, Field(ge=0)] = 0
    max_lane_offset_m: Positive = 10.0
    """A run whose CG gets farther than this from the target lane is stopped as diverged."""
    plant: str | None = None
    controller: str | None = None
    vehicle_file: str | None = None
    road: RoadSpec | None = None
    double_lane_change: DoubleLaneChangeSpec | None = None
    lane_step: LaneStepSpec | None = None
    control: ControlSpec = ControlSpec()
    noise: NoiseSpec = NoiseSpec()
    perturbation: PerturbationSpec = PerturbationSpec()
    metrics: MetricsSpec = MetricsSpec()
    plants: dict[str, dict[str, Any]] = Field(default_factory=dict)
    controllers: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _steps_fit(self) -> ScenarioSpec:
        if self.control.rate_hz * self.duration_s < 1.0:
            raise ValueError("duration_s is shorter than one control period")
        if (self.road is None) == (self.double_lane_change is None):
            raise ValueError("give exactly one of [road] and [double_lane_change]")
        if self.lane_step is not None and self.lane_step.time_s >= self.duration_s:
            raise ValueError(f"lane_step.time_s: must be less than duration_s = "
                             f"{self.duration_s:g} s (got {self.lane_step.time_s:g}): "
                             "the step would fall after the run")
        return self


class Scenario:
    """A validated scenario together with the file it came from."""

    def __init__(self, spec: ScenarioSpec, source: str, base_dir: Path) -> None:
        self.spec = spec
        self.source = source
        self.base_dir = base_dir

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def vehicle_file(self) -> Path:
        return resolve_vehicle_file(self.spec.vehicle_file, self.base_dir)

    @property
    def control_dt(self) -> float:
        return 1.0 / self.spec.control.rate_hz

    @cached_property
    def course(self) -> DoubleLaneChange | None:
        """The gated course of a ``[double_lane_change]`` scenario, else None."""
        dlc = self.spec.double_lane_change
        if dlc is None:
            return None
        width = load_footprint(self.vehicle_file).width
        return layout(width, dlc.lane_offset_m, dlc.approach_m, dlc.exit_m)

    def build_road(self) -> Road:
        if self.course is not None:
            return Road(chain(self.course.segments, RoadPoint(0.0, 0.0, 0.0, 0.0, 0.0)))
        road = self.spec.road
        assert road is not None  # the schema requires [road] or [double_lane_change]
        origin = RoadPoint(
            0.0, road.start_x_m, road.start_y_m, math.radians(road.start_heading_deg), 0.0
        )
        return Road(chain([seg.build for seg in road.segments], origin))

    def lane_reference(self) -> LaneReference:
        """The target lane: the road, shifted by the lane step from its time on."""
        step = self.spec.lane_step
        return LaneReference(self.build_road(), step.time_s if step else None,
                             step.offset_m if step else 0.0)

    def plant_context(self, plant: str) -> PlantContext:
        """What the plant named ``plant`` of a run of this scenario is built from."""
        return PlantContext(
            vehicle_file=self.vehicle_file,
            vehicle=load_vehicle_params(self.vehicle_file),
            perturbation=self.spec.perturbation.to_perturbation(),
            options=self.spec.plants.get(plant, {}),
            source=self.source,
        )

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario (defaults filled in), ready to be written as TOML."""
        return self.spec.model_dump(mode="json", exclude_none=True)


def resolve_named_file(name_or_path: str, folder: Path, kind: str, known: list[str]) -> Path:
    """A file given by name (``folder/<name>.toml``) or by path; else a one-line error."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    candidate = folder / f"{name_or_path}.toml"
    if candidate.exists():
        return candidate
    shown = ", ".join(known) or "none"
    raise LkbenchError(f"unknown {kind} {name_or_path!r} (known: {shown}; or give a path)")


def resolve_scenario_path(name_or_path: str) -> Path:
    """A scenario given by name (a file in ``scenarios/``) or by path."""
    return resolve_named_file(name_or_path, SCENARIO_DIR, "scenario", scenario_names())


CLOSED_LOOP_TABLES = ("road", "double_lane_change")
"""A scenario file has one of these tables; other files in ``scenarios/`` are studies."""


def scenario_names() -> list[str]:
    """The closed-loop scenarios in ``scenarios/`` (files with a road-defining table)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")
                  if any(table in read_toml(p) for table in CLOSED_LOOP_TABLES))


KeyPath = tuple[str, ...]
"""A key inside a TOML document, one part per table level."""

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def dotted(path: KeyPath) -> str:
    """The TOML spelling of a key path: parts joined by dots, quoted where needed."""
    return ".".join(p if _BARE_KEY.match(p) else json.dumps(p) for p in path)


def leaves(table: dict[str, Any], prefix: KeyPath = ()) -> dict[KeyPath, Any]:
    """Every non-table value of a nested table, by key path."""
    flat: dict[KeyPath, Any] = {}
    for key, value in table.items():
        path = (*prefix, key)
        if isinstance(value, dict) and value:
            flat.update(leaves(value, path))
        else:
            flat[path] = value
    return flat


def parse_override(text: str) -> tuple[KeyPath, Any]:
    """``key.sub=value`` (TOML key syntax, quoted parts allowed) -> (path, value).

    The value is read as TOML; if it is not valid TOML it is taken as a plain string.
    """
    key, sep, raw = text.partition("=")
    shown = text if len(text) <= 80 else text[:77] + "..."
    if not sep or not key.strip():
        raise ConfigError("--set", shown, "expected KEY.SUB=VALUE")
    for candidate in (f"{key} = {raw.strip()}", f"{key} = {json.dumps(raw.strip())}"):
        try:
            data = tomllib.loads(candidate)
        except tomllib.TOMLDecodeError:
            continue
        except RecursionError:
            data = None
        if data is None or nesting_depth(data) > MAX_DEPTH:
            raise ConfigError("--set", shown, f"nested deeper than {MAX_DEPTH} levels")
        parsed = leaves(data)
        if len(parsed) == 1:
            return next(iter(parsed.items()))
    raise ConfigError("--set", shown, "expected KEY.SUB=VALUE")


def assign(data: dict[str, Any], path: KeyPath, value: Any, source: str = "--set") -> None:
    """Set ``data[a][b][c] = value`` for the path (a, b, c), creating tables on the way."""
    node = data
    for part in path[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError(source, dotted(path), f"{part!r} is not a table")
        node = child
    node[path[-1]] = value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """A copy of ``data`` with every ``--set`` override applied."""
    result = copy.deepcopy(data)
    for text in overrides:
        path, value = parse_override(text)
        assign(result, path, value)
    return result


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario; every problem raises ConfigError."""
    path = resolve_scenario_path(name_or_path)
    data = apply_overrides(read_toml(path), overrides or [])
    source = str(path) + (" (with --set)" if overrides else "")
    return Scenario(validate(ScenarioSpec, data, source), source, path.parent)


def scenario_from_dict(data: dict[str, Any], source: str, base_dir: Path) -> Scenario:
    """Validate an in-memory scenario (used by sweeps and tests)."""
    return Scenario(validate(ScenarioSpec, data, source), source, base_dir)
