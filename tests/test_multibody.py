"""The multi-body plant: static equilibrium, steering map, option errors, closed loop."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.interfaces import Pose
from lkbench.registry import PlantContext, plant_factory
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup, simulate
from lkbench.vehicle.multibody import MultibodyOptions, MultibodyPlant
from lkbench.vehicle.params import (
    DEFAULT_VEHICLE_FILE,
    Perturbation,
    load_vehicle_params,
)
from lkbench.vehicle.vehicle_file import VehicleFile

SPEED = 22.0
LOADS = ("fz_fl_n", "fz_fr_n", "fz_rl_n", "fz_rr_n")


@pytest.fixture(scope="module")
def plant() -> MultibodyPlant:
    return MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())


def test_reset_starts_in_static_equilibrium(plant: MultibodyPlant) -> None:
    state = plant.reset(Pose(10.0, -5.0, 0.3), SPEED)
    weight = load_vehicle_params().mass * 9.81  # MuJoCo's default gravity
    assert sum(state.extra[k] for k in LOADS) == pytest.approx(weight, rel=5e-3)
    assert (state.x, state.y, state.yaw) == pytest.approx((10.0, -5.0, 0.3), abs=1e-9)
    assert (state.vx, state.vy, state.yaw_rate) == pytest.approx((SPEED, 0.0, 0.0), abs=1e-6)
    # settled: driving straight for 1 s moves the chassis height by less than 2 mm (the
    # drag at the CG height and the drive at the rear pitch the car by ~1 mm), and it
    # then stays within 0.1 mm
    chassis = plant.model.body("chassis").id
    z0 = plant.data.xpos[chassis][2]
    for _ in range(100):
        state = plant.step(0.0, 0.01)
    z1 = plant.data.xpos[chassis][2]
    assert z1 == pytest.approx(z0, abs=2e-3)
    for _ in range(100):
        state = plant.step(0.0, 0.01)
    assert plant.data.xpos[chassis][2] == pytest.approx(z1, abs=1e-4)
    assert sum(state.extra[k] for k in LOADS) == pytest.approx(weight, rel=5e-3)
    assert abs(state.yaw_rate) < 1e-5
    assert state.vx == pytest.approx(SPEED, abs=0.01)


def test_static_loads_follow_the_cg_position(plant: MultibodyPlant) -> None:
    params = load_vehicle_params()
    state = plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    front = state.extra["fz_fl_n"] + state.extra["fz_fr_n"]
    # the unsprung masses shift the split slightly from m g b / l
    assert front == pytest.approx(params.mass * 9.81 * params.b / params.wheelbase, rel=0.01)
    assert state.extra["fz_fl_n"] == pytest.approx(state.extra["fz_fr_n"], rel=1e-6)


def test_rack_to_road_wheel_angle_is_monotonic_and_symmetric(plant: MultibodyPlant) -> None:
    build = plant._build
    assert np.all(np.diff(build.mean_angle) > 0)
    assert np.all(np.diff(build.rack_travel) < 0)  # rack to the right steers left
    np.testing.assert_allclose(build.mean_angle, -build.mean_angle[::-1], atol=1e-6)
    # near the centre the angle is rack travel / steering-arm length (0.13 m)
    centre = len(build.rack_travel) // 2
    slope = (build.mean_angle[centre + 1] - build.mean_angle[centre - 1]) / (
        build.rack_travel[centre + 1] - build.rack_travel[centre - 1]
    )
    assert slope == pytest.approx(-1.0 / 0.13, rel=0.03)


def test_steer_follows_the_command_and_reports_both_wheels(plant: MultibodyPlant) -> None:
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for _ in range(100):
        state = plant.step(math.radians(1.0), 0.01)
    assert math.degrees(state.steer) == pytest.approx(1.0, rel=0.01)
    left, right = state.extra["steer_fl_rad"], state.extra["steer_fr_rad"]
    assert left > right > 0.0  # left turn: the inner (left) wheel steers more
    assert state.yaw_rate > 0.0 and state.ay > 0.0
    assert state.extra["loop_closure_max_m"] < 5e-4


def test_the_state_is_read_at_the_instant_of_the_generalized_coordinates(
        plant: MultibodyPlant) -> None:
    """Yaw and the vehicle-axes velocity of the CG from the chassis free joint's own qpos
    and qvel (quaternion and world velocity, independent of MuJoCo's body poses, which
    mj_step leaves at the start of its last step)."""
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for _ in range(100):
        state = plant.step(math.radians(1.5), 0.01)
    joint = plant.model.joint("chassis")
    w, x, y, z = plant.data.qpos[joint.qposadr[0] + 3 : joint.qposadr[0] + 7]
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    yaw = math.atan2(rot[1, 0], rot[0, 0])
    dof = joint.dofadr[0]
    velocity, omega_body = plant.data.qvel[dof : dof + 3], plant.data.qvel[dof + 3 : dof + 6]
    cg = rot @ np.cross(omega_body, plant._build.cg_local) + velocity  # world, CG
    c, s = math.cos(yaw), math.sin(yaw)
    assert state.yaw == pytest.approx(yaw, abs=1e-12)
    assert state.vx == pytest.approx(c * cg[0] + s * cg[1], abs=1e-9)
    assert state.vy == pytest.approx(-s * cg[0] + c * cg[1], abs=1e-9)
    assert state.yaw_rate > 0.05  # a turn: a pose one 1 ms step old is > 5e-5 rad off


def test_the_native_state_read_gives_what_mujoco_and_numpy_give(plant: MultibodyPlant) -> None:
    """Every signal of the C state read (chassis_state.c) against MuJoCo's own functions
    or numpy on the body poses, in a turn with the car rolled and pitched: the yaw rate
    from the chassis' cvel (mj_objectVelocity), the CG as the chassis pose times the
    design-position point, the road-wheel angles and travels from the body rotations,
    the loop gap and rack force from the constraint rows."""
    plant.reset(Pose(3.0, -2.0, 0.4), SPEED)
    for _ in range(100):
        state = plant.step(math.radians(2.0), 0.01)
    m, d = plant.model, plant.data
    chassis = m.body("chassis").id
    rot = d.xmat[chassis].reshape(3, 3)
    cg = d.xpos[chassis] + rot @ plant._build.cg_local
    assert (state.x, state.y) == pytest.approx((cg[0], cg[1]), abs=1e-12)
    mujoco.mj_comPos(m, d)  # cvel is that of the last step's start: of this instant now
    mujoco.mj_comVel(m, d)
    cvel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, chassis, cvel, 0)  # world axes
    assert state.yaw_rate == pytest.approx(cvel[2], abs=1e-12)
    for side in ("fl", "fr"):
        axle = rot.T @ d.xmat[m.body(f"knuckle_{side}").id].reshape(3, 3)[:, 1]
        angle = math.atan2(-axle[0], axle[1])
        assert state.extra[f"steer_{side}_rad"] == pytest.approx(angle, abs=1e-12)
    assert abs(state.extra["steer_fl_rad"] - state.extra["steer_fr_rad"]) > 1e-4  # Ackermann
    for wheel in ("fl", "fr", "rl", "rr"):
        height = rot[:, 2] @ (d.xpos[m.body(f"wheel_{wheel}").id] - d.xpos[chassis])
        design = plant._build.design_heights[("fl", "fr", "rl", "rr").index(wheel)]
        assert state.extra[f"travel_{wheel}_m"] == pytest.approx(height - design, abs=1e-12)
    rows, first = [], 0
    for eq in range(m.neq):
        size = {mujoco.mjtEq.mjEQ_CONNECT: 3, mujoco.mjtEq.mjEQ_TENDON: 1,
                mujoco.mjtEq.mjEQ_JOINT: 1}[mujoco.mjtEq(m.eq_type[eq])]
        rows.append((m.equality(eq).name, d.efc_pos[first : first + size].copy(), first))
        first += size
    gaps = [np.linalg.norm(pos) for name, pos, _ in rows if name != "rack_drive"]
    assert state.extra["loop_closure_max_m"] == pytest.approx(max(gaps), rel=1e-12)
    assert max(gaps) > 0.0
    rack_row = next(row for name, _, row in rows if name == "rack_drive")
    assert state.extra["rack_force_n"] == d.efc_force[rack_row] != 0.0
    d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1  # as MuJoCo flags a divergence
    with pytest.raises(RunFailed, match="MuJoCo warning mjWARN_BADQACC"):
        plant.step(0.0, 0.01)


def test_a_module_built_with_other_state_read_tables_is_refused(monkeypatch) -> None:
    """The Python side and the built chassis_state.c must agree on the tables' sizes."""
    from lkbench.vehicle import chassis_state

    chassis_state._library.cache_clear()
    monkeypatch.setattr(chassis_state, "N_CONSTANTS", chassis_state.N_CONSTANTS + 1)
    try:
        with pytest.raises(LkbenchError, match=r"state read has tables of sizes \[11, 7, 14\], "
                           r"chassis_state.py expects \[11, 8, 14\]"):
            MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())
    finally:
        chassis_state._library.cache_clear()


