"""What a controller is built from (``ControllerContext``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from lkbench.interfaces import SteeringLimits
from lkbench.vehicle.params import VehicleParams

DEFAULT_STEERING = SteeringLimits(max_angle=math.radians(30.0), max_rate=math.radians(30.0))
"""30 deg and 30 deg/s: the scenario defaults of ``[control]`` max_steer_deg and
max_steer_rate_deg_s."""


@dataclass(frozen=True)
class ControllerContext:
    """Inputs of a controller design.

    ``vehicle`` is the *nominal* vehicle (controllers never see the perturbation);
    ``speed`` [m/s] the scenario speed; ``preview_distance`` L [m] the scenario's (a
    controller with a preview of its own ignores it: ``Controller``); ``control_dt`` [s]
    the sample time of the controller; ``options`` the controller's own settings from
    the scenario's ``[controllers.<name>]`` table; ``source`` the file they came from
    (validate them with ``validate(Schema, options, source, "controllers.<name>")``);
    ``steering`` the limits of the steering actuator that acts on every command (the
    angle actually applied is reported back in ``Measurement.steer_applied``).
    """

    vehicle: VehicleParams
    speed: float
    preview_distance: float
    control_dt: float
    options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<options>"
    steering: SteeringLimits = DEFAULT_STEERING
