"""Issue 14, class 8: runs that are physically wrong say so.

The single-track plant flags every sample with |a_y| > mu g and offers saturating (Fiala)
tires; the multi-body plant checks its own state (settled loads, loop closure, lift-off,
suspension travel, spin) and ends a run that breaks a check with RunFailed naming it;
physics steps that cannot be integrated stably are refused; the drive is limited by the
vehicle file's torque and power. Each check is compared with an independent computation
(a hand value, the C tire law, a recomputation from the recorded qpos, the unchecked run).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest

import lkbench
from lkbench.errors import LkbenchError, RunFailed
from lkbench.interfaces import Pose
from lkbench.study.tables import markdown_tracking, table_tracking
from lkbench.vehicle import tire, validity
from lkbench.vehicle.multibody import (
    RELAXATION_TIMESTEP_S,
    MultibodyOptions,
    MultibodyPlant,
    replay_model,
)
from lkbench.vehicle.params import GRAVITY, Perturbation, load_vehicle_params
from lkbench.vehicle.single_track import SingleTrackPlant, _fiala_ratio
from lkbench.vehicle.vehicle_file import VehicleFile
from tests.test_bad_inputs import GOOD_VEHICLE, assert_clean_failure

REPO = Path(__file__).resolve().parents[1]
LANE_STEP = str(REPO / "tests" / "lane_step_20m.toml")
"""The lane change as a step of the reference with L = 20 m: lqr asks for 1.17 g there."""
INHERITED_PREVIEW_S = 54.0 / 22.0
"""The LQR preview time that reads at the lane change's L = 54 m at 22 m/s (its tuning
before issue 22): it asks for more than mu*g there, which these tests need."""


def vehicle_file(tmp_path: Path, **changes: float) -> Path:
    """The shipped vehicle file with some ``key = value`` lines changed."""
    text = GOOD_VEHICLE
    for key, value in changes.items():
        text, count = re.subn(rf"^{key} = [^\s#]+", f"{key} = {value}", text, flags=re.M)
        assert count == 1, key
    path = tmp_path / f"vehicle_{len(list(tmp_path.glob('vehicle_*')))}.toml"
    path.write_text(text)
    return path


# --- single track: the friction limit ----------------------------------------------------

def test_single_track_flags_every_sample_beyond_mu_g(tmp_path):
    """At mu = 0.5 the linear tires give 11.5 m/s^2 in the lane change (the multi-body car
    stays below 4.9): each such sample is flagged, and the metrics count them."""
    vehicle = vehicle_file(tmp_path, friction_scale=0.5)
    mu = load_vehicle_params(vehicle).friction
    assert mu == pytest.approx(0.5, rel=1e-12)  # the .tir's mu_y at FNOMIN, halved
    result = lkbench.run(LANE_STEP, controller="lqr", plant="single_track",
                         overrides={"vehicle_file": str(vehicle)})
    frame, metrics = result.timeseries, result.metrics
    beyond = np.abs(frame["ay_m_s2"].to_numpy()) > mu * 9.81
    assert metrics["a_y_max_m_s2"] > 11.0 and beyond.sum() > 50
    assert np.array_equal(frame["friction_exceeded"].to_numpy(), beyond.astype(float))
    assert metrics["friction_exceeded_fraction"] == pytest.approx(beyond.mean(), abs=1e-15)
    assert metrics["a_y_over_mu_g_max"] == pytest.approx(metrics["a_y_max_m_s2"] / (mu * 9.81))


def test_fiala_tires_keep_the_single_track_car_within_mu_g(tmp_path):
    vehicle = vehicle_file(tmp_path, friction_scale=0.5)
    result = lkbench.run(LANE_STEP, controller="lqr", plant="single_track",
                         overrides={"vehicle_file": str(vehicle),
                                    "plants.single_track.tire_law": "fiala"})
    mu = load_vehicle_params(vehicle).friction
    assert result.metrics["a_y_max_m_s2"] <= mu * GRAVITY * (1 + 1e-12)
    assert result.metrics["friction_exceeded_fraction"] == 0.0
    assert not result.timeseries["friction_exceeded"].any()


@pytest.mark.parametrize("tan_alpha", [0.001, 0.01, 0.03, 0.05, 0.2])
def test_single_track_fiala_law_is_the_c_tire_law(tan_alpha):
    """The Python Fiala ratio of the single-track plant against tire.c's Fiala law (pure
    side slip), and hand values: s = 0.5 -> 1 - 0.5 + 0.25/3; sliding from s = 1 on."""
    params = tire.TireParams(80000.0, 1e5, 0.9, 0.3, 2e5, 1e3)
    fz = 4000.0
    _, fy = tire.tire_law(tire.TireLaw.FIALA, fz, 0.0, tan_alpha, params)
    linear = params.cornering_stiffness * tan_alpha
    assert -fy == pytest.approx(linear * _fiala_ratio(linear / (3 * 0.9 * fz)), rel=1e-12)
    assert _fiala_ratio(0.5) == pytest.approx(0.5 + 0.25 / 3)
    assert 3 * 3.0 * _fiala_ratio(3.0) == pytest.approx(1.0)  # F = 3 s mu F_z ratio = mu F_z


def test_fiala_single_track_is_linear_at_small_slip_and_saturates_at_mu_g():
    params = load_vehicle_params()
    results = {}
    for law in ("linear", "fiala"):
        for delta in (0.002, 0.2):
            plant = SingleTrackPlant(params, tire_law=law)
            plant.reset(Pose(0.0, 0.0, 0.0), 20.0)
            for _ in range(500):
                state = plant.step(delta, 0.01)
            results[law, delta] = state.ay
    # in the linear range Fiala falls below linear by s = |alpha| C / (3 mu F_z): 0.3 % here
    assert results["fiala", 0.002] == pytest.approx(results["linear", 0.002], rel=5e-3)
    assert results["fiala", 0.002] < results["linear", 0.002]
    mu_g = params.friction * GRAVITY
    assert results["linear", 0.2] > 1.5 * mu_g  # the linear model knows no limit
    assert 0.95 * mu_g < results["fiala", 0.2] <= mu_g  # both axles slide at the same a_y


def test_the_flag_reaches_the_cli_tables_and_leaderboard(cli, tmp_path):
    result = cli("run", LANE_STEP, "--plant", "single_track", "-c", "lqr", "-c", "cubic",
                 "--out", str(tmp_path))
    flags = [line for line in result.out.splitlines() if line.startswith("flag: ")]
    assert len(flags) == 1 and flags[0].startswith("flag: lqr: |a_y| > mu*g in 2 % of "
                                                   "samples (max 1.17 mu*g)")
    rows = pd.DataFrame([
        {"controller": "cubic", "status": "ok", "error": "", "friction_exceeded_fraction": 0.0,
         "a_y_over_mu_g_max": 0.6, **dict.fromkeys(("delta_max_deg", "t_s_s", "y_e_max_m",
                                                    "yaw_rate_max_deg_s", "a_y_max_m_s2"), 1.0)},
        {"controller": "lqr", "status": "ok", "error": "", "friction_exceeded_fraction": 0.0212,
         "a_y_over_mu_g_max": 1.17, **dict.fromkeys(("delta_max_deg", "t_s_s", "y_e_max_m",
                                                     "yaw_rate_max_deg_s", "a_y_max_m_s2"), 1.0)},
    ])
    table = table_tracking(rows, steady=False)
    assert list(table["status"]) == ["ok", "ok; |a_y| > mu*g in 2.12 % of samples (max 1.17 "
                                           "mu*g)"]
    assert "Beyond the friction limit (no tire gives this): LQR: |a_y| > mu*g" in \
        markdown_tracking(table, "T")
    from lkbench.study import leaderboard

    board = leaderboard.leaderboard(["stanley"], "single_track", tmp_path / "lb", workers=1)
    flagged = board[board["flag"] != ""]
    assert set(flagged["scenario"]) == {"iso3888_1"}  # 1.11 g (lane_change: 0.94 g)
    assert (flagged["friction_exceeded_fraction"] > 0).all()
    assert (board[board["flag"] == ""]["friction_exceeded_fraction"] == 0).all()


# --- single track: speeds and steps it can integrate ---------------------------------------

@pytest.mark.parametrize(("speed", "minimum"), [("1e-300", "1"), ("0.5", "1"), ("3", "5")])
def test_single_track_refuses_speeds_without_defined_slip_angles(cli, tmp_path, speed, minimum):
    """The plant's own bound (a scenario schema bound on speed_m_s may refuse first)."""
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                 "--set", f"speed_m_s={speed}",
                 "--set", f"plants.single_track.min_speed_m_s={minimum}",
                 "--out", str(tmp_path / "out"))
    assert_clean_failure(result, "speed", tmp_path / "out")
    plant = SingleTrackPlant(load_vehicle_params(), min_speed=float(minimum))
    with pytest.raises(LkbenchError, match=f"speed {float(speed):g} m/s is below "
                                           f"min_speed_m_s {minimum}: the slip angles"):
        plant.reset(Pose(0.0, 0.0, 0.0), float(speed))


