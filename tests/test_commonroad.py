"""Plant commonroad_mb: CommonRoad's multi-body model with lkbench's vehicle mapped onto it.

Checked against computations that do not use the mapping's own reasoning: the static
tire loads against the lumped axle loads, the steady yaw rate at low a_y against the
single-track closed form (which only holds if each axle got its own cornering
stiffness), the roll gradient against the quasi-static roll balance, the integration
step against a step four times shorter.
"""

from __future__ import annotations

import math
import sys

import pytest

from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.interfaces import Pose
from lkbench.registry import PlantContext, plant_factory
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, GRAVITY, Perturbation, load_vehicle_params
from lkbench.vehicle.single_track import steady_state_yaw_rate

pytest.importorskip("vehiclemodels")

SPEED = 22.0
DELTA = math.radians(10.0) / 16.0  # the J-turn's 10 deg case: 0.11 g


NOMINAL = Perturbation()


def _plant(perturbation: Perturbation = NOMINAL, **options: object):
    nominal = load_vehicle_params(DEFAULT_VEHICLE_FILE)
    return plant_factory("commonroad_mb")(
        PlantContext(DEFAULT_VEHICLE_FILE, nominal, perturbation, options))


def _steady(plant, delta: float = DELTA, duration: float = 4.0):
    plant.reset(Pose(0.0, 0.0, 0.0), SPEED)
    for _ in range(round(duration / 0.01)):
        state = plant.step(delta, 0.01)
    return state


LOADS = ("fz_fl_n", "fz_fr_n", "fz_rl_n", "fz_rr_n")


@pytest.mark.parametrize("perturbation", [Perturbation(),
                                          Perturbation(added_mass=200.0,
                                                       added_mass_position=(-1.0, 0.0, 0.2))])
def test_static_loads_are_the_lumped_axle_loads(perturbation):
    params = perturbation.apply(load_vehicle_params(DEFAULT_VEHICLE_FILE))
    state = _plant(perturbation).reset(Pose(1.0, 2.0, 0.3), SPEED)
    front = params.mass * GRAVITY * params.b / params.wheelbase / 2.0
    rear = params.mass * GRAVITY * params.a / params.wheelbase / 2.0
    loads = [state.extra[k] for k in LOADS]
    assert loads == pytest.approx([front, front, rear, rear], rel=1e-9)
    assert (state.x, state.y, state.yaw, state.vx, state.yaw_rate) == (1.0, 2.0, 0.3, SPEED, 0.0)


@pytest.mark.parametrize("perturbation", [Perturbation(),
                                          Perturbation(cornering_stiffness_scale=0.8),
                                          Perturbation(added_mass=200.0)])
def test_low_ay_yaw_rate_is_the_single_track_closed_form(perturbation):
    """K = 2.35 deg/g needs C_f = 52 and C_r = 80 kN/rad: with one tire for all wheels
    CommonRoad's car would be near neutral (yaw rate 5.0 deg/s instead of 2.9)."""
    params = perturbation.apply(load_vehicle_params(DEFAULT_VEHICLE_FILE))
    state = _steady(_plant(perturbation))
    assert state.yaw_rate == pytest.approx(steady_state_yaw_rate(params, SPEED, DELTA), rel=0.01)
    assert state.vx == pytest.approx(SPEED, abs=1e-3)
    assert state.steer == DELTA


def test_left_and_right_turns_are_mirror_images():
    left, right = _steady(_plant(), DELTA, 2.0), _steady(_plant(), -DELTA, 2.0)
    assert right.yaw_rate == pytest.approx(-left.yaw_rate, rel=2e-3)
    assert left.ay > 0 and left.extra["roll_rad"] > 0  # ISO 8855: leans right in a left turn
    assert left.extra["fz_fr_n"] > left.extra["fz_fl_n"]  # the outer wheels carry more
    assert left.extra["fz_rr_n"] > left.extra["fz_rl_n"]


def test_roll_gradient_is_the_quasi_static_roll_balance():
    """phi / a_y = m_s h' / (K - m_s g h'): springs + stabilizer in series with the tires
    per axle, h' the sprung CG above the roll axis. Neglects the unsprung masses' own
    roll (+6 % here); a wrong sign of CommonRoad's auxiliary roll stiffness is +40 %."""
    plant = _plant()
    p = plant.params
    wheelbase = p.a + p.b
    axles = [(p.K_sf * p.T_f**2 / 2 - p.K_tsf, p.T_f), (p.K_sr * p.T_r**2 / 2 - p.K_tsr, p.T_r)]
    stiffness = sum(1.0 / (1.0 / k + 2.0 / (p.K_zt * t**2)) for k, t in axles)
    arm = (p.b * (p.h_s - p.h_raf) + p.a * (p.h_s - p.h_rar)) / wheelbase
    load = p.m_s * GRAVITY * arm
    expected = math.degrees(load / (stiffness - load))
    state = _steady(plant, 3.0 * DELTA, 3.0)
    measured = math.degrees(state.extra["roll_rad"]) / (state.ay / GRAVITY)
    assert measured == pytest.approx(expected, rel=0.10)


def test_rk4_at_the_default_step_has_converged():
    coarse = _steady(_plant(), 3.4 * DELTA, 1.5)
    fine = _steady(_plant(timestep_s=0.00025), 3.4 * DELTA, 1.5)
    assert coarse.yaw_rate == pytest.approx(fine.yaw_rate, rel=1e-6)
    assert coarse.y == pytest.approx(fine.y, rel=1e-6)


def test_a_spin_ends_the_run():
    plant = _plant(max_sideslip_deg=0.2)
    pattern = r"the car spins: sideslip [+-]0\.2° at t=\S+ s \(limit max_sideslip_deg = 0\.2\)"
    with pytest.raises(RunFailed, match=pattern):
        _steady(plant, 5.0 * DELTA, 3.0)


def test_bad_options_and_speeds_are_one_line_errors():
    with pytest.raises(ConfigError, match=r"plants\.commonroad_mb\.timestep"):
        _plant(timestep_s=0.1)
    with pytest.raises(ConfigError, match=r"plants\.commonroad_mb\.typo"):
        _plant(typo=1)
    with pytest.raises(LkbenchError, match="below min_speed_m_s"):
        _plant().reset(Pose(0.0, 0.0, 0.0), 2.0)


def test_a_missing_extra_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "vehiclemodels.vehicle_dynamics_mb", None)
    with pytest.raises(LkbenchError, match=r"pip install 'lkbench\[commonroad\]'"):
        _plant()


def test_lane_change_runs_closed_loop(cli, tmp_path):
    result = cli("run", "lane_change", "--plant", "commonroad_mb", "-c", "lqr",
                 "--out", str(tmp_path))
    assert result.code == 0, result.err
    assert "lqr" in result.out and "failed" not in result.out
