"""Pure pursuit, Stanley and LQR against hand computations and independent solvers, and
their behaviour on the scenarios with their own preview and tuning."""

import math

import control
import numpy as np
import pytest

from lkbench.control.lqr import LqrOptions, discrete_lqr_gain, error_dynamics, feedforward
from lkbench.control.pure_pursuit import PurePursuitOptions, pure_pursuit_steering
from lkbench.control.stanley import StanleyController, StanleyOptions
from lkbench.interfaces import Measurement
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup
from lkbench.sim.runner import run_one
from lkbench.vehicle.params import load_vehicle_params

PARAMS = load_vehicle_params()


def _measurement(**values):
    base = dict(time=0.0, lateral_offset_cg=0.0, yaw_error_cg=0.0, preview_offset=0.0,
                preview_yaw_error=0.0, target_heading=0.0, preview_curvature=0.0,
                preview_distance=20.0, speed=22.0)
    return Measurement(**(base | values))


def test_pure_pursuit_by_hand():
    # target 20 m ahead, 1 m left: alpha = atan(1/20), l_d = sqrt(401)
    alpha, ld = math.atan(1 / 20), math.sqrt(401)
    assert pure_pursuit_steering(alpha, ld, 2.75) == pytest.approx(
        math.atan(2 * 2.75 * math.sin(alpha) / ld))
    # on a circle of radius R through the target the law returns the Ackermann angle atan(l/R)
    R = 300.0
    chord_angle = 0.04
    ld = 2 * R * math.sin(chord_angle)
    assert pure_pursuit_steering(chord_angle, ld, 2.75) == pytest.approx(math.atan(2.75 / R))


def test_stanley_by_hand():
    ctl = StanleyController(1.2, StanleyOptions(gain_1_s=2.0, softening_speed_m_s=1.0))
    m = _measurement(lateral_offset_cg=0.5, yaw_error_cg=0.02, speed=22.0)
    front = 0.5 + 1.2 * math.tan(0.02)
    assert ctl.update(m, 0.01) == pytest.approx(0.02 + math.atan(2.0 * front / 23.0))


def test_lqr_gain_matches_python_control_dlqr():
    A, B = error_dynamics(PARAMS, 22.0)
    Q, R = np.diag([1.0, 0.0, 1.0, 0.0]), np.array([[200.0]])
    K = discrete_lqr_gain(A, B, Q, R, 0.01)
    sysd = control.c2d(control.ss(A, B, np.eye(4), 0), 0.01, method="zoh")
    K_ref, _, poles = control.dlqr(sysd.A, sysd.B, Q, R)
    np.testing.assert_allclose(K, K_ref, rtol=1e-8)
    assert np.all(np.abs(poles) < 1.0)


def test_lqr_error_model_matches_the_single_track_steady_state():
    # With delta held, the error model's steady yaw-rate/curvature must agree with the
    # single-track model: on a circle of curvature k driven with delta_ff, e1 = 0.
    u, k = 22.0, 1 / 300.0
    A, B = error_dynamics(PARAMS, u)
    K = discrete_lqr_gain(A, B, np.diag([1.0, 0, 1.0, 0]), np.array([[200.0]]), 0.01)
    ff = feedforward(PARAMS, u, float(K[0, 2]), k)
    # Rajamani Eq. 2.45 disturbance input: the desired yaw rate u*k
    p = PARAMS
    cf, cr, m, iz, a, b = (p.cornering_stiffness_front, p.cornering_stiffness_rear, p.mass,
                           p.yaw_inertia, p.a, p.b)
    B2 = np.array([0.0, -2 * (cf * a - cr * b) / (m * u) - u, 0.0,
                   -2 * (cf * a**2 + cr * b**2) / (iz * u)])
    # closed loop x' = (A - B K) x + B ff + B2 u k = 0 in steady state
    x = np.linalg.solve(A - B @ K, -(B[:, 0] * ff + B2 * u * k))
    assert x[0] == pytest.approx(0.0, abs=1e-9)  # no lateral offset
    assert x[2] != 0.0  # a steady heading error remains (the sideslip)