def test_single_track_substeps_keep_rk4_stable_at_any_max_step():
    """At 2 m/s the fastest lateral mode is ~150 1/s: one RK4 step of 0.5 s would explode.
    The plant takes stable substeps and agrees with a fine integration."""
    params = load_vehicle_params()
    states = []
    for max_step in (1.0, 0.0005):
        plant = SingleTrackPlant(params, max_step=max_step)
        plant.reset(Pose(0.0, 0.0, 0.0), 2.0)
        for _ in range(10):
            state = plant.step(0.05, 0.5)
        states.append(state)
    coarse, fine = states
    assert coarse.yaw_rate == pytest.approx(fine.yaw_rate, rel=1e-6)
    assert coarse.y == pytest.approx(fine.y, rel=1e-6)


# --- multi-body: steps that can be integrated ---------------------------------------------

@pytest.mark.parametrize(("step", "message"), [
    ("0.00125", "must be at most 0.001 s, half the stiffest constraint time constant"),
    ("0.002", "must be at most 0.001 s"),
    ("5e-05", "Input should be greater than or equal to 0.0001"),
])
def test_a_timestep_the_model_cannot_be_integrated_at_is_refused(cli, tmp_path, step, message):
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                 "--set", f"plants.multibody.timestep_s={step}", "--out", str(out))
    assert_clean_failure(result, f"plants.multibody.timestep_s: {message}", out)


