"""A controller that records what it is told, for the tests of the controller interface."""

from __future__ import annotations

from typing import ClassVar

from lkbench.control.context import ControllerContext
from lkbench.interfaces import Measurement


class Recorder:
    """Commands a road-wheel angle alternating every 0.5 s (at 100 Hz) between
    +-``amplitude`` [rad] (far beyond
    the rate limit) and records each measurement with the command returned after it."""

    contexts: ClassVar[list[ControllerContext]] = []
    log: ClassVar[list[tuple[Measurement, float]]] = []

    def __init__(self, context: ControllerContext) -> None:
        Recorder.contexts.append(context)
        self.amplitude = float(context.options.get("amplitude", 0.2))
        self._k = 0

    def reset(self) -> None:
        self._k = 0

    def update(self, measurement: Measurement, dt: float) -> float:
        command = self.amplitude if (self._k // 50) % 2 == 0 else -self.amplitude
        self._k += 1
        Recorder.log.append((measurement, command))
        return command
