"""What a controller is built from (``ControllerContext``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from lkbench.vehicle.params import VehicleParams


@dataclass(frozen=True)
class ControllerContext:
    """Inputs of a controller design.

    ``vehicle`` is the *nominal* vehicle (controllers never see the perturbation);
    ``speed`` [m/s] the scenario speed; ``preview_distance`` L [m]; ``control_dt`` [s]
    the sample time of the controller; ``options`` the controller's own settings from
    the scenario's ``[controllers.<name>]`` table; ``source`` the file they came from
    (validate them with ``validate(Schema, options, source, "controllers.<name>")``).
    """

    vehicle: VehicleParams
    speed: float
    preview_distance: float
    control_dt: float
    options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<options>"
