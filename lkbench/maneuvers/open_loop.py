"""Open-loop driving: a steering-wheel angle profile in, the vehicle's response out.

Used by the J-turn, the ISO 7401 step steer and the sine-with-dwell test. The plant
holds its speed (the ``Plant`` protocol is constant speed); the road-wheel command is
the steering-wheel angle divided by the vehicle file's steering ratio. The vehicle
starts at the origin heading along global X, so global Y is the lateral displacement
from the initial path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd
from pydantic import Field

from lkbench.interfaces import Pose, VehicleState
from lkbench.outputs import Name
from lkbench.registry import PlantContext, plant_factory
from lkbench.scenario.config import assign, parse_override
from lkbench.validation import StrictModel
from lkbench.vehicle.params import Perturbation, load_vehicle_params

SteeringProfile = Callable[[float], float]
"""Steering-wheel angle [deg] (left > 0) as a function of time [s]."""


class ModelSpec(StrictModel):
    """One vehicle model of a comparison: a registered plant with its options."""

    label: Name
    """Names the model's files (``lkbench.outputs.Name``)."""
    plant: str = Field(min_length=1)
    options: dict[str, Any] = Field(default_factory=dict)


PlantOptions = Mapping[str, Mapping[str, Any]]
"""Plant name -> options that every model of that plant takes on top of its own."""


def plant_options_of(overrides: list[str]) -> dict[str, dict[str, Any]]:
    """The ``plants.<plant>.<key>=value`` ones of ``--set`` overrides, by plant (the others
    name scenario keys, which a manoeuvre file does not have)."""
    options: dict[str, dict[str, Any]] = {}
    for text in overrides:
        path, value = parse_override(text)
        if len(path) >= 3 and path[0] == "plants":
            assign(options.setdefault(path[1], {}), path[2:], value)
    return options


def with_plant_options(models: list[ModelSpec], options: PlantOptions) -> list[ModelSpec]:
    """``models`` with ``options[plant]`` set in each model's options (they win)."""
    return [model.model_copy(update={"options": {**model.options, **options[model.plant]}})
            if model.plant in options else model for model in models]


def simulate_open_loop(
    model: ModelSpec,
    vehicle_file: Path,
    speed: float,
    profile: SteeringProfile,
    duration: float,
    sample_time: float,
    source: str,
    stop_when: Callable[[VehicleState], bool] | None = None,
) -> pd.DataFrame:
    """One open-loop run at ``speed`` [m/s]; a row per sample time [s].

    Over each sample interval (k dt, (k+1) dt] the plant holds the profile's value at the
    interval's midpoint, so the held input neither leads nor lags the profile on average
    (holding the value at the interval's end would lead by dt/2). The row at (k+1) dt
    logs that held value as ``steering_wheel_deg``.

    ``stop_when``: the run ends early after the first state for which it is true (e.g.
    a spin-out, beyond which a plant's tire model would be meaningless).

    Columns: time_s, steering_wheel_deg, steer_deg (mean road-wheel angle), x_m, y_m
    (global CG position), yaw_deg, vx_m_s, vy_m_s (vehicle axes), sideslip_deg
    (atan(vy/vx) at the CG), yaw_rate_deg_s, ay_m_s2 (vehicle axes), and the plant's
    extra signals.
    """
    nominal = load_vehicle_params(vehicle_file)
    plant = plant_factory(model.plant)(
        PlantContext(vehicle_file, nominal, Perturbation(), model.options, source)
    )
    state = plant.reset(Pose(0.0, 0.0, 0.0), speed)
    rows = []
    for k in range(round(duration / sample_time)):
        wheel_deg = profile((k + 0.5) * sample_time)
        state = plant.step(math.radians(wheel_deg) / nominal.steering_ratio, sample_time)
        rows.append(
            {
                "time_s": state.time,
                "steering_wheel_deg": wheel_deg,
                "steer_deg": math.degrees(state.steer),
                "x_m": state.x,
                "y_m": state.y,
                "yaw_deg": math.degrees(state.yaw),
                "vx_m_s": state.vx,
                "vy_m_s": state.vy,
                "sideslip_deg": math.degrees(math.atan2(state.vy, state.vx)),
                "yaw_rate_deg_s": math.degrees(state.yaw_rate),
                "ay_m_s2": state.ay,
                **state.extra,
            }
        )
        if stop_when is not None and stop_when(state):
            break
    return pd.DataFrame(rows)


def ramp_step(amplitude_deg: float, start_s: float, ramp_s: float) -> SteeringProfile:
    """Steering-wheel step: 0 until ``start_s``, linear to ``amplitude_deg`` in ``ramp_s``."""

    def profile(t: float) -> float:
        return amplitude_deg * min(max((t - start_s) / ramp_s, 0.0), 1.0)

    return profile
