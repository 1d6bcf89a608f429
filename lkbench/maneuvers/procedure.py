"""Manoeuvre files: a test procedure, its settings and the vehicle models it runs on.

A manoeuvre file lives in ``scenarios/maneuvers/`` (or anywhere, given by path); its
``procedure`` key names the test. Every procedure writes, into its output directory,
``summary.json`` (the procedure's metrics per model), one CSV per run and a figure; the
directory is written atomically.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import pandas as pd
from pydantic import Field, model_validator

from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.interfaces import VehicleState
from lkbench.maneuvers.open_loop import (
    ModelSpec,
    PlantOptions,
    SteeringProfile,
    simulate_open_loop,
    with_plant_options,
)
from lkbench.outputs import check_replaceable, write_directory_atomically
from lkbench.registry import PlantContext, plant_factory, unknown_plant
from lkbench.results import write_json
from lkbench.scenario.names import MANEUVER_DIR, maneuver_names, resolve_named_file
from lkbench.validation import StrictModel, read_toml, validate
from lkbench.vehicle.params import Perturbation, load_vehicle_params
from lkbench.vehicle.vehicle_file import resolve_vehicle_file

Positive = Annotated[float, Field(gt=0)]
BOTH_PLANTS = (
    ModelSpec(label="multibody", plant="multibody"),
    ModelSpec(label="single_track", plant="single_track"),
)
Direction = Literal["left", "right"]
"""An initial steer (or a turn) to the left (counter-clockwise) or to the right."""
DIRECTIONS: tuple[Direction, ...] = ("left", "right")


class ProcedureSpec(StrictModel):
    """Keys every manoeuvre file has; each procedure adds its own."""

    name: str = Field(min_length=1)
    description: str = ""
    procedure: str
    vehicle_file: str | None = None
    models: list[ModelSpec] = Field(default_factory=lambda: list(BOTH_PLANTS), min_length=1)

    @model_validator(mode="after")
    def _unique_labels(self) -> ProcedureSpec:
        labels = [m.label for m in self.models]
        if len(set(labels)) != len(labels):
            raise ValueError("model labels must be unique")
        return self

    def plant_option_sets(self, index: int, model: ModelSpec) -> list[tuple[str, dict[str, Any]]]:
        """(key in the file, options) of every plant that the runs of ``model`` (the
        ``index``-th model) build; a procedure that adds options says so here."""
        return [(f"models.{index}.options", dict(model.options))]


def _check_plants(spec: ProcedureSpec, source: str) -> None:
    """Every model names a registered plant (before anything runs)."""
    for index, model in enumerate(spec.models):
        problem = unknown_plant(model.plant)
        if problem:
            raise ConfigError(source, f"models.{index}.plant", problem)


class OpenLoopSpec(ProcedureSpec):
    """Keys of the open-loop procedures: test speed, sampling, steer start, directions."""

    speed_m_s: Positive = 80.0 / 3.6
    sample_time_s: Positive = 0.01
    steer_start_s: Annotated[float, Field(ge=0)] = 0.5
    directions: list[Direction] = Field(default_factory=lambda: list(DIRECTIONS), min_length=1)
    """Initial steer to the left (counter-clockwise, > 0) and/or to the right."""


@contextmanager
def failure_context(where: str) -> Iterator[None]:
    """Prefix a failure inside the block with ``where`` (file, model, direction ...); bad
    configuration (``ConfigError``) already names its file and key and passes as it is."""
    try:
        yield
    except ConfigError:
        raise
    except LkbenchError as failure:  # a failed run, a plant refusing its inputs, a design
        kind = RunFailed if isinstance(failure, RunFailed) else LkbenchError
        raise kind(f"{where}: {failure}") from None


def direction_sign(direction: str) -> float:
    """+1 for "left" (an initial steer or a turn to the left), -1 for "right"."""
    return 1.0 if direction == "left" else -1.0


@dataclass(frozen=True)
class Maneuver:
    """A validated manoeuvre file."""

    spec: Any
    path: Path

    @property
    def vehicle_file(self) -> Path:
        return resolve_vehicle_file(self.spec.vehicle_file, self.path.parent)


def run_open_loop(
    maneuver: Maneuver, model: ModelSpec, profile: SteeringProfile, duration: float,
    stop_when: Callable[[VehicleState], bool] | None = None,
) -> pd.DataFrame:
    """One open-loop run of an ``OpenLoopSpec`` manoeuvre: its vehicle, test speed and
    sampling, ``profile`` for ``duration`` [s] (``open_loop.simulate_open_loop``)."""
    spec: OpenLoopSpec = maneuver.spec
    return simulate_open_loop(model, maneuver.vehicle_file, spec.speed_m_s, profile, duration,
                              spec.sample_time_s, str(maneuver.path), stop_when)


ProcedureRun = Callable[[Maneuver, ModelSpec, Path], dict[str, Any]]
"""Runs one model, writes its CSVs and figure into the folder, returns its summary."""


@dataclass(frozen=True)
class Procedure:
    schema: type[ProcedureSpec]
    run: ProcedureRun


PROCEDURES: dict[str, Procedure] = {}


def register_procedure(name: str, schema: type[ProcedureSpec], run: ProcedureRun) -> None:
    PROCEDURES[name] = Procedure(schema, run)


def load_maneuver(name_or_path: str) -> Maneuver:
    """The validated manoeuvre file given by name or path."""
    import lkbench.maneuvers.catalogue  # noqa: F401  (registers the procedures)

    path = resolve_named_file(name_or_path, MANEUVER_DIR, "manoeuvre", maneuver_names())
    data = read_toml(path)
    kind = data.get("procedure")
    if kind not in PROCEDURES:
        known = ", ".join(sorted(PROCEDURES))
        message = "required key is missing" if kind is None else f"unknown procedure {kind!r}"
        raise ConfigError(str(path), "procedure", f"{message} (known: {known})")
    spec = validate(PROCEDURES[kind].schema, data, str(path))
    _check_plants(spec, str(path))
    return Maneuver(spec, path)


def select_models(maneuver: Maneuver, plants: list[str] | None) -> list[ModelSpec]:
    """The file's models, restricted to ``plants`` if given."""
    models = maneuver.spec.models
    if not plants:
        return list(models)
    chosen = [m for m in models if m.plant in plants]
    missing = sorted(set(plants) - {m.plant for m in chosen})
    if missing:
        have = ", ".join(sorted({m.plant for m in models}))
        raise LkbenchError(f"{maneuver.path}: no model on plant {missing[0]!r} (models on: {have})")
    return chosen


