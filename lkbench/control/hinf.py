"""The paper's two H∞ lateral controllers, ``heading_hinf`` and ``proposed_hinf``.

Both are designed by LMI synthesis (``lkbench.control.lmi``) on the nominal vehicle at
the scenario speed and preview distance, discretised with the Tustin rule at the
control sample time, and run as a discrete state-space filter from the measurements
to the road-wheel angle δ [rad] (positive left, ISO 8855).

- ``heading_hinf`` measures β_e = ``target_heading`` [rad].
- ``proposed_hinf`` measures [ψ_e, y_e] = [``preview_yaw_error`` [rad],
  ``lateral_offset_cg`` [m]] (option ``offset_point = "preview"``: y_e is
  ``preview_offset`` instead, the signal of the row printed in Eq. 21).

Options (scenario table ``[controllers.<name>]``): ``backoff`` (γ = γ_opt (1 + backoff),
default 0.01) and, for ``proposed_hinf``, ``offset_point`` ("cg" | "preview").

Designs are cached in memory by their inputs, so a sweep that builds a controller per
run solves each distinct design once.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np
from pydantic import Field

from lkbench.control import plants
from lkbench.control.context import ControllerContext
from lkbench.control.lmi import SynthesisOptions, SynthesisResult, synthesize
from lkbench.errors import LkbenchError
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate
from lkbench.vehicle.params import VehicleParams

HEADING = "heading_hinf"
PROPOSED = "proposed_hinf"


class HinfOptions(StrictModel):
    """Options of an H∞ controller."""

    backoff: float = Field(default=0.01, ge=0.0, le=1.0)


class ProposedOptions(HinfOptions):
    """Options of ``proposed_hinf``."""

    offset_point: Literal["cg", "preview"] = "cg"


@dataclass(frozen=True)
class DesignSpec:
    """Everything a design depends on; hashable, so it keys the design cache."""

    controller: str
    vehicle: VehicleParams
    speed: float
    preview_distance: float
    backoff: float
    offset_point: plants.OffsetPoint = "cg"

    def plant(self) -> plants.GeneralizedPlant:
        """The generalized plant with the paper's weights."""
        if self.controller == HEADING:
            return plants.heading_plant(self.vehicle, self.speed, self.preview_distance)
        return plants.proposed_plant(
            self.vehicle, self.speed, self.preview_distance, self.offset_point
        )

    def measurements(self) -> Callable[[Measurement], list[float]]:
        """The function that picks the design's measurement vector y."""
        if self.controller == HEADING:
            return lambda m: [m.target_heading]
        if self.offset_point == "preview":
            return lambda m: [m.preview_yaw_error, m.preview_offset]
        return lambda m: [m.preview_yaw_error, m.lateral_offset_cg]


def design_spec(name: str, context: ControllerContext) -> DesignSpec:
    """Validate the options of controller ``name`` and collect its design inputs."""
    prefix = f"controllers.{name}"
    if name == HEADING:
        heading = validate(HinfOptions, context.options, context.source, prefix)
        return DesignSpec(
            HEADING, context.vehicle, context.speed, context.preview_distance, heading.backoff
        )
    if name == PROPOSED:
        proposed = validate(ProposedOptions, context.options, context.source, prefix)
        return DesignSpec(
            PROPOSED,
            context.vehicle,
            context.speed,
            context.preview_distance,
            proposed.backoff,
            proposed.offset_point,
        )
    raise LkbenchError(f"{name!r} is not an H∞ controller (known: {HEADING}, {PROPOSED})")


@functools.lru_cache(maxsize=64)
def design(spec: DesignSpec) -> SynthesisResult:
    """The verified continuous-time design (cached by ``spec``)."""
    return synthesize(spec.plant(), SynthesisOptions(backoff=spec.backoff))


@functools.lru_cache(maxsize=64)
def _discrete(spec: DesignSpec, control_dt: float) -> ct.StateSpace:
    return ct.c2d(design(spec).controller, control_dt, method="tustin")


class LtiController:
    """A discrete state-space controller x+ = A x + B y, δ = C x + D y, at a fixed sample time."""

    def __init__(
        self, system: ct.StateSpace, measure: Callable[[Measurement], list[float]], name: str
    ) -> None:
        self._a, self._b = np.asarray(system.A), np.asarray(system.B)
        self._c, self._d = np.asarray(system.C), np.asarray(system.D)
        self._dt = float(system.dt)
        self._measure = measure
        self._name = name
        self._x = np.zeros(self._a.shape[0])

    def reset(self) -> None:
        self._x = np.zeros(self._a.shape[0])

    def update(self, measurement: Measurement, dt: float) -> float:
        if abs(dt - self._dt) > 1e-9 * self._dt:
            raise LkbenchError(
                f"{self._name} was discretised at {self._dt} s but is stepped with dt = {dt} s"
            )
        y = np.asarray(self._measure(measurement), dtype=float)
        delta = float((self._c @ self._x + self._d @ y)[0])
        self._x = self._a @ self._x + self._b @ y
        return delta


def _factory(name: str) -> Callable[[ControllerContext], LtiController]:
    def build(context: ControllerContext) -> LtiController:
        spec = design_spec(name, context)
        return LtiController(_discrete(spec, context.control_dt), spec.measurements(), name)

    build.__doc__ = f"Build ``{name}`` for a scenario (design cached)."
    return build


make_heading_hinf = _factory(HEADING)
make_proposed_hinf = _factory(PROPOSED)
