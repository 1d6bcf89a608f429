"""Acceptance of the load-sensitive tire (issue 15): the multi-body car's ISO 4138
understeer gradient answers a stiffer front stabilizer and a load moved rearward as the
tire's K_y(F_z) says.

The vehicle variants are copies of the shipped files with one key changed: the front
stabilizer's stiffness, or the chassis CG's x position.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import pytest
import tomli_w

from lkbench.data import scenario_dir
from lkbench.maneuvers.procedure import run_maneuver
from lkbench.validation import read_toml
from lkbench.vehicle.mjcf import build_model, lumped_inertia
from lkbench.vehicle.params import GRAVITY
from lkbench.vehicle.vehicle_file import VEHICLE_DIR, VehicleFile


def _variant(folder: Path, stabilizer_scale: float = 1.0, cg_shift_m: float = 0.0) -> Path:
    """The shipped vehicle with the front stabilizer stiffness scaled and the chassis CG
    moved along x [m] (one key of a subsystem file each)."""
    folder.mkdir(parents=True, exist_ok=True)
    for path in VEHICLE_DIR.iterdir():
        if path.suffix in (".toml", ".tir", ".xml"):
            shutil.copy(path, folder)
    front = read_toml(folder / "sedan_front_suspension.toml")
    front["stabilizer"]["stiffness_n_m_rad"] *= stabilizer_scale
    (folder / "sedan_front_suspension.toml").write_text(tomli_w.dumps(front))
    chassis = read_toml(folder / "sedan_chassis.toml")
    chassis["body"]["cg_m"][0] += cg_shift_m
    (folder / "sedan_chassis.toml").write_text(tomli_w.dumps(chassis))
    return folder / "vehicle.toml"


def _iso4138(folder: Path, vehicle: Path, speeds: list[float]) -> dict[str, Any]:
    """The shipped ISO 4138 manoeuvre on the multi-body plant (default options: the
    PAC2002 tire) of ``vehicle``."""
    data = read_toml(scenario_dir() / "maneuvers" / "iso4138_constant_radius.toml") | {
        "speeds_m_s": speeds, "vehicle_file": str(vehicle),
        "models": [{"label": "multibody", "plant": "multibody"}],
    }  # fmt: skip
    path = folder / "iso4138.toml"
    path.write_text(tomli_w.dumps(data))
    return run_maneuver(str(path), folder / "out")["models"]["multibody"]


def _deg_per_g(gradient: float) -> float:
    return math.degrees(gradient) * GRAVITY


def test_a_stiffer_front_stabilizer_raises_the_understeer_gradient(tmp_path: Path) -> None:
    """4x the front stabilizer: more front load transfer, less front cornering stiffness
    (the degressive K_y(F_z)), more understeer. Load transfer acts on the axle's force to
    second order in a_y, so it shows where the tires work: the local gradient at 5.3 m/s^2
    (22 -> 24 m/s on the 100 m circle). Measured 6.23 -> 6.52 deg/g at 5.7 m/s^2. Below
    ~4.5 m/s^2 the geometry's roll understeer, which the stiffer bar reduces, weighs more
    (fitted gradient to 2 m/s^2: 2.74 -> 2.45 deg/g; docs/vehicle.md)."""
    speeds = [8.0, 14.0, 22.0, 24.0]
    local = {}
    for scale in (1.0, 4.0):
        folder = tmp_path / f"stabilizer_{scale:g}"
        points = _iso4138(folder, _variant(folder, stabilizer_scale=scale), speeds)["points"]
        assert points[-1]["lateral_acceleration_m_s2"] > 5.5
        local[scale] = _deg_per_g(points[-1]["understeer_gradient_local_rad_m_s2"])
    assert local[4.0] > local[1.0] + 0.1


def _predicted_gradient(vehicle: Path) -> float:
    """K = m/l (b / (2 C_f) - a / (2 C_r)) [deg/g] with C from the .tir's closed form
    K_y(F_z) = -PKY1 FNOMIN sin(2 atan(F_z / (PKY2 FNOMIN))) at the static loads of the
    compiled car (and the vehicle file's axle factors)."""
    file = VehicleFile(vehicle)
    lumped = lumped_inertia(build_model(file))
    mass, a, b = lumped.mass, lumped.a, lumped.b
    length = a + b
    tir = file.tir.coefficients
    fz0 = tir["FNOMIN"]

    def stiffness(load: float) -> float:
        return -tir["PKY1"] * fz0 * math.sin(2 * math.atan(load / (tir["PKY2"] * fz0)))

    weight = mass * GRAVITY
    c_f = stiffness(weight * b / length / 2) * file.spec.tire.lky_front
    c_r = stiffness(weight * a / length / 2) * file.spec.tire.lky_rear
    return _deg_per_g(mass / length * (b / (2 * c_f) - a / (2 * c_r)))


def test_load_moved_rearward_changes_the_gradient_as_the_load_sensitivity_predicts(
    tmp_path: Path,
) -> None:
    """The chassis CG 0.2 m rearward (the car's CG 0.18 m): less front and more rear load
    lower the front and raise the rear K_y, which takes back part of the geometric drop of
    the understeer gradient. Predicted from the .tir and the single-track formula: -0.52
    deg/g (with load-independent C: -0.89); measured on the multi-body car -0.55
    (2.73 -> 2.18 deg/g)."""
    speeds = [8.0, 10.0, 12.0, 14.0]
    measured, predicted = {}, {}
    for shift in (0.0, -0.2):
        folder = tmp_path / f"cg_{shift:g}"
        vehicle = _variant(folder, cg_shift_m=shift)
        measured[shift] = _iso4138(folder, vehicle, speeds)["understeer_gradient_deg_g"]
        predicted[shift] = _predicted_gradient(vehicle)
    change, expected = measured[-0.2] - measured[0.0], predicted[-0.2] - predicted[0.0]
    assert expected < -0.3
    assert change == pytest.approx(expected, rel=0.15)
    # load-independent tires (C fixed at the nominal car's) would predict a 70 % larger drop
    nominal = VehicleFile(_variant(tmp_path / "fixed", cg_shift_m=0.0))
    moved = lumped_inertia(build_model(VehicleFile(tmp_path / "cg_-0.2" / "vehicle.toml")))
    base = lumped_inertia(build_model(nominal))
    c_f, c_r = 52000.0, 80000.0

    def fixed(lumped: Any) -> float:
        length = lumped.a + lumped.b
        return _deg_per_g(lumped.mass / length * (lumped.b / (2 * c_f) - lumped.a / (2 * c_r)))

    assert abs(change - expected) < 0.3 * abs(change - (fixed(moved) - fixed(base)))
