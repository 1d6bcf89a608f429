"""Roll gradient and largest lateral acceleration of the three plants (docs/vehicle.md).

Roll gradient: a steady turn at 22 m/s with the road-wheel angle of 0.3 g on the
single-track model, roll angle of the body over a_y after 4 s. Largest a_y: at 22 m/s
the steering-wheel angle grows by 10 deg/s from 0 (a slow ramp steer) until the plant
gives up or 20 s have passed; the largest |a_y| of the 10 ms samples.

    python examples/commonroad/roll_and_limit.py
"""

from __future__ import annotations

import math

import numpy as np

from lkbench.errors import RunFailed
from lkbench.interfaces import Plant, Pose, VehicleState
from lkbench.registry import PlantContext, plant_factory
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, GRAVITY, Perturbation, load_vehicle_params

PLANTS = ("multibody", "commonroad_mb", "single_track")
SPEED, DT = 22.0, 0.01


def build(name: str) -> Plant:
    vehicle = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    return plant_factory(name)(PlantContext(DEFAULT_VEHICLE_FILE, vehicle, Perturbation()))


def roll_angle(plant: Plant, state: VehicleState) -> float:
    """Body roll [rad], ISO 8855 (> 0 leaning right)."""
    if "roll_rad" in state.extra:
        return state.extra["roll_rad"]
    data = getattr(plant, "data", None)
    if data is None:
        return math.nan
    r = data.xmat[plant.model.body("chassis").id].reshape(3, 3)  # type: ignore[attr-defined]
    return math.atan2(r[2, 1], r[2, 2])


def roll_gradient(name: str) -> float:
    """Roll angle per lateral acceleration [deg/g] in a steady 0.3 g turn."""
    vehicle = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    ay = 0.3 * GRAVITY
    delta = (vehicle.wheelbase / (SPEED**2 / ay) + vehicle.understeer_gradient * ay)
    plant = build(name)
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for _ in range(400):
        state = plant.step(delta, DT)
    return math.degrees(roll_angle(plant, state)) / (state.ay / GRAVITY)


def max_lateral_acceleration(name: str) -> float:
    """Largest |a_y| [g] of a 10 deg/s steering-wheel ramp at 22 m/s."""
    ratio = load_vehicle_params(DEFAULT_VEHICLE_FILE).steering_ratio
    plant = build(name)
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    largest = 0.0
    for k in range(round(20.0 / DT)):
        try:
            state = plant.step(math.radians(10.0 * (k + 0.5) * DT) / ratio, DT)
        except RunFailed:
            break
        if not np.isfinite(state.ay):
            break
        largest = max(largest, abs(state.ay))
        if abs(math.atan2(state.vy, state.vx)) > math.radians(15.0):
            break  # spun: the largest a_y is behind
    return largest / GRAVITY


if __name__ == "__main__":
    for plant_name in PLANTS:
        print(f"{plant_name}: roll gradient {roll_gradient(plant_name):.2f} deg/g, "
              f"largest a_y {max_lateral_acceleration(plant_name):.3f} g")
