"""Lumped vehicle parameters shared by the single-track model and the controller designs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from lkbench.vehicle.mjcf import build_model, lumped_inertia, static_wheel_loads, tire_params
from lkbench.vehicle.vehicle_file import DEFAULT_VEHICLE_FILE, VEHICLE_DIR, VehicleFile

__all__ = [
    "DEFAULT_VEHICLE_FILE",
    "GRAVITY",
    "VEHICLE_DIR",
    "Perturbation",
    "VehicleParams",
    "load_vehicle_params",
]

GRAVITY = 9.81
"""Standard gravity [m/s^2] used for 'per g' figures."""


@dataclass(frozen=True)
class VehicleParams:
    """Lumped parameters of a two-axle car (SI units, ISO 8855 axes).

    Cornering stiffnesses are *per tire*; an axle has two tires, as in Eqs. (1)-(4) of
    the paper: m*a_y = 2(F_f + F_r) with F = C*alpha per tire.
    """

    mass: float
    """Total mass m [kg]."""
    yaw_inertia: float
    """Yaw moment of inertia I_z about the CG [kg m^2]."""
    a: float
    """CG to front axle [m]."""
    b: float
    """CG to rear axle [m]."""
    cg_height: float
    """CG height above the road [m]."""
    track_front: float
    track_rear: float
    cornering_stiffness_front: float
    """C_f per front tire [N/rad]."""
    cornering_stiffness_rear: float
    """C_r per rear tire [N/rad]."""
    friction: float
    """Tire-road friction coefficient mu [-]."""
    rolling_radius: float
    """Tire rolling radius [m]."""
    steering_ratio: float
    """Steering-wheel angle per road-wheel angle [-]."""

    @property
    def wheelbase(self) -> float:
        """l = a + b [m]."""
        return self.a + self.b

    @property
    def understeer_gradient(self) -> float:
        """K [rad/(m/s^2)]: steady-state delta = l/R + K*a_y for the linear single-track model."""
        cf, cr = self.cornering_stiffness_front, self.cornering_stiffness_rear
        return self.mass / self.wheelbase * (self.b / (2 * cf) - self.a / (2 * cr))

    @property
    def understeer_gradient_deg_per_g(self) -> float:
        return math.degrees(self.understeer_gradient) * GRAVITY

    def with_cornering_stiffness_scale(self, scale: float) -> VehicleParams:
        """Both axles' cornering stiffness multiplied by ``scale``."""
        return dataclasses.replace(
            self,
            cornering_stiffness_front=self.cornering_stiffness_front * scale,
            cornering_stiffness_rear=self.cornering_stiffness_rear * scale,
        )

    def with_added_mass(
        self, mass: float, position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> VehicleParams:
        """A point mass [kg] added at ``position`` (x, y, z) [m] from the CG, vehicle axes.

        The CG moves towards the point by mass/(m+mass) of the distance; the yaw inertia
        grows by the parallel-axis terms (horizontal distances) of the original body and
        the point mass. A lateral CG shift is ignored by the single-track model.
        """
        if mass == 0.0:
            return self
        total = self.mass + mass
        px, py, pz = position
        sx, sy, sz = (mass * p / total for p in (px, py, pz))
        inertia = (
            self.yaw_inertia
            + self.mass * (sx**2 + sy**2)
            + mass * ((px - sx) ** 2 + (py - sy) ** 2)
        )
        return dataclasses.replace(
            self,
            mass=total,
            yaw_inertia=inertia,
            a=self.a - sx,
            b=self.b + sx,
            cg_height=self.cg_height + sz,
        )


@dataclass(frozen=True)
class Perturbation:
    """Model perturbation applied to the simulated vehicle (never to the controller design).

    ``added_mass`` [kg] is a point mass at ``added_mass_position`` (x, y, z) [m] from the
    nominal CG in vehicle axes; ``cornering_stiffness_scale`` multiplies every tire's
    cornering stiffness.
    """

    added_mass: float = 0.0
    added_mass_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    cornering_stiffness_scale: float = 1.0

    def apply(self, params: VehicleParams) -> VehicleParams:
        """The lumped parameters of the perturbed vehicle."""
        scaled = params.with_cornering_stiffness_scale(self.cornering_stiffness_scale)
        return scaled.with_added_mass(self.added_mass, self.added_mass_position)


@lru_cache(maxsize=16)
def load_vehicle_params(path: Path = DEFAULT_VEHICLE_FILE) -> VehicleParams:
    """The nominal lumped parameters of the vehicle described by ``path``.

    m, I_z, a, b, CG height, tracks and rolling radius (design wheel-centre height) are
    derived from the compiled MJCF (``lkbench.vehicle.mjcf.lumped_inertia``); the cornering
    stiffnesses are the ``.tir`` tire's at the static axle loads of that model, with the
    axle factors of the vehicle file (``lkbench.vehicle.mjcf.tire_params``, the same
    numbers the multi-body plant's simple laws use), mu the file's mu_y at its nominal
    load; steering data come from the parameter file.
    """
    vehicle = VehicleFile(path)
    model = build_model(vehicle)
    lumped = lumped_inertia(model)
    loads = static_wheel_loads(lumped, float(np.linalg.norm(model.opt.gravity)))
    front, _, rear, _ = tire_params(vehicle, loads)
    return VehicleParams(
        mass=lumped.mass,
        yaw_inertia=lumped.yaw_inertia,
        a=lumped.a,
        b=lumped.b,
        cg_height=lumped.cg[2],
        track_front=lumped.track_front,
        track_rear=lumped.track_rear,
        cornering_stiffness_front=front.cornering_stiffness,
        cornering_stiffness_rear=rear.cornering_stiffness,
        friction=front.friction,
        rolling_radius=lumped.wheel_centre_height,
        steering_ratio=vehicle.spec.steering.ratio,
    )
