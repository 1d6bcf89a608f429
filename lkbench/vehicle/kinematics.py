"""The lateral acceleration every plant reports: the CG's, averaged over a control period.

An acceleration read at one instant of a multi-body model (``qacc`` of the chassis at the
last physics step) carries the vibration of the chassis point: a one-sample spike of
19.8 m/s² was measured in a run whose true peak was a few m/s². What a vehicle test
measures, and what the metrics mean, is the acceleration of the vehicle as a whole, so
``VehicleState.ay`` of the built-in plants is built from the period means

    abar_k = e_y(psi_mid) . (v_k - v_(k-1)) / dt_k,

the change of the CG's horizontal velocity over the control period k of length dt_k (global
frame), projected on the vehicle y axis (ISO 8855, left) at the period's mean yaw psi_mid.
A period mean belongs to the period's midpoint; the value reported at the period's end is
the line through the last two means, extended by half a period:

    a_y,k = abar_k + (abar_k - abar_(k-1)) dt_k / (dt_k + dt_(k-1)),

so the signal is not half a period late (a mean alone delays an ISO 7401 response time by
5 ms at 100 Hz). In a steady turn a_y = vx r (1 - (r dt)^2 / 24): the instantaneous value to
1e-6 at 100 Hz for yaw rates up to 0.5 rad/s. At a plant's reset the car rolls straight:
a_y = 0, and abar = 0 before the first period. tests/test_lateral_acceleration.py checks
it against the second difference of the logged CG positions on both plants.
"""

from __future__ import annotations

import math

from lkbench.interfaces import VehicleState


def horizontal_velocity(vx: float, vy: float, yaw: float) -> tuple[float, float]:
    """Global-frame (x, y) velocity [m/s] of vehicle-axes velocity (``vx``, ``vy``) at ``yaw``
    [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * vx - s * vy, s * vx + c * vy


def period_lateral_acceleration(
    before: VehicleState, vx: float, vy: float, yaw: float, dt: float
) -> float:
    """Mean lateral acceleration [m/s^2] of the CG over the period ``dt`` [s] that ended
    with the CG velocity (``vx``, ``vy``) [m/s] (vehicle axes) at ``yaw`` [rad] and began
    at the state ``before`` (module docstring)."""
    x0, y0 = horizontal_velocity(before.vx, before.vy, before.yaw)
    x1, y1 = horizontal_velocity(vx, vy, yaw)
    turn = math.remainder(yaw - before.yaw, math.tau)
    mid = before.yaw + 0.5 * turn
    return (-math.sin(mid) * (x1 - x0) + math.cos(mid) * (y1 - y0)) / dt


class LateralAcceleration:
    """The reported a_y of one plant run (module docstring): keeps the last period mean."""

    def __init__(self) -> None:
        self._mean = 0.0
        self._period = 0.0

    def update(self, before: VehicleState | None, vx: float, vy: float, yaw: float,
               dt: float) -> float:
        """a_y [m/s^2] at the end of the period ``dt`` [s] that began at ``before`` and ended
        with CG velocity (``vx``, ``vy``) [m/s] (vehicle axes) at ``yaw`` [rad]; ``before``
        None starts a run (a reset: 0, the car rolls straight)."""
        if before is None:
            self._mean, self._period = 0.0, 0.0
            return 0.0
        mean = period_lateral_acceleration(before, vx, vy, yaw, dt)
        previous, span = self._mean, dt + (self._period or dt)
        self._mean, self._period = mean, dt
        return mean + (mean - previous) * dt / span
