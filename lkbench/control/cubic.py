"""Cubic-curve look-ahead controller, paper Eqs. (17)-(18).

The vehicle follows the cubic y = A_t x^3 + B_t x^2 (vehicle axes, origin at the CG)
that leaves the CG tangent to the vehicle x axis and reaches the preview point (L, Y_e)
with slope tan(psi_e):

    A_t = (L tan psi_e - 2 Y_e) / L^3,   B_t = (3 Y_e - L tan psi_e) / L^2,

and the kinematic (no-slip) steering angle for the curvature 2 B_t at the origin is
delta = atan(2 l B_t), with l the wheelbase.
"""

from __future__ import annotations

import math

from lkbench.control.context import ControllerContext
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate


def cubic_coefficients(preview_offset: float, yaw_error: float, L: float) -> tuple[float, float]:
    """(A_t [1/m^2], B_t [1/m]) of the cubic through (L, Y_e) with end slope tan(psi_e)."""
    t = math.tan(yaw_error)
    return (L * t - 2.0 * preview_offset) / L**3, (3.0 * preview_offset - L * t) / L**2


def cubic_steering(preview_offset: float, yaw_error: float, L: float, wheelbase: float) -> float:
    """Road-wheel angle [rad] of Eq. (18): atan(2 l B_t)."""
    _, b_t = cubic_coefficients(preview_offset, yaw_error, L)
    return math.atan(2.0 * wheelbase * b_t)


class CubicOptions(StrictModel):
    """The cubic-curve controller has no tuning beyond the shared preview distance."""


class CubicCurveController:
    """Static look-ahead law; implements ``Controller``."""

    def __init__(self, wheelbase: float) -> None:
        self.wheelbase = wheelbase

    def reset(self) -> None:
        """Stateless."""

    def update(self, measurement: Measurement, dt: float) -> float:
        return cubic_steering(
            measurement.preview_offset,
            measurement.preview_yaw_error,
            measurement.preview_distance,
            self.wheelbase,
        )


def make_cubic(context: ControllerContext) -> CubicCurveController:
    validate(CubicOptions, context.options, context.source, "controllers.cubic")
    return CubicCurveController(context.vehicle.wheelbase)
