"""What a plant is built from (``PlantContext``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lkbench.vehicle.params import Perturbation, VehicleParams


@dataclass(frozen=True)
class PlantContext:
    """Inputs of a plant: the vehicle file, the perturbation and the plant's options.

    ``vehicle`` holds the nominal lumped parameters read from ``vehicle_file``;
    ``options`` the scenario's ``[plants.<name>]`` table and ``source`` its file.
    """

    vehicle_file: Path
    vehicle: VehicleParams
    perturbation: Perturbation
    options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<options>"