def test_the_refused_timestep_is_the_one_that_breaks_the_settled_start():
    """Why 1.25 ms is refused: built anyway, the car does not hold together (the checks
    that the option bound protects). 1 ms settles within 0.001 %."""
    with pytest.raises(RunFailed, match=r"the settled tire loads sum to \d+ N, \+\d+\.\d+ % off "
                                        r"the weight 15206 N \(limit 0.5 %\)"):
        MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions(timestep_s=0.00125))
    plant = MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())
    plant.reset(Pose(0.0, 0.0, 0.0), 22.0)
    weight = 1550.0 * 9.81
    assert abs(plant.tires.fz.sum() / weight - 1) < 1e-4


def test_tire_relaxation_needs_the_short_step(cli, tmp_path):
    vehicle = vehicle_file(tmp_path, relaxation="true")
    base = ["run", "lane_change", "-c", "cubic", "--plant", "multibody", "--json",
            "--set", f'vehicle_file="{vehicle}"']
    refused = cli(*base, "--out", str(tmp_path / "out"))
    assert_clean_failure(refused, "plants.multibody.timestep_s: must be at most 0.0005 s with "
                                  "tire relaxation (tire.relaxation = true", tmp_path / "out")
    runs = {}
    for step in (RELAXATION_TIMESTEP_S, RELAXATION_TIMESTEP_S / 2):
        result = cli(*base, "--set", f"plants.multibody.timestep_s={step}",
                     "--out", str(tmp_path / "ok"))
        assert result.code == 0, result.err
        runs[step] = json.loads(result.out)
    coarse, fine = runs[RELAXATION_TIMESTEP_S], runs[RELAXATION_TIMESTEP_S / 2]
    assert coarse["a_y_max_m_s2"] == pytest.approx(fine["a_y_max_m_s2"], rel=0.01)
    assert coarse["a_y_max_m_s2"] < 7.0  # not the 77 m/s^2 of the unstable 1 ms step


def test_at_the_refused_step_the_state_checks_end_the_unstable_run(tmp_path):
    """The option bound is the first line; the loop-closure check is the net behind it."""
    plant = MultibodyPlant(VehicleFile(vehicle_file(tmp_path, relaxation="true")),
                           Perturbation(), MultibodyOptions(timestep_s=0.001))
    plant.reset(Pose(0.0, 0.0, 0.0), 22.0)
    with pytest.raises(RunFailed, match="a kinematic loop is open by"):
        for k in range(1000):
            plant.step(math.radians(1.0) if k > 10 else 0.0, 0.01)