def test_a_model_without_its_equality_rows_is_refused_not_read_past_its_rows() -> None:
    """The native read indexes the constraint rows: with the equalities disabled there are
    none, which is one line of error, not a read beyond MuJoCo's arrays."""
    plant = MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    plant.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EQUALITY
    with pytest.raises(LkbenchError, match="equality constraints are not all active"):
        plant.step(0.0, 0.01)


def test_a_command_beyond_the_rack_stop_is_held_at_the_lock(plant: MultibodyPlant) -> None:
    # a ramp to 40 deg in 0.2 s (a jump to the lock in one step opens the kinematic loops
    # by 0.9 mm, which the plant's state check refuses)
    def ramp(k: int) -> float:
        return math.radians(40.0) * min(1.0, (k + 1) / 20)

    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for k in range(40):
        lock = plant.step(ramp(k), 0.01)
    assert lock.extra["steer_at_lock"] == 1.0
    assert 10.0 < math.degrees(lock.steer) < 25.0
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for k in range(40):
        same = plant.step(min(ramp(k), plant._build.mean_angle[-1]), 0.01)
    assert same.extra["steer_at_lock"] == 0.0
    assert same.steer == pytest.approx(lock.steer, rel=1e-9)


def test_bad_inputs_raise(plant: MultibodyPlant) -> None:
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    with pytest.raises(LkbenchError, match="multiple of the timestep"):
        plant.step(0.0, 0.0105)
    with pytest.raises(LkbenchError, match="below min_speed"):
        plant.reset(Pose(0.0, 0.0, 0.0), 1.0)


