"""Name -> factory registries for plants and controllers.

A factory receives a context with everything it may need and returns an object that
implements the ``Plant`` or ``Controller`` protocol. Modules register themselves with
the decorators below; ``lkbench.builtins`` imports every built-in module once.
"""

from __future__ import annotations

import importlib
import math
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, TypeVar

from lkbench.errors import LkbenchError
from lkbench.interfaces import Controller, Plant, SteeringLimits
from lkbench.vehicle.params import Perturbation, VehicleParams

DEFAULT_STEERING = SteeringLimits(max_angle=math.radians(30.0), max_rate=math.radians(30.0))
"""30 deg and 30 deg/s: the scenario defaults of ``[control]`` max_steer_deg and
max_steer_rate_deg_s."""


@dataclass(frozen=True)
class ControllerContext:
    """Inputs of a controller design.

    ``vehicle`` is the *nominal* vehicle (controllers never see the perturbation);
    ``speed`` [m/s] the scenario speed; ``preview_distance`` L [m]; ``control_dt`` [s]
    the sample time of the controller; ``options`` the controller's own settings from
    the scenario's ``[controllers.<name>]`` table; ``source`` the file they came from
    (validate them with ``validate(Schema, options, source, "controllers.<name>")``);
    ``steering`` the limits of the steering actuator that acts on every command (the
    angle actually applied is reported back in ``Measurement.steer_applied``).
    """

    vehicle: VehicleParams
    speed: float
    preview_distance: float
    control_dt: float
    options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<options>"
    steering: SteeringLimits = DEFAULT_STEERING


@dataclass(frozen=True)
class PlantContext:
    """Inputs of a plant: the vehicle file, the perturbation and the plant's options.

    ``vehicle`` holds the nominal lumped parameters read from ``vehicle_file``;
    ``options`` the scenario's ``[plants.<name>]`` table and ``source`` its file.
    """

    vehicle_file: Path
    vehicle: VehicleParams
    perturbation: Perturbation
    options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<options>"


ControllerFactory = Callable[[ControllerContext], Controller]
PlantFactory = Callable[[PlantContext], Plant]
FactoryT = TypeVar("FactoryT")

CONTROLLERS: dict[str, ControllerFactory] = {}
PLANTS: dict[str, PlantFactory] = {}


def _register(table: dict[str, Any], name: str) -> Callable[[FactoryT], FactoryT]:
    def decorator(factory: FactoryT) -> FactoryT:
        if name in table:
            raise ValueError(f"{name!r} is registered twice")
        table[name] = factory
        return factory

    return decorator


def register_controller(name: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator: make a controller factory available under ``name``."""
    return _register(CONTROLLERS, name)


def register_plant(name: str) -> Callable[[PlantFactory], PlantFactory]:
    """Decorator: make a plant factory available under ``name``."""
    return _register(PLANTS, name)


def _lookup(table: Mapping[str, Any], kind: str, name: str) -> Any:
    try:
        return table[name]
    except KeyError:
        known = ", ".join(sorted(table)) or "none"
        raise LkbenchError(f"unknown {kind} {name!r} (known: {known})") from None


def controller_factory(name: str) -> ControllerFactory:
    """The factory registered as ``name``, or a plugin given as ``module:attribute``.

    A plugin attribute is any callable that takes a ``ControllerContext`` and returns a
    ``Controller`` (a class whose ``__init__`` takes the context qualifies).
    """
    if ":" in name:
        return load_plugin(name)
    return _lookup(CONTROLLERS, "controller", name)


def load_plugin(spec: str) -> ControllerFactory:
    """Import ``module:attribute``; errors name the plugin and what is missing.

    Like ``python -m``, the current directory is searched first.
    """
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise LkbenchError(f"controller plugin {spec!r}: expected MODULE:ATTRIBUTE")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise LkbenchError(f"controller plugin {spec!r}: cannot import {module_name!r} "
                           f"({exc})") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise LkbenchError(f"controller plugin {spec!r}: {module_name!r} has no callable "
                           f"{attribute!r}")
    return factory


def unknown_plant(name: str) -> str | None:
    """The one-line reason ``name`` is not a registered plant, or None if it is one."""
    if name in PLANTS:
        return None
    return f"unknown plant {name!r} (known: {', '.join(sorted(PLANTS))})"


def unknown_controller(name: str) -> str | None:
    """The one-line reason ``name`` is not a controller (registered, or a plugin that
    imports), or None if it is one."""
    if is_known_controller(name):
        return None
    return f"unknown controller {name!r} (known: {', '.join(sorted(CONTROLLERS))})"


def is_known_controller(name: str) -> bool:
    """Registered, or a plugin that imports."""
    if ":" not in name:
        return name in CONTROLLERS
    load_plugin(name)
    return True


def register_entry_points() -> None:
    """Register the controllers that installed packages declare in ``lkbench.controllers``."""
    for entry in entry_points(group="lkbench.controllers"):
        if entry.name not in CONTROLLERS:
            CONTROLLERS[entry.name] = entry.load()


def plant_factory(name: str) -> PlantFactory:
    return _lookup(PLANTS, "plant", name)
