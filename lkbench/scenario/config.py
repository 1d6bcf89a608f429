"""Scenario files: schema, loading, ``--set`` overrides and conversion to run objects.

A scenario is a TOML file (the shipped ones: ``scenarios/``; see README). Validation is
strict: unknown keys, wrong types, non-finite numbers and out-of-range values are errors
that name the file and the dotted key. Every bound below is justified in ``docs/limits.md``.
"""

from __future__ import annotations

import copy
import json
import math
import re
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

import tomli_w
from pydantic import Field, model_validator

from lkbench.errors import ConfigError, LkbenchError
from lkbench.outputs import Name
from lkbench.scenario.double_lane_change import DoubleLaneChange, layout
from lkbench.scenario.names import SCENARIO_DIR, resolve_named_file, scenario_names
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

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]

# Bounds of the scenario schema (docs/limits.md says why each is where it is).
MAX_DURATION_S = 3600.0
MIN_RATE_HZ, MAX_RATE_HZ = 1.0, 10_000.0
MAX_CONTROL_PERIODS = 1_000_000
"""duration_s * rate_hz: rows of the time series."""
MIN_SPEED_M_S, MAX_SPEED_M_S = 1.0, 70.0
MIN_PREVIEW_M, MAX_PREVIEW_M = 1.0, 200.0
MAX_STEER_DEG = 45.0
MAX_STEER_RATE_DEG_S = 1000.0
MAX_POSITION_NOISE_M = 10.0
MAX_YAW_NOISE_DEG = 180.0
MAX_LANE_OFFSET_M = 100.0
"""Bound of max_lane_offset_m and of every lateral offset (lane shift, lane step, ISO 3888-1)."""
MAX_ROAD_LENGTH_M = 100_000.0
"""Bound of the sum of the segment lengths (and of each length)."""
MIN_RADIUS_M = 1.0
MAX_CURVATURE_1_M = 1.0 / MIN_RADIUS_M
MAX_START_POSITION_M = 10_000.0
MAX_HEADING_DEG = 360.0
MAX_SEED = 2**63 - 1
"""Seeds are stored as 64-bit integers (records, tables)."""

Length = Annotated[float, Field(gt=0, le=MAX_ROAD_LENGTH_M)]
Offset = Annotated[float, Field(ge=-MAX_LANE_OFFSET_M, le=MAX_LANE_OFFSET_M)]
Curvature = Annotated[float, Field(ge=-MAX_CURVATURE_1_M, le=MAX_CURVATURE_1_M)]
Seed = Annotated[int, Field(ge=0, le=MAX_SEED)]


class LineSpec(StrictModel):
    type: Literal["line"]
    length_m: Length

    def build(self, start: RoadPoint) -> Segment:
        return Line(self.length_m, start)


class ArcSpec(StrictModel):
    """Circular arc; ``radius_m`` > 0 and ``turn`` gives the side of the centre."""

    type: Literal["arc"]
    length_m: Length
    radius_m: Annotated[float, Field(ge=MIN_RADIUS_M)]
    turn: Literal["left", "right"] = "left"

    def build(self, start: RoadPoint) -> Segment:
        return Arc(self.length_m, start, (1.0 if self.turn == "left" else -1.0) / self.radius_m)


class ClothoidSpec(StrictModel):
    """Curvature changes linearly along the segment (signed, left > 0) [1/m]."""

    type: Literal["clothoid"]
    length_m: Length
    curvature_start_1_m: Curvature
    curvature_end_1_m: Curvature

    def build(self, start: RoadPoint) -> Segment:
        return Clothoid(self.length_m, start, self.curvature_start_1_m, self.curvature_end_1_m)


class ShiftSpec(StrictModel):
    """Lane shift by ``offset_m`` (left > 0) over ``length_m`` along the start heading."""

    type: Literal["shift"]
    length_m: Length
    offset_m: Offset

    def build(self, start: RoadPoint) -> Segment:
        return Shift(self.length_m, start, self.offset_m)


SegmentSpec = Annotated[
    LineSpec | ArcSpec | ClothoidSpec | ShiftSpec, Field(discriminator="type")
]