def test_relaxation_lag_is_backward_euler_and_stable_at_a_large_gain():
    """Steps of gain g = h V / sigma = 8 on a constant slip: backward Euler approaches the
    slip monotonically, tan a_r = tan a (1 - (1 + g)^-n). (The explicit update it replaced,
    tan a_r += g (tan a - tan a_r), swings by (1 - g)^n and diverges; it clamped g to 1.)"""
    from tests.test_tire import TIRE, _one_wheel

    model, data = _one_wheel()
    speed, v_lat = 20.0, 0.4
    sigma = model.opt.timestep * speed / 8.0
    tire.configure(model, ["wheel"], [replace(TIRE, relaxation_length=sigma)],
                   tire.TireLaw.LINEAR, min_speed=1.0)
    out = tire.TireOutputs(model, data)
    for n in range(1, 6):
        data.qpos[:3] = [0.0, 0.0, 0.31]
        data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        data.qvel[:6] = [speed, v_lat, 0.0, 0.0, speed / 0.31, 0.0]
        mujoco.mj_forward(model, data)  # one more step of the lag, same slip
        expected = -60000.0 * (1 - 9.0 ** -n) * v_lat / speed
        assert out.fy[0] == pytest.approx(expected, rel=1e-9)


# --- multi-body: the state checks ---------------------------------------------------------

LIMITS = validity.Limits(bump_m=0.1, rebound_m=0.1, crush_m=0.02, max_sideslip=math.radians(15))
WHEELS = ("wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr")


@pytest.mark.parametrize(("loads", "gap", "travel", "vy", "message"), [
    ([4000.0] * 4, 0.0006, [0.0] * 4, 0.0, "a kinematic loop is open by 0.60 mm"),
    ([4000.0, 0.0, 4000.0, 4000.0], 0.0, [0.0] * 4, 0.0, "wheel fr lifted off"),
    ([4000.0] * 4, 0.0, [0.0, 0.0, 0.121, 0.0], 0.0,
     "wheel rl is 121 mm up in bump at t=1.000 s: its bump stop (at 100 mm) is crushed "
     "beyond its 20 mm"),
    ([4000.0] * 4, 0.0, [0.0, 0.0, 0.0, -0.122], 0.0,
     "wheel rr is 122 mm down in rebound at t=1.000 s: its rebound stop (at 100 mm) is "
     "crushed beyond its 20 mm"),
    ([4000.0] * 4, 0.0, [0.0] * 4, -5.8, "the car spins: sideslip -16.2°"),
], ids=["loop", "lift-off", "bump", "rebound", "spin"])
def test_each_state_check_names_what_broke(loads, gap, travel, vy, message):
    with pytest.raises(RunFailed, match=re.escape(message)):
        validity.check_state(loads, gap, travel, vy, 20.0, WHEELS, LIMITS, 1.0)
    validity.check_state([4000.0] * 4, 0.0004, [0.119, -0.119, 0.0, 0.0], 5.3, 20.0, WHEELS,
                         LIMITS, 1.0)  # within every limit (on a stop): no error


def test_settled_loads_must_carry_the_weight():
    weight = 15000.0
    ok = np.array([3752.0] * 4)  # 0.05 % off
    validity.check_settled(ok, weight, 0.0, [0.0] * 4, WHEELS, LIMITS)
    with pytest.raises(RunFailed, match=r"sum to 15100 N, \+0.67 % off the weight 15000 N"):
        validity.check_settled(np.array([3775.0] * 4), weight, 0.0, [0.0] * 4, WHEELS, LIMITS)


def test_an_overloaded_car_that_crushes_its_bump_stops_is_refused_at_the_start(cli, tmp_path):
    """3000 kg (336 mm of travel before the stops) now runs on its stops; 5000 kg crushes
    them."""
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                 "--set", "perturbation.added_mass_kg=5000", "--out", str(tmp_path / "out"))
    assert result.code == 1
    assert result.err.strip() == ("error: multibody plant: wheel fl is 164 mm up in bump at "
                                  "the settled start: its bump stop (at 120 mm) is crushed "
                                  "beyond its 30 mm")
    assert not (tmp_path / "out").exists()


