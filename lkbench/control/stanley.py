"""Stanley controller (Hoffmann et al. 2007, the DARPA Grand Challenge steering law).

delta = psi + atan(k e / (k_soft + u)), with psi the lane heading minus vehicle yaw and
e the lane's lateral offset at the front axle, both "lane relative to vehicle" (left >
0). The front-axle offset is reconstructed from the look-down readings at the CG:
e = y_cg + a tan(psi_cg), exact on a straight lane. It reads no preview (its look-ahead
is the front axle, a ahead of the CG): its ``preview_distance`` is 0, whatever the
scenario's L.
"""

from __future__ import annotations

import math

from pydantic import Field

from lkbench.control.context import ControllerContext
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate


class StanleyOptions(StrictModel):
    """Cross-track gain k [1/s] and softening speed k_soft [m/s]."""

    gain_1_s: float = Field(default=0.7, gt=0)
    softening_speed_m_s: float = Field(default=1.0, ge=0)


class StanleyController:
    """Implements ``Controller``; ``preview_distance`` is 0 (it reads no look-ahead)."""

    def __init__(self, cg_to_front_axle: float, options: StanleyOptions) -> None:
        self.a = cg_to_front_axle
        self.gain = options.gain_1_s
        self.softening = options.softening_speed_m_s
        self.preview_distance = 0.0  # no look-ahead signal: the sensors read at the CG
        self.tuning = options.model_dump()

    def reset(self) -> None:
        """Stateless."""

    def update(self, measurement: Measurement, dt: float) -> float:
        psi = measurement.yaw_error_cg
        front_offset = measurement.lateral_offset_cg + self.a * math.tan(psi)
        return psi + math.atan(self.gain * front_offset / (self.softening + measurement.speed))


def make_stanley(context: ControllerContext) -> StanleyController:
    options = validate(StanleyOptions, context.options, context.source, "controllers.stanley")
    return StanleyController(context.vehicle.a, options)
