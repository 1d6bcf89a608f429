"""Design models, the registered H∞ controllers, their anti-windup and the design report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest

from lkbench.control import hinf, plants
from lkbench.control.context import DEFAULT_STEERING
from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.interfaces import Measurement
from lkbench.registry import ControllerContext, controller_factory
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup, simulate
from lkbench.sim.runner import run_one
from lkbench.study import design
from lkbench.vehicle.params import load_vehicle_params

SPEED = 22.0
PREVIEW = 10.0
DT = 0.01
REPO = Path(__file__).resolve().parents[1]
LONG_CIRCLE = REPO / "tests" / "circle_300_then_straight.toml"
LANE_STEP = REPO / "tests" / "lane_step_20m.toml"
"""The lane change as a step of the reference (L = 20 m): it saturates the rate limit."""
BAND = 0.07
"""Settling band [m] of the scenarios."""


@pytest.fixture(scope="module")
def context() -> ControllerContext:
    return ControllerContext(load_vehicle_params(), SPEED, PREVIEW, DT)


def measurement(**values: float) -> Measurement:
    fields = dict(
        time=0.0,
        lateral_offset_cg=0.0,
        yaw_error_cg=0.0,
        preview_offset=0.0,
        preview_yaw_error=0.0,
        target_heading=0.0,
        preview_curvature=0.0,
        preview_distance=PREVIEW,
        speed=SPEED,
    )
    fields.update(values)
    return Measurement(**fields)


def test_steady_turn_yaw_error_matches_the_textbook_sideslip(context):
    """On a steady turn ψ_e = β + Lρ with β/ρ = b − m a u²/(2 C_r l) (per-tire C_r)."""
    v = context.vehicle
    beta_per_rho = v.b - v.mass * v.a * SPEED**2 / (2 * v.cornering_stiffness_rear * v.wheelbase)
    loop = design.curvature_responses(context)[hinf.PROPOSED]
    _, psi_per_rho = np.real(ct.dcgain(loop)).ravel()
    assert psi_per_rho == pytest.approx(PREVIEW + beta_per_rho, rel=1e-6)


def test_preview_offset_row_is_consistent_with_the_cg_row(context):
    """d/dt (y_cg + Lψ_e − ρL²/2) at constant ρ equals the Eq. 21 preview row."""
    cg = plants.proposed_model(context.vehicle, SPEED, PREVIEW, "cg")
    preview = plants.proposed_model(context.vehicle, SPEED, PREVIEW, "preview")
    rate_of_y_e = cg.A[3] + PREVIEW * cg.A[2]
    assert np.allclose(rate_of_y_e, preview.A[3])
    assert cg.B[3, 0] + PREVIEW * cg.B[2, 0] == pytest.approx(preview.B[3, 0])


@pytest.mark.parametrize("name", [hinf.PROPOSED, hinf.HEADING])
def test_controller_steers_towards_the_lane(context, name):
    controller = controller_factory(name)(context)
    controller.reset()
    # lane 0.5 m to the left everywhere: held, the command must turn left (ideal actuator)
    deltas = [0.0]
    for _ in range(200):
        reading = measurement(lateral_offset_cg=0.5, preview_offset=0.5, target_heading=0.05,
                              steer_applied=deltas[-1])
        deltas.append(controller.update(reading, DT))
    assert all(np.isfinite(deltas))
    assert deltas[-1] > 0.0


@pytest.mark.parametrize("name", [hinf.PROPOSED, hinf.HEADING])
def test_anti_windup_is_silent_without_saturation(context, name):
    """With the applied angle equal to the command, the controller is the linear design."""
    with_aw = controller_factory(name)(context)
    without = controller_factory(name)(ControllerContext(
        context.vehicle, SPEED, PREVIEW, DT, {"anti_windup": False}))
    rng = np.random.default_rng(1)
    last = 0.0
    for _ in range(100):
        values = dict(lateral_offset_cg=rng.normal(0, 0.1), target_heading=rng.normal(0, 0.01),
                      preview_yaw_error=rng.normal(0, 0.01))
        last = with_aw.update(measurement(**values, steer_applied=last), DT)
        assert last == pytest.approx(without.update(measurement(**values), DT), abs=1e-12)


def test_anti_windup_gain_gives_a_stable_observer(context):
    for name in (hinf.PROPOSED, hinf.HEADING):
        system = hinf._discrete(hinf.design_spec(name, context)).system
        gain = hinf.anti_windup_gain(system)
        observer = np.asarray(system.A) - gain @ np.asarray(system.C)
        assert np.max(np.abs(np.linalg.eigvals(observer))) < 1.0


@pytest.mark.usefixtures("fresh_designs")
def test_design_is_cached_and_so_is_a_failure(context, monkeypatch):
    """The synthesis runs once per distinct design, a failed one too (counted, not timed)."""
    calls = []
    synthesize = hinf.synthesize

    def counted(*args, **kwargs):
        calls.append(args)
        return synthesize(*args, **kwargs)

    monkeypatch.setattr(hinf, "synthesize", counted)
    for _ in range(2):
        controller_factory(hinf.PROPOSED)(context)
    assert len(calls) == 1
    failing = ControllerContext(context.vehicle, SPEED, PREVIEW, DT,
                                {"backoff": 0.0, "sensor_noise_yaw_deg": 1e-9})
    monkeypatch.setattr(hinf, "FALLBACK_BACKOFFS", ())
    errors = []
    for _ in range(2):
        with pytest.raises(LkbenchError) as error:
            hinf.design(hinf.design_spec(hinf.HEADING, failing))
        errors.append(error.value)
    assert len(calls) == 2 and str(errors[0]) == str(errors[1]) and errors[0] is not errors[1]


def test_wrong_step_is_refused(context):
    controller = controller_factory(hinf.HEADING)(context)
    with pytest.raises(LkbenchError, match="discretised"):
        controller.update(measurement(), 2 * DT)


def test_bad_option_names_the_key(context):
    bad = ControllerContext(context.vehicle, SPEED, PREVIEW, DT, {"offset_point": "rear"})
    with pytest.raises(ConfigError, match=r"controllers\.proposed_hinf\.offset_point"):
        controller_factory(hinf.PROPOSED)(bad)
    unknown = ControllerContext(context.vehicle, SPEED, PREVIEW, DT, {"gain": 1.0})
    with pytest.raises(ConfigError, match="gain"):
        controller_factory(hinf.HEADING)(unknown)


def test_design_report_and_figure(context, tmp_path):
    report = design.design_report(hinf.PROPOSED, context)
    for key in (
        "gamma_opt",
        "gamma",
        "closed_loop_hinf_norm",
        "controller_order",
        "closed_loop_stable",
        "closed_loop_poles",
        "controller_poles",
        "controller_stable",
        "sampled_loop_stable",
        "controller_gain",
        "solve_time_s",
    ):
        assert key in report
    assert report["closed_loop_stable"]
    assert report["closed_loop_hinf_norm"] <= report["gamma"] * (1 + 1e-3)
    assert report["gamma_opt"] == pytest.approx(475200.0, rel=1e-4)
    path = design.write_bode_figure(context, tmp_path / "fig6.png")
    assert path.stat().st_size > 10_000


@pytest.mark.parametrize("name", [hinf.HEADING, hinf.PROPOSED])
def test_designs_at_the_lane_change_settings_pass_every_check(name):
    """22 m/s, the scenario's L and rate: stable controller and loops, γ <= 1.1 γ_opt (the
    proposed design takes the first fallback back-off); heading strictly proper, proposed
    with the direct gain of its residualised fast mode."""
    scenario = load_scenario("lane_change")
    context = design.scenario_context(scenario, name)
    report = design.design_report(name, context)
    assert report["preview_distance_m"] == scenario.spec.control.preview_distance_m
    assert report["controller_stable"] and report["closed_loop_stable"]
    assert report["sampled_loop_stable"]
    assert report["controller_strictly_proper"] == (name == hinf.HEADING)
    assert report["gamma"] == pytest.approx((1 + report["backoff"]) * report["gamma_opt"])
    assert report["backoff"] == (0.05 if name == hinf.HEADING else 0.1)
    assert report["closed_loop_hinf_norm"] <= report["gamma"]
    assert report["paper_closed_loop_hinf_norm"] <= report["closed_loop_hinf_norm"]
    assert report["vehicle_loop_slowest_mode_rad_s"] > 0.05
    poles = [complex(re, im) for re, im in report["controller_poles"]]
    assert len(poles) == report["controller_order"] and all(p.real < 0 for p in poles)
    gains = report["controller_gain"]["sigma_max"]
    controller = hinf.design(hinf.design_spec(name, context)).controller
    assert gains[-1] == pytest.approx(np.linalg.norm(np.atleast_2d(controller(100j)), 2),
                                      rel=1e-9)


def test_design_command(cli, tmp_path):
    result = cli("design", "heading_hinf", "--json", "--out", str(tmp_path))
    assert result.code == 0, result.err
    report = json.loads(result.out)
    assert report["closed_loop_stable"] and report["controller_stable"]
    assert report["sampled_loop_stable"] and report["sampled_loop_spectral_radius"] < 1.0
    assert len(report["controller_poles"]) == report["controller_order"]
    assert len(report["controller_gain"]["sigma_max"]) == 4
    assert (tmp_path / "circle_300_fig6_bode.png").exists()


def test_design_command_refuses_a_non_hinf_controller(cli, tmp_path):
    result = cli("design", "cubic", "--out", str(tmp_path))
    assert result.code == 2
    assert "not an H∞ controller" in result.err


def test_controllers_learn_the_limits_and_the_applied_angle(monkeypatch):
    """Recomputed here: the applied angle is the command rate- and angle-limited."""
    from tests.plugins.recording import Recorder

    monkeypatch.chdir(REPO)
    Recorder.contexts.clear()
    Recorder.log.clear()
    scenario = load_scenario("lane_change", ["duration_s=1.0", "control.max_steer_deg=5.0",
                                             "control.max_steer_rate_deg_s=20.0"])
    simulate(scenario, RunSetup("single_track", "tests.plugins.recording:Recorder", 0))
    (context,) = Recorder.contexts
    max_angle, max_rate = math.radians(5.0), math.radians(20.0)
    assert context.steering.max_angle == pytest.approx(max_angle)
    assert context.steering.max_rate == pytest.approx(max_rate)
    assert DEFAULT_STEERING.max_angle == pytest.approx(math.radians(30.0))
    applied = 0.0
    assert Recorder.log[0][0].steer_applied == 0.0
    for (_, command), (after, _) in zip(Recorder.log, Recorder.log[1:], strict=False):
        step = max_rate * scenario.control_dt
        applied = min(max(command, applied - step, -max_angle), applied + step, max_angle)
        assert after.steer_applied == pytest.approx(applied, abs=1e-15)
    assert max(abs(m.steer_applied) for m, _ in Recorder.log) > 0.5 * max_angle


def test_a_rate_saturating_lane_change_settles_with_anti_windup_only():
    """The 3.5 m step with the steering rate limited to 5 °/s: heading_hinf's command runs
    ahead of the actuator; without anti-windup the loop diverges, with it the lane change
    settles."""
    def scenario(windup: bool):
        return load_scenario(str(LANE_STEP), [
            f"controllers.heading_hinf.anti_windup={str(windup).lower()}",
            "control.max_steer_rate_deg_s=5.0"])
    result = run_one(scenario(True), RunSetup("single_track", hinf.HEADING, 0))
    frame = result.timeseries
    assert np.max(np.abs(frame["steer_cmd_rad"] - frame["steer_rad"])) > 0.1  # it saturates
    assert math.isfinite(result.metrics["t_s_s"])
    with pytest.raises(RunFailed, match="diverged"):
        run_one(scenario(False), RunSetup("single_track", hinf.HEADING, 0))


@pytest.mark.parametrize("name", ["cubic", hinf.HEADING, hinf.PROPOSED])
def test_long_circle_then_straight_ends_in_the_band(name):
    """60 s: 43 s on the 300 m circle, then a straight. No drift, no windup."""
    result = run_one(load_scenario(str(LONG_CIRCLE)), RunSetup("single_track", name, 0))
    offset = result.timeseries["lane_offset_m"].to_numpy()
    assert abs(offset[-1]) < BAND
    assert np.max(np.abs(offset[-100:])) < BAND


def test_heading_lane_change_settles_on_the_multibody_plant():
    result = run_one(load_scenario(str(LANE_STEP)), RunSetup("multibody", hinf.HEADING, 0))
    assert math.isfinite(result.metrics["t_s_s"])
    assert result.metrics["y_e_max_m"] < 0.5
