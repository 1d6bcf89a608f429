"""The small protocols every plant and controller implements, and the data they exchange.

Frames: ISO 8855. Global (earth-fixed) axes X, Y on the road plane, Z up; vehicle axes
x forward, y left, z up, origin at the vehicle's centre of gravity (CG). Angles in rad,
positive counter-clockwise seen from above.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable


@dataclass(frozen=True)
class Pose:
    """Planar pose of the CG in the global frame: X, Y [m], yaw [rad]."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class VehicleState:
    """What a plant reports after a step.

    x, y [m] and yaw [rad] locate the CG in the global frame; vx, vy [m/s] are the CG
    velocity in vehicle axes; yaw_rate [rad/s]; ay [m/s^2] is the lateral acceleration
    of the CG in vehicle axes (includes the centripetal part vx*yaw_rate); steer [rad]
    is the mean road-wheel angle. ``extra`` holds plant-specific signals (for the
    multi-body plant: per-wheel loads, road-wheel angles, loop closure error), each a
    float with its unit in the name.
    """

    time: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    yaw_rate: float
    ay: float
    steer: float
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.yaw)


@dataclass(frozen=True)
class SteeringLimits:
    """Limits of the steering actuator on the mean road-wheel angle.

    ``max_angle`` [rad]: the applied angle stays within +-max_angle; ``max_rate``
    [rad/s]: it changes by at most max_rate per second.
    """

    max_angle: float
    max_rate: float


@dataclass(frozen=True)
class Measurement:
    """Sensor readings handed to a controller at one control instant.

    All offsets are of the lane *relative to the vehicle*, in vehicle axes, positive
    when the lane lies to the left (so a positive reading asks for a left turn):

    - ``lateral_offset_cg`` [m]: look-down offset of the lane centre at the CG;
    - ``yaw_error_cg`` [rad]: lane heading at the CG's foot on the lane minus vehicle
      yaw (for controllers that use the heading error at the vehicle, e.g. Stanley, LQR);
    - ``preview_offset`` Y_e [m]: lane offset at the preview point, the point a
      distance ``preview_distance`` L ahead of the CG on the vehicle x axis;
    - ``preview_yaw_error`` psi_e [rad]: lane heading at the preview point minus
      vehicle yaw;
    - ``target_heading`` beta_e [rad]: angle from the vehicle x axis to the line from
      the CG to the lane point at the preview point;
    - ``preview_curvature`` [1/m]: lane curvature at the preview point (for
      feed-forward controllers; the paper's controllers do not use it);
    - ``speed`` [m/s]: longitudinal speed of the vehicle;
    - ``steer_applied`` [rad]: the road-wheel angle command actually applied over the
      last control period, i.e. the controller's previous command after the steering
      limits (``SteeringLimits``) acted on it; 0 at the first instant of a run. For
      anti-windup; controllers may ignore it.
    """

    time: float
    lateral_offset_cg: float
    yaw_error_cg: float
    preview_offset: float
    preview_yaw_error: float
    target_heading: float
    preview_curvature: float
    preview_distance: float
    speed: float
    steer_applied: float = 0.0


@runtime_checkable
class Plant(Protocol):
    """A vehicle model driven by a road-wheel steering angle at constant speed."""

    def reset(self, pose: Pose, speed: float) -> VehicleState:
        """Place the vehicle at ``pose`` rolling straight at ``speed`` [m/s]."""
        ...

    def step(self, delta: float, dt: float) -> VehicleState:
        """Hold road-wheel angle ``delta`` [rad] for ``dt`` [s] and return the new state."""
        ...


@runtime_checkable
class Controller(Protocol):
    """A lateral controller: measurements in, road-wheel angle command out.

    Two attributes are optional (the loop reads them once, after building the controller;
    a controller without them works as before):

    - ``preview_distance`` [m]: the controller's own preview distance L; the sensors then
      measure the look-ahead readings at it instead of at the scenario's
      ``control.preview_distance_m``;
    - ``tuning``: a mapping of parameter name (unit in the name) to number, the settings
      the controller runs with, reported with the run (``lkbench leaderboard`` lists them).
    """

    def reset(self) -> None:
        """Clear internal state before a run."""
        ...

    def update(self, measurement: Measurement, dt: float) -> float:
        """Return the road-wheel angle command [rad] for the next ``dt`` [s]."""
        ...