class RoadSpec(StrictModel):
    """Centre line from the origin along +X, as chained segments."""

    start_x_m: Annotated[float, Field(ge=-MAX_START_POSITION_M, le=MAX_START_POSITION_M)] = 0.0
    start_y_m: Annotated[float, Field(ge=-MAX_START_POSITION_M, le=MAX_START_POSITION_M)] = 0.0
    start_heading_deg: Annotated[float, Field(ge=-MAX_HEADING_DEG, le=MAX_HEADING_DEG)] = 0.0
    segments: list[SegmentSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _length(self) -> RoadSpec:
        total = sum(segment.length_m for segment in self.segments)
        if total > MAX_ROAD_LENGTH_M:
            raise ValueError(f"the segments are {total:g} m long in all; at most "
                             f"{MAX_ROAD_LENGTH_M:g} m")
        return self


class DoubleLaneChangeSpec(StrictModel):
    """ISO 3888-1 cone layout and path, generated from the vehicle's width
    (``lkbench.scenario.double_lane_change``); replaces ``[road]``."""

    lane_offset_m: Annotated[float, Field(gt=0, le=MAX_LANE_OFFSET_M)] = 3.5
    """Section 3's right-hand cone line to the left of section 1's [m]."""
    approach_m: Length = 50.0
    """Straight from the start to section 1 [m]."""
    exit_m: Length = 50.0
    """Straight after section 5 [m]."""


class LaneStepSpec(StrictModel):
    """At ``time_s`` the target lane becomes the one ``offset_m`` to the left (< 0: right)."""

    time_s: NonNegative
    offset_m: Offset

    @model_validator(mode="after")
    def _non_zero(self) -> LaneStepSpec:
        if self.offset_m == 0.0:
            raise ValueError("offset_m must be non-zero")
        return self


class ControlSpec(StrictModel):
    """Settings shared by every controller and the steering actuator."""

    rate_hz: Annotated[float, Field(ge=MIN_RATE_HZ, le=MAX_RATE_HZ)] = 100.0
    preview_distance_m: Annotated[float, Field(ge=MIN_PREVIEW_M, le=MAX_PREVIEW_M)] = 20.0
    max_steer_deg: Annotated[float, Field(gt=0, le=MAX_STEER_DEG)] = 30.0
    max_steer_rate_deg_s: Annotated[float, Field(gt=0, le=MAX_STEER_RATE_DEG_S)] = 30.0


class NoiseSpec(StrictModel):
    """Uniform sensor noise on the measured pose: +-position_m on X and Y, +-yaw_deg on yaw."""

    position_m: Annotated[float, Field(ge=0, le=MAX_POSITION_NOISE_M)] = 0.0
    yaw_deg: Annotated[float, Field(ge=0, le=MAX_YAW_NOISE_DEG)] = 0.0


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
    """Metric windows and readings (see docs/metrics.md)."""

    settling_band_m: Positive = 0.07
    steady_from_m: NonNegative | None = None
    y_e_max: Literal["overshoot", "tracking_error"] | None = None
    """Reading of y_e max: the CG's overshoot past the new lane, or its largest distance
    from the target lane after the event; default: overshoot on a lane change, else the
    largest distance."""
    t_s: Literal["settle", "reach"] = "settle"
    """Reading of t_s: until the CG stays within the band (settle) or first enters it
    (reach, lane changes only)."""


LANE_CHANGE_READINGS = ("overshoot", "reach")
"""Metric readings defined only relative to the new lane of a lane change."""


class ScenarioSpec(StrictModel):
    """Schema of a scenario file."""

    name: Name
    """Names the run's output folder (``lkbench.outputs.Name``)."""
    description: str = ""
    duration_s: Annotated[float, Field(gt=0, le=MAX_DURATION_S)]
    speed_m_s: Annotated[float, Field(ge=MIN_SPEED_M_S, le=MAX_SPEED_M_S)]
    seed: Seed = 0
    max_lane_offset_m: Annotated[float, Field(gt=0, le=MAX_LANE_OFFSET_M)] = 10.0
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
        periods = self.control.rate_hz * self.duration_s
        if periods < 1.0:
            raise ValueError("duration_s is shorter than one control period")
        if periods > MAX_CONTROL_PERIODS:
            raise ValueError(f"duration_s * control.rate_hz is {periods:.6g} control periods; "
                             f"at most {MAX_CONTROL_PERIODS:,} (rows of the time series)")
        if (self.road is None) == (self.double_lane_change is None):
            raise ValueError("give exactly one of [road] and [double_lane_change]")
        if self.lane_step is not None and self.lane_step.time_s >= self.duration_s:
            raise ValueError(f"lane_step.time_s: must be less than duration_s = "
                             f"{self.duration_s:g} s (got {self.lane_step.time_s:g}): "
                             "the step would fall after the run")
        return self

    @model_validator(mode="after")
    def _readings_apply(self) -> ScenarioSpec:
        metrics = self.metrics
        is_lane_change = self.lane_step is not None or self.road_shift_index is not None
        for key, reading in (("y_e_max", metrics.y_e_max), ("t_s", metrics.t_s)):
            if reading in LANE_CHANGE_READINGS and not is_lane_change:
                raise ValueError(f"metrics.{key}: {reading!r} needs a lane change: a "
                                 "[lane_step] or a [road] with exactly one shift segment")
        return self

    @property
    def road_shift_index(self) -> int | None:
        """The index of the road's only shift segment, which is then the scenario's lane
        change (when there is no ``[lane_step]``); None if there is not exactly one."""
        if self.road is None or self.lane_step is not None:
            return None
        shifts = [i for i, seg in enumerate(self.road.segments) if isinstance(seg, ShiftSpec)]
        return shifts[0] if len(shifts) == 1 else None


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


def check_seed(seed: int | None, where: str = "--seed") -> int | None:
    """``seed`` if it is None or a valid seed (0 ... ``MAX_SEED``); else a one-line error."""
    if seed is not None and not 0 <= seed <= MAX_SEED:
        raise LkbenchError(f"{where}: must be between 0 and {MAX_SEED} (got {seed})")
    return seed


def resolve_scenario_path(name_or_path: str) -> Path:
    """A scenario given by name (a file in ``scenarios/``) or by path."""
    return resolve_named_file(name_or_path, SCENARIO_DIR, "scenario", scenario_names())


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


def override_strings(overrides: Mapping[str, Any] | None) -> list[str]:
    """``{"a.b": 1.0}`` -> ``["a.b = 1.0"]`` (values written as TOML, read back by --set)."""
    strings = []
    for key, value in (overrides or {}).items():
        text = tomli_w.dumps({"value": value}).partition("=")[2].strip()
        strings.append(f"{key}={text}")
    return strings


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario; every problem raises ConfigError."""
    path = resolve_scenario_path(name_or_path)
    data = apply_overrides(read_toml(path), overrides or [])
    source = str(path) + (" (with --set)" if overrides else "")
    return Scenario(validate(ScenarioSpec, data, source), source, path.parent)


def scenario_from_dict(data: dict[str, Any], source: str, base_dir: Path) -> Scenario:
    """Validate an in-memory scenario (used by sweeps and tests)."""
    return Scenario(validate(ScenarioSpec, data, source), source, base_dir)
