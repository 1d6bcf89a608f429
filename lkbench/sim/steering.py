"""Steering actuator limits applied to every controller's command."""

from __future__ import annotations


class SteeringLimiter:
    """Saturates the road-wheel angle to +-max_angle [rad] and its rate to +-max_rate [rad/s]."""

    def __init__(self, max_angle: float, max_rate: float) -> None:
        self.max_angle = max_angle
        self.max_rate = max_rate
        self._last = 0.0

    def reset(self, angle: float = 0.0) -> None:
        self._last = angle

    def apply(self, command: float, dt: float) -> float:
        step = self.max_rate * dt
        rate_limited = min(max(command, self._last - step), self._last + step)
        self._last = min(max(rate_limited, -self.max_angle), self.max_angle)
        return self._last
