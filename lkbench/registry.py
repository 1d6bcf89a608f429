"""Name -> factory registries for plants and controllers.

A factory receives a context (``ControllerContext`` or ``PlantContext``) and returns an
object that implements the ``Controller`` or ``Plant`` protocol. The built-in ones are
listed here by module path and imported only when a run asks for them, so the closed
loop imports no plant or controller that it does not run. Installed packages add their
own through the entry-point groups ``lkbench.controllers`` and ``lkbench.plants``;
a notebook or script adds one with :func:`register_controller` / :func:`register_plant`
(registering a name again warns and replaces, so a re-run cell works).
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import warnings
from collections.abc import Callable, Iterator, Mapping
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from lkbench.errors import ConfigError, LkbenchError
from lkbench.interfaces import Controller, Plant
from lkbench.user_code import guarded

if TYPE_CHECKING:  # imported on first use (``__getattr__``): listing names stays cheap
    from lkbench.control.context import ControllerContext
    from lkbench.scenario.config import Scenario
    from lkbench.vehicle.context import PlantContext

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_TITLES",
    "PLANTS",
    "PLANT_PREFERENCE",
    "PLUGINS_ENV",
    "ControllerContext",
    "ControllerFactory",
    "PlantContext",
    "PlantFactory",
    "check_option_tables",
    "check_plugin_allowed",
    "controller_factory",
    "default_plant",
    "display_name",
    "is_plugin",
    "load_plugin",
    "missing_methods",
    "plant_factory",
    "register_controller",
    "register_plant",
    "unknown_controller",
    "unknown_plant",
]

ControllerFactory = Callable[["ControllerContext"], Controller]
PlantFactory = Callable[["PlantContext"], Plant]
FactoryT = TypeVar("FactoryT", bound=Callable[..., Any])

_CONTROLLER_METHODS = ("reset", "update")
_PLANT_METHODS = ("reset", "step")

PLANT_PREFERENCE = ("multibody", "single_track")
"""Most faithful first: the default plant is the first one available."""

CONTROLLER_TITLES = {
    "cubic": "Cubic curve",
    "heading_hinf": "Heading angle",
    "heading_paper_fit": "Heading, fit to paper (not H∞)",
    "proposed_hinf": "Proposed",
    "lqr": "LQR",
    "pure_pursuit": "Pure pursuit",
    "stanley": "Stanley",
}
"""Display names of the built-in controllers (the paper's names for its three)."""


def display_name(controller: str) -> str:
    """The name tables and figures show for ``controller`` (a plugin: its own name)."""
    return CONTROLLER_TITLES.get(controller, controller)


class RegistryWarning(UserWarning):
    """A name was registered again; the new factory replaces the old one."""


class Registry(Mapping[str, FactoryT], Generic[FactoryT]):
    """Names -> factories; built-ins and entry points are imported on first use.

    Iterating lists the names without importing any factory.
    """

    def __init__(self, kind: str, group: str, builtins: Mapping[str, str],
                 methods: tuple[str, ...]) -> None:
        self.kind = kind
        self.methods = methods
        self._group = group
        self._lazy: dict[str, str] = dict(builtins)
        self._loaded: dict[str, FactoryT] = {}
        self._entry_points_read = False

    def register(self, name: str, factory: FactoryT) -> None:
        """Make ``factory`` available as ``name``; a different factory already there is
        replaced with a :class:`RegistryWarning`."""
        self._read_entry_points()
        previous = self._loaded.get(name)
        if (name in self._lazy or previous is not None) and previous is not factory:
            warnings.warn(f"{self.kind} {name!r} was registered already; the new factory "
                          "replaces it", RegistryWarning, stacklevel=3)
        self._lazy.pop(name, None)
        self._loaded[name] = factory

    def unregister(self, name: str) -> None:
        """Remove ``name`` (a factory registered in this session, or a built-in)."""
        self._read_entry_points()
        self._lazy.pop(name, None)
        self._loaded.pop(name, None)

    def __getitem__(self, name: str) -> FactoryT:
        self._read_entry_points()
        if name not in self._loaded:
            if name not in self._lazy:
                raise KeyError(name)
            self._loaded[name] = _import_attribute(self._lazy.pop(name), self.kind)
        return self._loaded[name]

    def __iter__(self) -> Iterator[str]:
        self._read_entry_points()
        return iter(sorted({*self._lazy, *self._loaded}))

    def __len__(self) -> int:
        return len(list(iter(self)))

    def __contains__(self, name: object) -> bool:
        self._read_entry_points()
        return name in self._lazy or name in self._loaded

    def lookup(self, name: str) -> FactoryT:
        """The factory of ``name``; an unknown name is a one-line ``LkbenchError``."""
        try:
            return self[name]
        except KeyError:
            known = ", ".join(self) or "none"
            raise LkbenchError(f"unknown {self.kind} {name!r} (known: {known})") from None

    def _read_entry_points(self) -> None:
        if self._entry_points_read:
            return
        self._entry_points_read = True
        for entry in entry_points(group=self._group):
            if entry.name not in self._lazy and entry.name not in self._loaded:
                self._lazy[entry.name] = entry.value


CONTROLLERS: Registry[ControllerFactory] = Registry(
    "controller",
    "lkbench.controllers",
    {
        "cubic": "lkbench.control.cubic:make_cubic",
        "heading_hinf": "lkbench.control.hinf:make_heading_hinf",
        "heading_paper_fit": "lkbench.control.heading_fit:make_heading_paper_fit",
        "lqr": "lkbench.control.lqr:make_lqr",
        "proposed_hinf": "lkbench.control.hinf:make_proposed_hinf",
        "pure_pursuit": "lkbench.control.pure_pursuit:make_pure_pursuit",
        "stanley": "lkbench.control.stanley:make_stanley",
    },
    _CONTROLLER_METHODS,
)
PLANTS: Registry[PlantFactory] = Registry(
    "plant",
    "lkbench.plants",
    {
        "commonroad_mb": "lkbench.vehicle.commonroad:make_commonroad_mb",
        "multibody": "lkbench.vehicle.multibody:make_multibody",
        "single_track": "lkbench.vehicle.single_track:make_single_track",
    },
    _PLANT_METHODS,
)


def register_controller(name: str) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator: make a controller factory available under ``name``."""

    def decorator(factory: ControllerFactory) -> ControllerFactory:
        CONTROLLERS.register(name, factory)
        return factory

    return decorator


def register_plant(name: str) -> Callable[[PlantFactory], PlantFactory]:
    """Decorator: make a plant factory available under ``name``."""

    def decorator(factory: PlantFactory) -> PlantFactory:
        PLANTS.register(name, factory)
        return factory

    return decorator


def default_plant() -> str:
    """The most faithful plant that is available."""
    for name in PLANT_PREFERENCE:
        if name in PLANTS:
            return name
    raise LkbenchError("no plant is registered")


def controller_factory(name: str) -> ControllerFactory:
    """The factory registered as ``name``, or a plugin given as ``module:attribute``.

    A plugin attribute is any callable that takes a ``ControllerContext`` and returns a
    ``Controller`` (a class whose ``__init__`` takes the context qualifies).
    """
    if ":" in name:
        return load_plugin(name)
    return CONTROLLERS.lookup(name)


def plant_factory(name: str) -> PlantFactory:
    """The factory registered as plant ``name``."""
    return PLANTS.lookup(name)


PLUGINS_ENV = "LKBENCH_ALLOW_PLUGINS"
"""Set to 1 to let files (scenario, sweep, manoeuvre) name plugin code (``--allow-plugins``)."""
_PLUGIN = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*$")


def is_plugin(name: str) -> bool:
    """A controller given as ``module:attribute`` (code to import), not by a registered name."""
    return ":" in name


def check_plugin_allowed(name: str, source: str, key: str, allowed: bool = False) -> None:
    """Refuse a plugin named by a file unless the user opted in.

    Code named in a data file is imported only with ``allowed`` (``--allow-plugins``,
    ``allow_plugins=True``) or the environment variable ``LKBENCH_ALLOW_PLUGINS=1``;
    a registered name (built in, entry point, :func:`register_controller`) needs neither.
    """
    if is_plugin(name) and not (allowed or os.environ.get(PLUGINS_ENV) == "1"):
        raise ConfigError(source, key, f"{name!r} names code to import; lkbench imports code "
                          f"named in a file only with --allow-plugins (or {PLUGINS_ENV}=1)")


def load_plugin(spec: str) -> ControllerFactory:
    """Import ``module:attribute``; errors name the plugin and what is missing.

    The module is found on ``sys.path`` as it is (an installed package, or PYTHONPATH);
    lkbench does not add the current directory. A class is checked for the
    ``Controller`` methods here, before any run.
    """
    factory: ControllerFactory = _import_attribute(spec, "controller plugin")
    if inspect.isclass(factory):
        _check_methods(factory, "controller", spec, _CONTROLLER_METHODS)
    return factory


def unknown_plant(name: str) -> str | None:
    """The one-line reason ``name`` is not a registered plant, or None if it is one."""
    if name in PLANTS:
        return None
    return f"unknown plant {name!r} (known: {', '.join(PLANTS)})"


def unknown_controller(name: str, import_plugin: bool = True) -> str | None:
    """The one-line reason ``name`` is not a controller, or None if it is one: a registered
    name, or a plugin ``module:attribute`` that imports (with ``import_plugin``; else one
    that is spelled as one: a sweep imports its plugins in its runs, not before)."""
    if not is_plugin(name):
        if name in CONTROLLERS:
            return None
        return f"unknown controller {name!r} (known: {', '.join(CONTROLLERS)})"
    if import_plugin:
        load_plugin(name)
    elif not _PLUGIN.match(name):
        return f"controller plugin {name!r}: expected MODULE:ATTRIBUTE"
    return None


def check_option_tables(scenario: Scenario) -> None:
    """Every ``[plants.NAME]`` and ``[controllers.NAME]`` table of ``scenario`` names a
    registered plant or controller, or a plugin ``module:attribute`` (not imported here);
    else a ConfigError naming the table, so that a misspelt name is not silently unused."""
    from lkbench.scenario.config import dotted

    for kind, tables, registry in (("plant", scenario.spec.plants, PLANTS),
                                   ("controller", scenario.spec.controllers, CONTROLLERS)):
        for name in tables:
            module, colon, attribute = name.partition(":")
            plugin = kind == "controller" and colon and module and attribute
            if not plugin and name not in registry:
                raise ConfigError(scenario.source, dotted((f"{kind}s", name)),
                                  f"options of an unknown {kind} (known: {', '.join(registry)}"
                                  + (", or a plugin MODULE:ATTRIBUTE)" if kind == "controller"
                                     else ")"))


def _import_attribute(spec: str, kind: str) -> Any:
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise LkbenchError(f"{kind} {spec!r}: expected MODULE:ATTRIBUTE")
    with guarded(f"{kind} {spec!r}: cannot import {module_name!r}: it"):
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name is None or not f"{module_name}.".startswith(f"{exc.name}."):
                raise  # the module is there; something it imports is not
            raise LkbenchError(
                f"{kind} {spec!r}: cannot import {module_name!r}: no module {exc.name!r} on "
                "the Python path (lkbench does not look in the current directory: install "
                "the module or set PYTHONPATH)") from None
    with guarded(f"{kind} {spec!r}: reading {attribute!r}"):
        factory = getattr(module, attribute, None)
    if not callable(factory):
        raise LkbenchError(f"{kind} {spec!r}: {module_name!r} has no callable {attribute!r}")
    return factory


def missing_methods(obj: object, kind: str, name: str, methods: tuple[str, ...]) -> str | None:
    """The one-line reason ``obj`` lacks one of ``methods``, or None if it has them all."""
    missing = [m for m in methods if not callable(getattr(obj, m, None))]
    if not missing:
        return None
    needed = ", ".join(f"{m}()" for m in methods)
    absent = ", ".join(f"{m}()" for m in missing)
    return f"{kind} {name!r} has no method {absent} (a {kind} needs {needed})"


def _check_methods(obj: object, kind: str, name: str, methods: tuple[str, ...]) -> None:
    problem = missing_methods(obj, kind, name, methods)
    if problem:
        raise LkbenchError(problem)



_CONTEXTS = {"ControllerContext": "lkbench.control.context",
             "PlantContext": "lkbench.vehicle.context"}


def __getattr__(name: str) -> Any:
    """The contexts a factory receives, imported on first use (they pull in the vehicle
    model), so that importing the registry to list names does not."""
    if name in _CONTEXTS:
        return getattr(importlib.import_module(_CONTEXTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
