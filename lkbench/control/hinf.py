"""The paper's two H∞ lateral controllers, ``heading_hinf`` and ``proposed_hinf``.

Both are designed (``lkbench.control.synthesis``) on the nominal vehicle at the scenario
speed, preview distance and control sample time, on the paper's generalized plant with a
measurement-noise channel of the paper's own sensor noise (Table 4: ±1° of yaw, ±0.01 m
of position), which makes the problem regular: the controller is the central
(minimum-entropy) one at γ = γ_opt (1 + backoff), unique. It is discretised with the
Tustin rule and run as a discrete state-space filter from the measurements to the
road-wheel angle δ [rad] (positive left, ISO 8855) with observer-based anti-windup: the
state update is corrected by H (δ_applied − δ_cmd), where δ_applied is
``Measurement.steer_applied`` and H is the gain of a Kalman predictor of the controller's
own output (``anti_windup_gain``).

- ``heading_hinf`` measures β_e = ``target_heading`` [rad] (noise √(yaw² + (position/L)²)).
- ``proposed_hinf`` measures [ψ_e, y_e] = [``preview_yaw_error`` [rad],
  ``lateral_offset_cg`` [m]] (noise yaw, position; option ``offset_point = "preview"``:
  y_e is ``preview_offset`` instead, the signal of the row printed in Eq. 21). Its bound
  is pinned at DC and leaves the controller free, so the member is chosen by one stated
  parameter, ``offset_emphasis`` (W_ye × that factor in the entropy criterion; it does not
  change γ_opt), calibrated to the paper's proposed lane-change row (docs/control.md);
  its modes slower than ``PROPOSED_SLOW_FLOOR`` (those the weights' near-integrators
  bring, ~1000 s) are removed.

Options (scenario table ``[controllers.<name>]``): ``backoff`` (γ = γ_opt (1 + backoff),
default 0.05; larger ones follow automatically if a check fails), ``anti_windup``
(default true), ``allow_unstable_controller`` (default false), ``sensor_noise_yaw_deg``
(1), ``sensor_noise_position_m`` (0.01) and, for ``proposed_hinf``, ``offset_point``
("cg" | "preview") and ``offset_emphasis``.

Designs are cached in memory by their inputs, failures too, so a sweep that builds a
controller per run solves each distinct design once.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np
from pydantic import Field
from scipy.linalg import solve_discrete_are

from lkbench.control import plants
from lkbench.control.blocks import SynthesisError
from lkbench.control.context import ControllerContext
from lkbench.control.lmi import gamma_lower_bound
from lkbench.control.synthesis import SynthesisOptions, SynthesisResult, synthesize
from lkbench.errors import LkbenchError
from lkbench.interfaces import Measurement
from lkbench.validation import StrictModel, validate
from lkbench.vehicle.params import VehicleParams

HEADING = "heading_hinf"
PROPOSED = "proposed_hinf"


OFFSET_EMPHASIS = 34.0
"""Default ``offset_emphasis`` of ``proposed_hinf`` [-], fitted to the paper's Table 1 row
(``lkbench.study.proposed_fit``; docs/control.md)."""
PROPOSED_SLOW_FLOOR = 0.05
"""[rad/s] Modes of the proposed controller slower than this (a time constant of 20 s) are
removed: the modes the weights' near-integrators 1/(s + 0.001) bring (−0.001 and
−0.0015 rad/s at 22 m/s, L = 54 m), far too slow to act within a run."""
FALLBACK_BACKOFFS = (0.1, 0.2, 0.5, 1.0)
"""Back-offs tried after the design's own when a check fails (synthesis.SynthesisOptions)."""


class HinfOptions(StrictModel):
    """Options of an H∞ controller."""

    backoff: float = Field(default=0.05, ge=0.0, le=1.0)
    anti_windup: bool = True
    allow_unstable_controller: bool = False
    sensor_noise_yaw_deg: float = Field(default=1.0, gt=0.0, le=30.0)
    sensor_noise_position_m: float = Field(default=0.01, gt=0.0, le=10.0)


class ProposedOptions(HinfOptions):
    """Options of ``proposed_hinf``."""

    offset_point: Literal["cg", "preview"] = "cg"
    offset_emphasis: float = Field(default=OFFSET_EMPHASIS, ge=1.0, le=1e4)