def check_model_options(maneuver: Maneuver, models: list[ModelSpec]) -> None:
    """Build each model's plant once, so that a bad option fails before anything runs,
    named by its key in the manoeuvre file (a plant's build is cached: no time is lost)."""
    vehicle = load_vehicle_params(maneuver.vehicle_file)
    for index, model in enumerate(maneuver.spec.models):
        if model not in models:
            continue
        for where, options in maneuver.spec.plant_option_sets(index, model):
            context = PlantContext(maneuver.vehicle_file, vehicle, Perturbation(), options,
                                   str(maneuver.path))
            try:
                plant_factory(model.plant)(context)
            except ConfigError as error:
                key = error.key.replace(f"plants.{model.plant}", where, 1)
                raise ConfigError(error.source, key, error.message) from None


def run_maneuver(
    name_or_path: str, out_dir: Path, plants: list[str] | None = None,
    plant_options: PlantOptions | None = None,
) -> dict[str, Any]:
    """Run every (selected) model; write ``out_dir`` atomically; return the summary.
    ``plant_options`` add to the models' options, by plant."""
    maneuver = load_maneuver(name_or_path)
    models = with_plant_options(select_models(maneuver, plants), plant_options or {})
    check_model_options(maneuver, models)
    check_replaceable(out_dir)
    summary: dict[str, Any] = {"maneuver": maneuver.spec.name,
                               "procedure": maneuver.spec.procedure, "models": {}}

    def fill(folder: Path) -> None:
        for model in models:
            with failure_context(f"{maneuver.path}: {model.label}"):
                summary["models"][model.label] = PROCEDURES[maneuver.spec.procedure].run(
                    maneuver, model, folder)
        write_json(folder / "summary.json", summary)

    write_directory_atomically(out_dir, fill)
    return summary


def flat_metrics(summary: Mapping[str, Any]) -> dict[str, dict[str, float | None]]:
    """model label -> {metric: value} with nested groups joined by '.' (for tables)."""

    def flatten(prefix: str, value: Any, into: dict[str, float | None]) -> None:
        if isinstance(value, Mapping):
            for key, inner in value.items():
                flatten(f"{prefix}.{key}" if prefix else str(key), inner, into)
        elif value is None or isinstance(value, (int, float)):
            into[prefix] = value

    result: dict[str, dict[str, float | None]] = {}
    for label, values in summary["models"].items():
        result[label] = {}
        flatten("", values, result[label])
    return result
