"""Sweep files: a base scenario, grids over any scenario key, controllers and seeds.

A sweep file (TOML, ``scenarios/sweeps/``)::

    name = "mass"
    scenario = "circle_300"                # name in scenarios/ or a path beside this file
    controllers = ["cubic"]                # optional; default: every registered controller
    plant = "single_track"                 # optional; default: the most faithful plant
    seeds = [0]                            # optional
    save_timeseries = false                # keep each run's time series (for figures)
    [set]                                  # fixed overrides of the base scenario
    "noise.position_m" = 0.0
    [[grid]]                               # one table = the product of its lists
    "perturbation.added_mass_kg" = [0.0, 100.0, 200.0]
    [[grid]]                               # several tables = the union of their products
    "perturbation.cornering_stiffness_scale" = [0.8, 1.2]

Keys may be quoted dotted keys or nested tables; both mean the same scenario key (see
``scenario_keys``). Every point is validated like a scenario file before anything runs.
A sweep has at most ``MAX_RUNS`` runs (docs/limits.md), counted before it is expanded;
a seed, a controller or a grid value listed twice, two points that make the same run,
and ``seed`` or ``controller`` as a grid or ``set`` key (``seeds`` and ``controllers``
are the sweep's own keys) are errors.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator

from lkbench.errors import ConfigError, LkbenchError
from lkbench.outputs import Name
from lkbench.registry import check_option_tables
from lkbench.scenario.config import (
    KeyPath,
    Scenario,
    Seed,
    assign,
    dotted,
    leaves,
    parse_override,
    resolve_scenario_path,
    scenario_from_dict,
)
from lkbench.scenario.names import SWEEP_DIR, resolve_named_file, sweep_names
from lkbench.validation import StrictModel, read_toml, tomllib, validate

MAX_RUNS = 100_000
"""Most runs in one sweep: points x controllers x seeds (docs/limits.md)."""
OWN_KEYS = {"seed": "seeds", "controller": "controllers"}
"""Scenario keys that a sweep sets through keys of its own (the run's seed, controller)."""


class SweepSpec(StrictModel):
    """Schema of a sweep file (values of ``set`` and ``grid`` are checked per point)."""

    name: Name
    """Names the sweep's output folder ``sweeps/<name>/``."""
    description: str = ""
    scenario: str = Field(min_length=1)
    plant: str | None = None
    controllers: list[str] | None = Field(default=None, min_length=1)
    save_timeseries: bool = False
    seeds: list[Seed] = Field(default_factory=lambda: [0], min_length=1)
    set: dict[str, Any] = Field(default_factory=dict)
    grid: list[dict[str, Any]] = Field(default_factory=lambda: [dict[str, Any]()], min_length=1)

    @field_validator("controllers", "seeds")
    @classmethod
    def _once_each(cls, values: list[Any] | None) -> list[Any] | None:
        twice = _listed_twice(values or [])
        if twice is not None:
            raise ValueError(f"{twice!r} is listed twice")
        return values


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: a grid point, a controller, a seed; ``run_id`` names it."""

    run_id: str
    point_index: int
    point: dict[str, Any]
    controller: str
    plant: str | None
    seed: int
    scenario_data: dict[str, Any]
    source: str
    base_dir: str
    timeseries_file: str | None = None
    """Where to keep the run's time series (parquet), if its sweep asks for it."""


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file expanded into its runs."""

    spec: SweepSpec
    source: str
    points: list[dict[str, Any]]
    runs: list[SweepRun]

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def grid_keys(self) -> list[str]:
        keys: list[str] = []
        for point in self.points:
            keys += [k for k in point if k not in keys]
        return keys


def scenario_keys(table: dict[str, Any]) -> dict[str, Any]:
    """Leaves of a ``set`` or ``grid`` table by the TOML spelling of their scenario key.

    A top-level key written as one quoted string ("noise.yaw_deg") is read as a dotted
    key; a key part that itself contains dots (a plugin controller's name) is reached
    by nesting tables instead: ``[set.controllers."pkg.module:Class"]``.
    """
    flat: dict[str, Any] = {}
    for path, value in leaves(table).items():
        if len(path) == 1:
            path = _key_path(path[0])
        flat[dotted(path)] = value
    return flat


@functools.lru_cache(maxsize=1024)
def _key_path(key: str) -> KeyPath:
    """The key path of a TOML key spelling (inverse of ``dotted``); else the key itself."""
    try:
        return next(iter(leaves(tomllib.loads(f"{key} = 0"))))
    except (tomllib.TOMLDecodeError, RecursionError):  # not a key, or absurdly deep
        return (key,)


def _check_own_keys(keys: list[str], where: str, source: str) -> None:
    for key in keys:
        if key in OWN_KEYS:
            raise ConfigError(source, f"{where}.{key}", f"set the run's {key} with the sweep's "
                              f"own key {OWN_KEYS[key]} = [...]")


def _listed_twice(values: list[Any]) -> Any:
    """The first value that occurs again in ``values`` (compared as JSON), else None."""
    seen: set[str] = set()
    for value in values:
        key = json.dumps(value, sort_keys=True, default=str)
        if key in seen:
            return value
        seen.add(key)
    return None


def grid_points(grid: list[dict[str, Any]], source: str, runs_per_point: int = 1
                ) -> list[dict[str, Any]]:
    """The union over grid tables of the Cartesian product of each table's value lists.

    A point maps the TOML spelling of each key (``dotted``) to its value. The number of
    runs (points x ``runs_per_point``) is checked against ``MAX_RUNS`` before any point
    is made; a value listed twice in one list is an error.
    """
    tables = [scenario_keys(table) for table in grid]
    for i, flat in enumerate(tables):
        _check_own_keys(list(flat), f"grid.{i}", source)
        for key, values in flat.items():
            if not isinstance(values, list) or not values:
                raise ConfigError(source, f"grid.{i}.{key}", "must be a non-empty list of values")
            twice = _listed_twice(values)
            if twice is not None:
                raise ConfigError(source, f"grid.{i}.{key}", f"{twice!r} is listed twice")
    count = sum(math.prod(len(values) for values in flat.values()) for flat in tables)
    if count * runs_per_point > MAX_RUNS:
        raise ConfigError(source, "grid", f"{count} points x {runs_per_point} runs each "
                          f"(controllers x seeds) make {count * runs_per_point} runs; at most "
                          f"{MAX_RUNS:,} in one sweep (split it into several sweeps)")
    return [dict(zip(flat, combo, strict=True))
            for flat in tables for combo in itertools.product(*flat.values())]


def run_id(scenario: Scenario, controller: str, plant: str | None, seed: int) -> str:
    """A stable name of a run: a hash of everything that determines its result."""
    payload = {"scenario": scenario.to_dict(), "controller": controller, "plant": plant,
               "seed": seed}
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()
    return digest[:16]


def resolve_sweep_path(name_or_path: str) -> Path:
    """A sweep given by name (a file in ``scenarios/sweeps/``) or by path."""
    return resolve_named_file(name_or_path, SWEEP_DIR, "sweep", sweep_names())


def load_sweep(
    name_or_path: str, default_controllers: list[str], overrides: list[str] | None = None
) -> Sweep:
    """Read and validate a sweep file and every point of it.

    ``overrides`` ("key.sub=value", as ``--set``) are applied to every run, after the
    file's own ``set`` table.
    """
    path = resolve_sweep_path(name_or_path)
    source = str(path)
    spec = validate(SweepSpec, read_toml(path), source)
    return expand_sweep(spec, source, path.parent, default_controllers, overrides)


def expand_sweep(
    spec: SweepSpec,
    source: str,
    base_dir: Path,
    default_controllers: list[str],
    overrides: list[str] | None = None,
) -> Sweep:
    """Every run of a validated sweep; ``base_dir`` is where a relative scenario path starts."""
    scenario_path = base_dir / spec.scenario
    if not (scenario_path.suffix == ".toml" and scenario_path.exists()):
        scenario_path = _scenario_path(spec.scenario, source)
    base = read_toml(scenario_path)
    fixed = scenario_keys(spec.set)
    _check_own_keys(list(fixed), "set", source)
    for text in overrides or []:
        path, value = parse_override(text)
        _check_own_keys([dotted(path)], "--set", "--set")
        fixed[dotted(path)] = value
    controllers = spec.controllers or default_controllers
    points = grid_points(spec.grid, source, len(controllers) * len(spec.seeds))
    runs: list[SweepRun] = []
    made: dict[str, int] = {}
    for index, point in enumerate(points):
        data = copy.deepcopy(base)
        for key, value in {**fixed, **point}.items():
            assign(data, _key_path(key), value, source)
        scenario = _validate_point(data, str(scenario_path), scenario_path.parent, source,
                                   fixed, point)
        check_option_tables(scenario)
        for controller in controllers:
            for seed in spec.seeds:
                identity = run_id(scenario, controller, spec.plant, seed)
                if identity in made:
                    raise ConfigError(source, "grid", f"points {made[identity]} "
                                      f"({_shown(points[made[identity]])}) and {index} "
                                      f"({_shown(point)}) make the same runs; list each once")
                made[identity] = index
                runs.append(SweepRun(
                    run_id=identity, point_index=index, point=point, controller=controller,
                    plant=spec.plant, seed=seed, scenario_data=data, source=str(scenario_path),
                    base_dir=str(scenario_path.parent),
                ))  # fmt: skip
    return Sweep(spec, source, points, runs)


def _shown(point: dict[str, Any]) -> str:
    return ", ".join(f"{key} = {value!r}" for key, value in point.items()) or "the base scenario"


def _scenario_path(name: str, source: str) -> Path:
    try:
        return resolve_scenario_path(name)
    except LkbenchError as exc:
        raise ConfigError(source, "scenario", str(exc)) from None


def _validate_point(
    data: dict[str, Any],
    scenario_source: str,
    base_dir: Path,
    sweep_source: str,
    fixed: dict[str, Any],
    point: dict[str, Any],
) -> Scenario:
    try:
        return scenario_from_dict(data, scenario_source, base_dir)
    except ConfigError as exc:
        for table, values in (("grid", point), ("set", fixed)):
            if exc.key in values:
                raise ConfigError(sweep_source, f"{table}.{exc.key}", exc.message) from None
        raise
