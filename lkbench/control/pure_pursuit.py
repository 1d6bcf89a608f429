"""Pure-pursuit controller (Coulter 1992), referenced to the CG.

The vehicle steers onto the circular arc, tangent to its x axis at the CG, that passes
through the lane point at the preview point: with alpha the angle to that point
(``target_heading`` beta_e) and l_d its distance, the arc curvature is 2 sin(alpha)/l_d
and the kinematic road-wheel angle delta = atan(2 l sin(alpha) / l_d). The classic law
is referenced to the rear axle; referencing the CG, as the paper's sensors do, adds a
small steady-state offset on curves (docs/controllers.md). The look-ahead is the
controller's own, l = u T_p (``preview_time_s``, default 0.5 s;
``lkbench.control.preview``), not the scenario's L.
"""

from __future__ import annotations

import math

from pydantic import Field

from lkbench.control.context import ControllerContext
from lkbench.control.preview import preview_distance
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate


class PurePursuitOptions(StrictModel):
    """Look-ahead time T_p [s]: the look-ahead distance is u T_p."""

    preview_time_s: float = Field(default=0.5, gt=0, le=5.0)


def pure_pursuit_steering(target_heading: float, distance: float, wheelbase: float) -> float:
    """Road-wheel angle [rad] for a target at bearing ``target_heading`` [rad], ``distance`` [m]."""
    return math.atan(2.0 * wheelbase * math.sin(target_heading) / distance)


class PurePursuitController:
    """Implements ``Controller``; looks ahead at ``preview_distance`` [m] = u T_p."""

    def __init__(self, wheelbase: float, speed: float, options: PurePursuitOptions) -> None:
        self.wheelbase = wheelbase
        self.preview_distance = preview_distance(speed, options.preview_time_s)
        self.tuning = options.model_dump()

    def reset(self) -> None:
        """Stateless."""

    def update(self, measurement: Measurement, dt: float) -> float:
        L, offset = measurement.preview_distance, measurement.preview_offset
        return pure_pursuit_steering(measurement.target_heading, math.hypot(L, offset),
                                     self.wheelbase)


def make_pure_pursuit(context: ControllerContext) -> PurePursuitController:
    options = validate(PurePursuitOptions, context.options, context.source,
                       "controllers.pure_pursuit")
    return PurePursuitController(context.vehicle.wheelbase, context.speed, options)