@dataclass(frozen=True)
class DesignSpec:
    """Everything a design depends on; hashable, so it keys the design cache."""

    controller: str
    vehicle: VehicleParams
    speed: float
    preview_distance: float
    control_dt: float
    backoff: float
    allow_unstable_controller: bool = False
    offset_point: plants.OffsetPoint = "cg"
    offset_emphasis: float = 1.0
    sensor_noise_yaw: float = float(np.radians(1.0))
    """[rad]"""
    sensor_noise_position: float = 0.01
    """[m]"""

    def paper_plant(self) -> plants.GeneralizedPlant:
        """The generalized plant with the paper's weights (no noise channel, no emphasis)."""
        if self.controller == HEADING:
            return plants.heading_plant(self.vehicle, self.speed, self.preview_distance)
        return plants.proposed_plant(
            self.vehicle, self.speed, self.preview_distance, self.offset_point
        )

    def plant(self) -> plants.GeneralizedPlant:
        """The plant the controller is designed on: the paper's, W_ye × ``offset_emphasis``
        (proposed), with the measurement-noise channel (``noise_amplitudes``)."""
        if self.controller == HEADING:
            base = self.paper_plant()
        else:
            base = plants.proposed_plant(
                self.vehicle, self.speed, self.preview_distance, self.offset_point,
                self.offset_emphasis,
            )
        return plants.with_measurement_noise(base, self.noise_amplitudes())

    def noise_amplitudes(self) -> list[float]:
        """Noise amplitude of each measurement [rad or m]: ψ_e ← yaw, y_e ← position,
        β_e = Y_e/L ← yaw and position/L (independent, root sum of squares)."""
        if self.controller == HEADING:
            return [float(np.hypot(self.sensor_noise_yaw,
                                   self.sensor_noise_position / self.preview_distance))]
        return [self.sensor_noise_yaw, self.sensor_noise_position]

    def measurements(self) -> Callable[[Measurement], list[float]]:
        """The function that picks the design's measurement vector y."""
        if self.controller == HEADING:
            return lambda m: [m.target_heading]
        if self.offset_point == "preview":
            return lambda m: [m.preview_yaw_error, m.preview_offset]
        return lambda m: [m.preview_yaw_error, m.lateral_offset_cg]


def hinf_options(name: str, context: ControllerContext) -> HinfOptions:
    """The validated options of H∞ controller ``name``."""
    if name not in (HEADING, PROPOSED):
        raise LkbenchError(f"{name!r} is not an H∞ controller (known: {HEADING}, {PROPOSED})")
    schema = HinfOptions if name == HEADING else ProposedOptions
    return validate(schema, context.options, context.source, f"controllers.{name}")


def design_spec(
    name: str, context: ControllerContext, options: HinfOptions | None = None
) -> DesignSpec:
    """The design inputs of controller ``name`` (``options`` validated if not given)."""
    options = options or hinf_options(name, context)
    point, emphasis = (
        (options.offset_point, options.offset_emphasis)
        if isinstance(options, ProposedOptions) else ("cg", 1.0)
    )
    return DesignSpec(
        name,
        context.vehicle,
        context.speed,
        context.preview_distance,
        context.control_dt,
        options.backoff,
        options.allow_unstable_controller,
        point,
        emphasis,
        float(np.radians(options.sensor_noise_yaw_deg)),
        options.sensor_noise_position_m,
    )


def design(spec: DesignSpec) -> SynthesisResult:
    """The verified continuous-time design, sampled-data loop included (cached by ``spec``,
    a failure too: a fresh ``SynthesisError`` with the same check and message is raised
    without solving again)."""
    outcome = _design_outcome(spec)
    if isinstance(outcome, tuple):
        raise SynthesisError(*outcome)
    return outcome


@functools.lru_cache(maxsize=64)
def _design_outcome(spec: DesignSpec) -> SynthesisResult | tuple[str, str]:
    """The design, or the (check, message) of its failure."""
    backoffs = (spec.backoff, *(b for b in FALLBACK_BACKOFFS if b > spec.backoff))
    options = SynthesisOptions(
        backoffs=backoffs,
        slow_mode_floor=None if spec.controller == HEADING else PROPOSED_SLOW_FLOOR,
        allow_unstable_controller=spec.allow_unstable_controller,
    )
    try:
        return synthesize(
            spec.plant(), options, spec.control_dt, gamma_lower_bound(spec.paper_plant())
        )
    except SynthesisError as exc:
        return exc.check, exc.detail