def test_60_m_s_ends_with_a_named_check_not_a_mujoco_warning(cli, tmp_path):
    result = cli("run", "lane_change", "-c", "lqr", "--plant", "multibody",
                 "--set", "speed_m_s=60", "--set", "controllers.lqr.preview_time_s=0.9",
                 "--out", str(tmp_path / "out"))  # L = 54 m
    assert result.code == 1
    assert result.err.startswith("error: multibody plant: ")
    assert "MuJoCo warning" not in result.err and len(result.err.strip().splitlines()) == 1


def _unchecked(overrides: dict, **limits: float):
    """The run with the state checks out of the way (``limits`` loosened), and its result."""
    return lkbench.run("lane_change", controller="lqr", plant="multibody",
                       overrides={"controllers.lqr.preview_time_s": INHERITED_PREVIEW_S,
                                  **overrides, **limits})


def test_a_spin_ends_the_run_at_the_first_sample_beyond_the_limit():
    free = _unchecked({}, **{"plants.multibody.max_sideslip_deg": 90.0}).timeseries
    sideslip = np.degrees(np.abs(np.arctan2(free["vy_m_s"], free["vx_m_s"])))
    first = float(free["time_s"][np.argmax(sideslip > 1.0)])
    assert 1.3 < sideslip.max() < 15.0  # the reference run: 1.48° (PAC2002), far from 15°
    with pytest.raises(RunFailed, match=rf"sideslip [+-]1\.\d° at t={first:.3f} s \(limit "
                                        r"max_sideslip_deg = 1\)"):
        _unchecked({}, **{"plants.multibody.max_sideslip_deg": 1.0})


def test_wheel_travel_is_the_wheel_height_in_the_chassis_frame(tmp_path):
    """The travel columns recomputed from the recorded qpos with quaternions (not the
    plant's rotation matrices), and a crushed bump stop ending the run at the first sample
    beyond it."""
    result = _unchecked({})
    frame, qpos = result.timeseries, result.trajectory.qpos
    context = result.scenario.plant_context("multibody")
    model = replay_model(context)
    data = mujoco.MjData(model)

    def heights() -> np.ndarray:
        mujoco.mj_kinematics(model, data)
        chassis = model.body("chassis").id
        inverse = np.empty(4)
        mujoco.mju_negQuat(inverse, data.xquat[chassis])
        out = []
        for wheel in WHEELS:
            local = np.empty(3)
            mujoco.mju_rotVecQuat(local, data.xpos[model.body(wheel).id] - data.xpos[chassis],
                                  inverse)
            out.append(local[2])
        return np.array(out)

    design = heights()
    columns = [f"travel_{w[-2:]}_m" for w in WHEELS]
    # the plant reads the positions MuJoCo computed at the start of the last physics step,
    # one timestep (1 ms) before the recorded qpos: they differ by at most that much travel
    rate = np.abs(np.diff(frame[columns].to_numpy(), axis=0)).max() / 0.01
    tolerance = 1.5 * 0.001 * rate
    assert tolerance < 5e-4
    for k in range(0, len(frame), 37):
        data.qpos[:] = qpos[k]
        assert np.allclose(heights() - design, frame.loc[k, columns].to_numpy(), atol=tolerance)
    data.qpos[:] = qpos[0]  # at rest after the reset: the same to the nanometre
    assert np.allclose(heights() - design, frame.loc[0, columns].to_numpy(), atol=1e-9)
    bump = frame[columns].to_numpy().max(axis=1)
    assert 0.03 < bump.max() < 0.12
    # a stop at 30 mm, too soft to hold (1 N/m), solid after 1 mm: the run ends at the
    # first sample beyond 31 mm
    first = float(frame["time_s"][np.argmax(bump > 0.031)])
    stop = vehicle_file(tmp_path, bump_travel_m=0.03, stop_stiffness_n_m=1.0, stop_crush_m=0.001)
    with pytest.raises(RunFailed, match=rf"mm up in bump at t={first:.3f} s: its bump stop "
                                        r"\(at 30 mm\) is crushed beyond its 1 mm"):
        _unchecked({"vehicle_file": str(stop)})


