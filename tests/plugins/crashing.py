"""Controllers that misbehave on purpose, for the fault-tolerance tests."""

from __future__ import annotations

import os
from pathlib import Path

from lkbench.control.context import ControllerContext
from lkbench.control.cubic import CubicCurveController


class CrashOnce(CubicCurveController):
    """The cubic law, but the first process to build it dies (``marker`` records that)."""

    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context.vehicle.wheelbase)
        marker = Path(context.options["marker"])
        if not marker.exists():
            marker.write_text("crashed")
            os._exit(17)


class AlwaysCrash(CubicCurveController):
    """Kills every process that builds it."""

    def __init__(self, context: ControllerContext) -> None:
        os._exit(17)


class Diverge(CubicCurveController):
    """Steers the wrong way: the car leaves the lane."""

    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context.vehicle.wheelbase)

    def update(self, measurement, dt):
        return -super().update(measurement, dt)