def clear_design_caches() -> None:
    """Forget every cached design and discretisation (after patching a weight, say)."""
    _design_outcome.cache_clear()
    _discrete.cache_clear()


@dataclass(frozen=True)
class DiscreteDesign:
    """The design discretised with the Tustin rule, and its anti-windup gain H."""

    system: ct.StateSpace
    anti_windup: np.ndarray


@functools.lru_cache(maxsize=64)
def _discrete(spec: DesignSpec) -> DiscreteDesign:
    """The design at ``spec.control_dt`` (cached: the Riccati solve of H takes ~20 ms)."""
    system = ct.c2d(design(spec).controller, spec.control_dt, method="tustin")
    return DiscreteDesign(system, anti_windup_gain(system))


def anti_windup_gain(system: ct.StateSpace) -> np.ndarray:
    """Observer gain H (n x 1) of the discrete controller ``system`` for anti-windup.

    With x+ = A x + B y + H (δ_applied − δ_cmd) and δ_cmd = C x + D y, a saturated
    actuator leaves the controller running as x+ = (A − H C) x + (B − H D) y +
    H δ_applied: an observer of its state from the angle actually applied (Åström &
    Rundqwist 1989). H is the steady-state Kalman predictor gain for state noise of
    unit intensity in the controller's (balanced) coordinates and output noise of unit
    intensity: A − H C is stable, and a mode that the output hardly sees is hardly
    corrected, so H stays bounded (prescribed poles would need gains ~ 1/|C v| for such a
    mode).
    """
    a_mat, c_mat = np.asarray(system.A), np.asarray(system.C)
    n = a_mat.shape[0]
    riccati = solve_discrete_are(a_mat.T, c_mat.T, np.eye(n), np.eye(c_mat.shape[0]))
    innovation = c_mat @ riccati @ c_mat.T + np.eye(c_mat.shape[0])
    return a_mat @ riccati @ c_mat.T @ np.linalg.inv(innovation)


class LtiController:
    """A discrete state-space controller x+ = A x + B y, δ = C x + D y, at a fixed sample time.

    With an anti-windup gain H, each update first corrects the state by
    H (δ_applied − δ_cmd) for the last period (``Measurement.steer_applied`` against the
    command returned then); without saturation the correction is zero and the controller
    is exactly the verified linear design.
    """

    def __init__(
        self,
        system: ct.StateSpace,
        measure: Callable[[Measurement], list[float]],
        name: str,
        anti_windup: np.ndarray | None = None,
    ) -> None:
        self._a, self._b = np.asarray(system.A), np.asarray(system.B)
        self._c, self._d = np.asarray(system.C), np.asarray(system.D)
        self._h = None if anti_windup is None else np.asarray(anti_windup).reshape(-1)
        self._dt = float(system.dt)
        self._measure = measure
        self._name = name
        self._x = np.zeros(self._a.shape[0])
        self._command = 0.0

    def reset(self) -> None:
        self._x = np.zeros(self._a.shape[0])
        self._command = 0.0

    def update(self, measurement: Measurement, dt: float) -> float:
        if abs(dt - self._dt) > 1e-9 * self._dt:
            raise LkbenchError(
                f"{self._name} was discretised at {self._dt} s but is stepped with dt = {dt} s"
            )
        if self._h is not None:
            self._x = self._x + self._h * (measurement.steer_applied - self._command)
        y = np.asarray(self._measure(measurement), dtype=float)
        delta = float((self._c @ self._x + self._d @ y)[0])
        self._x = self._a @ self._x + self._b @ y
        self._command = delta
        return delta


def _factory(name: str) -> Callable[[ControllerContext], LtiController]:
    def build(context: ControllerContext) -> LtiController:
        options = hinf_options(name, context)
        spec = design_spec(name, context, options)
        discrete = _discrete(spec)
        windup = discrete.anti_windup if options.anti_windup else None
        return LtiController(discrete.system, spec.measurements(), name, windup)

    build.__doc__ = f"Build ``{name}`` for a scenario (design cached)."
    return build


make_heading_hinf = _factory(HEADING)
make_proposed_hinf = _factory(PROPOSED)
