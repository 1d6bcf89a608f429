"""The plant and the controller of a run, behind guards: a failure of either is the run's.

``build_controller`` / ``build_plant`` build through the registry and wrap the result.
Every call into it (the factory, ``reset``, ``update``, ``step``) runs under
:class:`lkbench.user_code.guarded`: an exception, ``SystemExit`` or ``KeyboardInterrupt``
raised inside becomes ``RunFailed`` with a one-line reason; so does a return value of
the wrong kind: a command that is not a finite real number (None, a string, an array,
a complex number, NaN), a state that is not a ``VehicleState`` of real numbers. An
``LkbenchError`` (bad input, e.g. a plugin's ``ConfigError``) passes unchanged.
"""

from __future__ import annotations

import math
from dataclasses import fields
from numbers import Real
from operator import attrgetter
from typing import Any

from lkbench import registry
from lkbench.errors import RunFailed
from lkbench.interfaces import Measurement, Pose, VehicleState
from lkbench.registry import ControllerContext, PlantContext
from lkbench.scenario.config import MAX_PREVIEW_M
from lkbench.user_code import guarded, where

_STATE_FIELDS = tuple(f.name for f in fields(VehicleState) if f.name != "extra")
_state_values = attrgetter(*_STATE_FIELDS)


def _real(value: object) -> bool:
    """A real number, not a bool (a float first: the ABC check is slow)."""
    return type(value) is float or (isinstance(value, Real) and not isinstance(value, bool))


def _kind(value: object) -> str:
    return f"{value!r:.60}" if isinstance(value, (str, complex)) else type(value).__name__


class GuardedController:
    """A controller whose every call is guarded; ``update`` returns a finite float [rad]."""

    def __init__(self, name: str, inner: Any) -> None:
        self.name = name
        self.inner = inner
        self._update = f"controller {name!r}: update()"

    def reset(self) -> None:
        with guarded(f"controller {self.name!r}: reset()", RunFailed):
            self.inner.reset()

    def update(self, measurement: Measurement, dt: float) -> float:
        with guarded(self._update, RunFailed, measurement.time):
            command = self.inner.update(measurement, dt)
        if not _real(command):
            raise RunFailed(f"{where(self._update, measurement.time)} returned "
                            f"{_kind(command)}, not a real number [rad]")
        value = float(command)
        if not math.isfinite(value):
            raise RunFailed(f"{where(self._update, measurement.time)} returned {value}")
        return value

    def preview_distance(self) -> float | None:
        """The controller's own preview distance [m] (its optional ``preview_distance``
        attribute), or None when it has none (it then reads at the scenario's)."""
        what = f"controller {self.name!r}: preview_distance"
        with guarded(what, RunFailed):
            value = getattr(self.inner, "preview_distance", None)
        if value is None:
            return None
        if not _real(value) or not 0.0 <= value <= MAX_PREVIEW_M:
            raise RunFailed(f"{what} is {_kind(value)}, not a distance in [0, "
                            f"{MAX_PREVIEW_M:g}] m")
        return float(value)

    def tuning(self) -> dict[str, float]:
        """The controller's optional ``tuning`` attribute: parameter name -> value."""
        what = f"controller {self.name!r}: tuning"
        with guarded(what, RunFailed):
            items = dict(getattr(self.inner, "tuning", {}))
        for key, value in items.items():
            if not isinstance(key, str) or not _real(value):
                raise RunFailed(f"{what}: {key!r} = {_kind(value)} is not a name and a number")
        return {key: float(value) for key, value in items.items()}


class GuardedPlant:
    """A plant whose every call is guarded and whose states are checked for their type.

    Other attributes (e.g. ``qpos`` of the multi-body plant) are the plant's own.
    """

    def __init__(self, name: str, inner: Any) -> None:
        self.name = name
        self.inner = inner
        self._step = f"plant {name!r}: step()"

    def __getattr__(self, attribute: str) -> Any:
        return getattr(self.inner, attribute)

    def reset(self, pose: Pose, speed: float) -> VehicleState:
        what = f"plant {self.name!r}: reset()"
        with guarded(what, RunFailed):
            state = self.inner.reset(pose, speed)
        return _checked_state(state, what, finite=True)

    def step(self, delta: float, dt: float) -> VehicleState:
        with guarded(self._step, RunFailed):
            state = self.inner.step(delta, dt)
        return _checked_state(state, self._step, finite=False)


def _checked_state(state: object, what: str, finite: bool) -> VehicleState:
    """``state`` if it is a VehicleState of real numbers (and, with ``finite``, finite ones);
    non-finite states of ``step`` are left to the loop, which reports a divergence."""
    if not isinstance(state, VehicleState):
        raise RunFailed(f"{what} returned {_kind(state)}, not a VehicleState")
    if not finite and set(map(type, _state_values(state))) == {float}:
        return state  # the common case, checked in one pass
    for name in _STATE_FIELDS:
        value = getattr(state, name)
        if not _real(value):
            raise RunFailed(f"{what} returned {name} = {_kind(value)}, not a real number")
        if finite and not math.isfinite(value):
            raise RunFailed(f"{what} returned {name} = {value}")
    return state


def _built(factory: Any, context: object, kind: str, name: str, methods: tuple[str, ...]) -> Any:
    with guarded(f"{kind} {name!r}: building it", RunFailed):
        inner = factory(context)
    problem = registry.missing_methods(inner, kind, name, methods)
    if problem:
        raise RunFailed(problem)
    return inner


def build_controller(name: str, context: ControllerContext) -> GuardedController:
    """The controller ``name`` for ``context``, guarded. An unknown name or a plugin that
    does not import is bad input (``LkbenchError``); a factory that fails or builds no
    controller is the run's failure."""
    factory = registry.controller_factory(name)
    return GuardedController(name, _built(factory, context, "controller", name,
                                          registry.CONTROLLERS.methods))


def build_plant(name: str, context: PlantContext) -> GuardedPlant:
    """The plant ``name`` for ``context``, guarded (as :func:`build_controller`)."""
    factory = registry.plant_factory(name)
    return GuardedPlant(name, _built(factory, context, "plant", name, registry.PLANTS.methods))