def test_drive_torque_and_power_are_limited_by_the_vehicle_file(tmp_path):
    free = _unchecked({}).timeseries
    assert np.abs(free["drive_torque_n_m"]).max() > 150.0  # 278 N m in this lane change
    torque = vehicle_file(tmp_path, max_drive_torque_n_m=60.0)
    held = _unchecked({"vehicle_file": str(torque)}).timeseries
    assert np.abs(held["drive_torque_n_m"]).max() == pytest.approx(60.0)
    assert held["vx_m_s"].min() < free["vx_m_s"].min()  # it cannot hold the speed as well
    power = vehicle_file(tmp_path, max_drive_power_w=1000.0)
    weak = _unchecked({"vehicle_file": str(power)}).timeseries
    radius = load_vehicle_params().rolling_radius  # the driven wheels' design radius
    wheel_power = weak["drive_torque_n_m"] / radius * weak["vx_m_s"].shift(1)
    assert wheel_power.max() <= 1000.0 * (1 + 1e-9) and wheel_power.max() > 990.0


@pytest.mark.parametrize(("override", "message"), [
    ("plants.multibody.settle_time_s=1000", "settle_time_s: Input should be less than or equal"),
    ("plants.multibody.speed_bandwidth_rad_s=100", "speed_bandwidth_rad_s: Input should be"),
    ("plants.multibody.max_sideslip_deg=0", "max_sideslip_deg: Input should be greater than"),
])
def test_plant_option_bounds(cli, tmp_path, override, message):
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                             "--set", override, "--out", str(out)), message, out)


def test_a_speed_loop_too_fast_for_the_control_period_is_refused(cli, tmp_path):
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                 "--set", "plants.multibody.speed_bandwidth_rad_s=20",
                 "--set", "control.rate_hz=20", "--out", str(out))
    assert_clean_failure(result, "the speed PI needs bandwidth * period <= 0.5", out)


def test_a_vehicle_file_without_the_new_tables_is_one_line(cli, tmp_path):
    text = GOOD_VEHICLE
    path = tmp_path / "old.toml"
    path.write_text(re.sub(r"\[powertrain\][^\[]*", "", text))
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", f'vehicle_file="{path}"', "--out", str(out)),
                         f"{path}: powertrain: required key is missing", out)


# --- the reference runs stay valid ----------------------------------------------------------

def test_the_paper_cases_closest_to_a_limit_pass_the_checks():
    """Fig. 9 (+500 kg) is the reference run nearest a stop; on the step of the reference
    with L = 20 m it reaches 109 mm of the 120 mm bump travel."""
    result = lkbench.run(LANE_STEP, controller="cubic", plant="multibody",
                         overrides={"perturbation.added_mass_kg": 500.0})
    travel = result.timeseries[[f"travel_{w[-2:]}_m" for w in WHEELS]].to_numpy()
    assert 0.10 < travel.max() < 0.12
    assert result.timeseries["loop_closure_max_m"].max() < 0.0005


def test_a_spin_before_leaving_the_lane_is_now_named():
    """The cubic law on the ISO 3888-1 course at 80 km/h on the multi-body car (PAC2002
    tires) spins out (-15.2° sideslip at 5.91 s; with the simple Magic Formula +15.2° at
    4.84 s) with its CG 1.0 m from the course's centre line."""
    with pytest.raises(RunFailed, match=r"the car spins: sideslip -15\.\d° at t=5\.9"):
        lkbench.run("iso3888_1", controller="cubic", plant="multibody")


@pytest.mark.parametrize(("override", "key"), [
    ("perturbation.cornering_stiffness_scale=1e9", "perturbation.cornering_stiffness_scale"),
    ("perturbation.added_mass_kg=6000", "perturbation.added_mass_kg"),
    ("perturbation.added_mass_x_m=10", "perturbation.added_mass_x_m"),
    ("perturbation.added_mass_z_m=-1e300", "perturbation.added_mass_z_m"),
])
def test_physical_bounds_of_the_perturbation(cli, tmp_path, override, key):
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", override, "--out", str(out)), f"{key}: Input should be", out)


def test_tire_data_the_single_track_plant_cannot_integrate_in_time_is_one_line(cli, tmp_path):
    """A cornering stiffness of 5e13 N/rad: RK4 would need 3.5e-10 s steps."""
    vehicle = vehicle_file(tmp_path, lky_front=5.2e13 / 52000 * 0.5819714)
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", f'vehicle_file="{vehicle}"', "--out", str(out)),
                         "its fastest lateral mode, 5.67e+09 1/s at 22 m/s, needs RK4 steps "
                         "of 3.53e-10 s, shorter than 0.0001 s", out)