def test_bad_option_names_file_and_key() -> None:
    context = PlantContext(
        DEFAULT_VEHICLE_FILE, load_vehicle_params(), Perturbation(), {"timestep": 1e-3}, "x.toml"
    )
    with pytest.raises(ConfigError, match=r"x\.toml: plants\.multibody\.timestep: unknown key"):
        plant_factory("multibody")(context)


@pytest.mark.parametrize(
    ("scenario", "overrides"),
    [
        ("lane_change", []),
        ("circle_300", []),
        ("lane_change", ["perturbation.added_mass_kg=500"]),  # the paper's heaviest case
    ],
)
def test_closed_loop_with_cubic_controller(scenario: str, overrides: list[str]) -> None:
    loaded = load_scenario(scenario, overrides)
    run = simulate(loaded, RunSetup(plant="multibody", controller="cubic", seed=0))
    assert np.isfinite(run.select_dtypes("number").to_numpy()).all()
    assert run["loop_closure_max_m"].max() < 5e-4
    steady = run[run["time_s"] > run["time_s"].iloc[-1] - 1.0]
    assert (steady["vx_m_s"] - loaded.spec.speed_m_s).abs().max() < 0.1
    assert run[list(LOADS)].to_numpy().min() > 0.0


def test_perturbed_vehicle_agrees_with_the_perturbed_single_track() -> None:
    """Both plants see the same perturbation: 200 kg behind the CG, C_alpha -20 %."""
    perturbation = Perturbation(200.0, (-0.5, 0.0, 0.1), 0.8)
    nominal = load_vehicle_params()
    rates = {}
    for name, options in (("multibody", {"tire_law": "linear"}), ("single_track", {})):
        context = PlantContext(DEFAULT_VEHICLE_FILE, nominal, perturbation, options, "test")
        plant = plant_factory(name)(context)
        plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
        for _ in range(400):
            state = plant.step(math.radians(0.5), 0.01)
        rates[name] = state.yaw_rate
    assert rates["multibody"] == pytest.approx(rates["single_track"], rel=0.03)
