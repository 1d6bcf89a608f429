"""Controllers and plants that fail in every way a plugin can, for tests/test_hardening_plugins.py.

Each controller steers like the cubic law until ``FAIL_AT_S`` [s] of the run, then
misbehaves (so the failure is in the middle of a run, not at its start).
"""

from __future__ import annotations

import signal
import sys
import time

import numpy as np

from lkbench.control.cubic import CubicCurveController
from lkbench.interfaces import VehicleState
from lkbench.registry import ControllerContext, PlantContext
from lkbench.vehicle.single_track import make_single_track

FAIL_AT_S = 0.5


class _Late(CubicCurveController):
    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context.vehicle.wheelbase)

    def update(self, measurement, dt):
        command = super().update(measurement, dt)
        return self.fail(command) if measurement.time >= FAIL_AT_S else command

    def fail(self, command: float) -> object:
        raise NotImplementedError


def _returning(value: object) -> type[_Late]:
    return type("Returns", (_Late,), {"fail": lambda self, command: value})


def _raising(exc: BaseException) -> type[_Late]:
    def fail(self, command):
        raise exc

    return type("Raises", (_Late,), {"fail": fail})


Raises = _raising(ZeroDivisionError("float division by zero\nsecond line"))
ExitsZero = _raising(SystemExit(0))
ExitsThree = _raising(SystemExit(3))
Interrupts = _raising(KeyboardInterrupt())
ReturnsNone = _returning(None)
ReturnsString = _returning("0.01")
ReturnsArray = _returning(np.array([0.01]))
ReturnsComplex = _returning(0.01 + 0.0j)
ReturnsNaN = _returning(float("nan"))
ReturnsBool = _returning(True)


class ReturnsNumpyFloat(_Late):
    """Returns the cubic law's command as a numpy float32: a real number, accepted."""

    def fail(self, command: float) -> object:
        return np.float32(command)


class ResetExits(_Late):
    def reset(self):
        sys.exit("reset says goodbye")


def failing_factory(context: ControllerContext):
    """A factory (not a class) that fails while building."""
    raise RuntimeError("no design for you")


class _NoReset:
    def update(self, measurement, dt):
        return 0.0


def factory_without_reset(context: ControllerContext):
    """A factory whose controller lacks reset(): found when it is built."""
    return _NoReset()


class Slow(CubicCurveController):
    """The cubic law, 20 ms per call: a run long enough to be interrupted."""

    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context.vehicle.wheelbase)

    def update(self, measurement, dt):
        time.sleep(0.02)
        return super().update(measurement, dt)


class SignalsItself(CubicCurveController):
    """Sends SIGINT to its own process from inside update(): a real Ctrl-C, delivered
    while the plugin runs."""

    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context.vehicle.wheelbase)

    def update(self, measurement, dt):
        if measurement.time >= FAIL_AT_S:
            signal.raise_signal(signal.SIGINT)
        return super().update(measurement, dt)


class _StepFails:
    """The single-track plant, whose step() fails from ``FAIL_AT_S`` on as ``fail`` says."""

    def __init__(self, inner, fail) -> None:
        self.inner, self.fail = inner, fail

    def reset(self, pose, speed) -> VehicleState:
        return self.inner.reset(pose, speed)

    def step(self, delta, dt):
        state = self.inner.step(delta, dt)
        return self.fail(state) if state.time >= FAIL_AT_S else state


def plant_step_raises(context: PlantContext) -> _StepFails:
    def fail(state):
        raise SystemExit(0)

    return _StepFails(make_single_track(context), fail)


def plant_step_returns_none(context: PlantContext) -> _StepFails:
    return _StepFails(make_single_track(context), lambda state: None)


def plant_step_returns_complex_yaw(context: PlantContext) -> _StepFails:
    from dataclasses import replace

    return _StepFails(make_single_track(context), lambda state: replace(state, yaw=1j))
