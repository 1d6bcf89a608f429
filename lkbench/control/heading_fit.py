"""A low-gain heading law fitted to the paper's heading-angle column (not H∞).

delta = k beta_e / (1 + s/omega): the target heading beta_e (the angle from the vehicle
x axis to the lane point at the preview point, vehicle axes, ISO 8855, left > 0) through
a proportional gain k [rad/rad] and a first-order lag of bandwidth omega [rad/s]. It has
no integral action, so on a curve it keeps the beta_e that its steady steering angle
needs; the paper's own H∞ weights (Eq. 24) integrate beta_e instead (docs/results.md).

The defaults are fitted to two numbers of the paper's heading column (Tables 3-4):
k to the nominal circle offset |y_e mean| 0.2332 m, then omega to the delta STD
0.0574 deg under +-1 deg yaw noise (``python -m examples.heading_paper_fit``). It is a
reference for which law the paper's numbers behave like, not the paper's design.
"""

from __future__ import annotations

import math

from pydantic import Field

from lkbench.control.context import ControllerContext
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate

NAME = "heading_paper_fit"


class HeadingPaperFitOptions(StrictModel):
    """Gain k [rad/rad] on beta_e and bandwidth omega [rad/s] of the lag behind it."""

    gain: float = Field(default=0.298, gt=0)
    lag_rad_s: float = Field(default=20.6, gt=0)


class HeadingPaperFitController:
    """Implements ``Controller``: the lag discretised with its matched pole exp(−ω·dt)
    and unit DC gain, the current reading passing through (1 − exp(−ω·dt))."""

    def __init__(self, options: HeadingPaperFitOptions) -> None:
        self.gain = options.gain
        self.lag = options.lag_rad_s
        self.delta = 0.0

    def reset(self) -> None:
        """Filter state back to a straight wheel."""
        self.delta = 0.0

    def update(self, measurement: Measurement, dt: float) -> float:
        pole = math.exp(-self.lag * dt)
        self.delta = pole * self.delta + (1.0 - pole) * self.gain * measurement.target_heading
        return self.delta


def make_heading_paper_fit(context: ControllerContext) -> HeadingPaperFitController:
    options = validate(HeadingPaperFitOptions, context.options, context.source,
                       f"controllers.{NAME}")
    return HeadingPaperFitController(options)
