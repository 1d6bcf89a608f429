"""The compiled MJCF against a hand sum of its parts; derived lumped parameters and the
mass perturbation through MjSpec against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from lkbench.vehicle.mjcf import build_model, lumped_inertia
from lkbench.vehicle.params import Perturbation, load_vehicle_params
from lkbench.vehicle.vehicle_file import VehicleFile

# (mass [kg], x, y, z of the body CG in the design position [m], own I_zz [kg m^2]),
# read off the subsystem files (vehicle_mjcf/sedan_*.toml) by hand
PARTS = [
    (1378.0, -1.1515, 0.0, 0.5789, 2180.0),  # chassis
    *[(4.0, 0.0, s * 0.535, 0.16, 0.14) for s in (1, -1)],  # lower arms
    *[(2.5, 0.0, s * 0.54, 0.565, 0.06) for s in (1, -1)],  # upper arms
    *[(8.0, 0.0, s * 0.70, 0.33, 0.05) for s in (1, -1)],  # knuckles
    *[(20.0, 0.0, s * 0.79, 0.32, 0.6) for s in (1, -1)],  # front wheels
    (3.0, -0.13, 0.0, 0.269, 0.13),  # rack
    *[(3.0, -2.5, s * 0.55, 0.1825, 0.0628) for s in (1, -1)],  # lower links
    *[(2.0, -2.575, s * 0.40, 0.45, 0.027) for s in (1, -1)],  # upper links
    (50.0, -2.75, 0.0, 0.32, 10.7),  # rear axle
    *[(20.0, -2.75, s * 0.79, 0.32, 0.6) for s in (1, -1)],  # rear wheels
]


def _hand_sum() -> tuple[float, np.ndarray, float]:
    parts = np.array(PARTS)
    mass = parts[:, 0].sum()
    cg = parts[:, 0] @ parts[:, 1:4] / mass
    offset = ((parts[:, 1:3] - cg[:2]) ** 2).sum(axis=1)
    return mass, cg, float((parts[:, 4] + parts[:, 0] * offset).sum())


def test_lumped_parameters_match_a_hand_sum_of_the_parts() -> None:
    mass, cg, yaw_inertia = _hand_sum()
    params = load_vehicle_params()
    assert params.mass == pytest.approx(mass, abs=1e-9)
    assert params.a == pytest.approx(-cg[0], abs=1e-6)
    assert params.b == pytest.approx(2.75 + cg[0], abs=1e-6)
    assert params.wheelbase == pytest.approx(2.75, abs=1e-9)
    assert params.cg_height == pytest.approx(cg[2], abs=1e-6)
    # the tilted rear links make the only difference (< 1e-3 kg m^2)
    assert params.yaw_inertia == pytest.approx(yaw_inertia, abs=1e-2)
    assert (params.track_front, params.track_rear) == pytest.approx((1.58, 1.58))
    assert params.rolling_radius == pytest.approx(0.32)


def test_design_targets_of_the_sedan() -> None:
    params = load_vehicle_params()
    assert params.mass == pytest.approx(1550.0)
    assert params.a == pytest.approx(1.20, abs=1e-3)
    assert params.b == pytest.approx(1.55, abs=1e-3)
    assert params.cg_height == pytest.approx(0.55, abs=1e-3)


@pytest.mark.parametrize(
    ("added", "position"), [(100.0, (0.0, 0.0, 0.0)), (150.0, (-0.8, 0.3, 0.2))]
)
def test_mass_perturbation_moves_mass_and_cg_by_hand(
    added: float, position: tuple[float, float, float]
) -> None:
    mass, cg, yaw_inertia = _hand_sum()
    total = mass + added
    point = cg + np.array(position)
    cg_new = (mass * cg + added * point) / total
    inertia_new = (
        yaw_inertia
        + mass * ((cg[:2] - cg_new[:2]) ** 2).sum()
        + added * ((point[:2] - cg_new[:2]) ** 2).sum()
    )
    model = build_model(VehicleFile(), added_mass=added, added_mass_position=position)
    lumped = lumped_inertia(model)
    assert lumped.mass == pytest.approx(total)
    np.testing.assert_allclose(lumped.cg, cg_new, atol=1e-6)
    assert lumped.yaw_inertia == pytest.approx(inertia_new, abs=1e-2)

    # the single-track side (Perturbation.apply) agrees with the compiled perturbed MJCF
    applied = Perturbation(added_mass=added, added_mass_position=position).apply(
        load_vehicle_params()
    )
    assert applied.mass == pytest.approx(lumped.mass, rel=1e-12)
    assert applied.a == pytest.approx(lumped.a, abs=1e-9)
    assert applied.b == pytest.approx(lumped.b, abs=1e-9)
    assert applied.cg_height == pytest.approx(lumped.cg[2], abs=1e-9)
    assert applied.yaw_inertia == pytest.approx(lumped.yaw_inertia, rel=1e-9)


def test_model_counts() -> None:
    model = build_model(VehicleFile())
    assert (model.nbody - 1, model.nv, model.neq) == (17, 71, 9)