# The scenario behaviour of the baselines (docs/controllers.md, "Preview and tuning").
BASELINES = ("lqr", "pure_pursuit", "stanley")
STEERING_THRESHOLD_RAD = math.radians(0.1)
MAX_LEAD_S = 0.5  # a driver's anticipation of a path; at L = 54 m the inherited one is 2.5 s
WRONG_WAY_M = 0.03


def _run(scenario: str, controller: str, overrides: list[str] | None = None):
    loaded = load_scenario(scenario, overrides)
    result = run_one(loaded, RunSetup("single_track", controller, loaded.spec.seed))
    return result.timeseries, result.metrics, result.tuning


def _steering_lead(frame) -> float:
    """Seconds between the first |delta| above the threshold and the CG reaching the first
    curved lane (the shift or the curve)."""
    time = frame["time_s"].to_numpy()
    enter = time[np.argmax(np.abs(frame["lane_curvature_1_m"].to_numpy()) > 0.0)]
    steering = np.abs(frame["steer_cmd_rad"].to_numpy()) > STEERING_THRESHOLD_RAD
    return float(enter - time[np.argmax(steering)])


@pytest.mark.parametrize("speed", [10.0, 22.0, 30.0])
@pytest.mark.parametrize("controller", BASELINES)
def test_baseline_neither_anticipates_nor_swings_the_wrong_way_on_the_lane_change(
        controller, speed):
    frame, metrics, _ = _run("lane_change", controller, [f"speed_m_s={speed}"])
    assert _steering_lead(frame) <= MAX_LEAD_S
    # the distance of the CG from the target lane (3.5 m to the left) never grows
    to_target = np.abs(3.5 - (frame["y_m"] - frame["y_m"].iloc[0]).to_numpy())
    assert to_target.max() <= to_target[0] + WRONG_WAY_M
    assert metrics["t_s_s"] < 5.0  # it does reach the new lane


@pytest.mark.parametrize("controller", BASELINES)
def test_baseline_stays_within_friction_on_the_calibrated_lane_change(controller):
    _, metrics, _ = _run("lane_change", controller)
    assert metrics["a_y_over_mu_g_max"] < 1.0


@pytest.mark.parametrize("scenario", ["circle_300", "iso3888_1"])
@pytest.mark.parametrize("controller", BASELINES)
def test_baseline_keeps_its_lane_until_the_first_turn(controller, scenario):
    # both courses turn left first: before the CG gets there it must not drift right
    frame, _, _ = _run(scenario, controller)
    assert _steering_lead(frame) <= MAX_LEAD_S
    enter = np.argmax(np.abs(frame["lane_curvature_1_m"].to_numpy()) > 0.0)
    assert frame["lane_offset_m"].iloc[:enter].min() >= -WRONG_WAY_M


@pytest.mark.parametrize(("controller", "options"), [
    ("lqr", LqrOptions()), ("pure_pursuit", PurePursuitOptions())])
def test_baseline_preview_is_its_own_time_times_the_speed(controller, options):
    # not the scenario's L = 54 m; and a scenario's [controllers.<name>] table overrides it
    _, _, tuning = _run("lane_change", controller, ["speed_m_s=30"])
    assert tuning["preview_distance_m"] == pytest.approx(30.0 * options.preview_time_s)
    assert tuning["preview_time_s"] == options.preview_time_s
    _, _, tuning = _run("lane_change", controller,
                        [f"controllers.{controller}.preview_time_s=0.3"])
    assert tuning["preview_distance_m"] == pytest.approx(22.0 * 0.3)


def test_stanley_reads_no_preview():
    _, _, tuning = _run("lane_change", "stanley")
    assert tuning == {"preview_distance_m": 0.0, **StanleyOptions().model_dump()}
