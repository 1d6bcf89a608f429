"""Standard manoeuvres (ISO 7401, FMVSS 126 sine with dwell, ISO 4138) on both plants.

Every metric is checked against a computation that does not share the plant's code:
closed forms of the linear single-track model, its exact (matrix-exponential) time
response from ``scipy.signal.lsim``, and closed forms of a second-order system.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import tomli_w
from scipy.optimize import brentq
from typer.testing import CliRunner

from lkbench.cli import app
from lkbench.control.plants import single_track_matrices
from lkbench.errors import ConfigError, LkbenchError, RunFailed
from lkbench.maneuvers.open_loop import ramp_step
from lkbench.maneuvers.procedure import MANEUVER_DIR, load_maneuver, run_maneuver
from lkbench.maneuvers.response import step_characteristics
from lkbench.maneuvers.sine_with_dwell import (
    SineWithDwellSpec,
    completion_of_steer,
    fmvss_amplitudes,
    sine_with_dwell,
    swd_metrics,
)
from lkbench.maneuvers.steady_circular import gradients
from lkbench.maneuvers.step_steer import StepSteerSpec, linear_amplitude_deg, step_metrics
from lkbench.outputs import MARKER
from lkbench.validation import read_toml
from lkbench.vehicle.linear_response import linear_response
from lkbench.vehicle.params import GRAVITY, load_vehicle_params
from lkbench.vehicle.vehicle_file import VehicleFile

VEHICLE = load_vehicle_params()
FINE_DT = 0.001
MODELS = [{"label": "multibody", "plant": "multibody"},
          {"label": "multibody_magic_formula", "plant": "multibody",
           "options": {"tire_law": "magic_formula"}},
          {"label": "single_track", "plant": "single_track"}]
"""Both plants, and the multi-body car on the simple Magic Formula: the single-track
model's tires (C_alpha at the static loads, no aligning moment), which the linear closed
forms describe; the default multi-body tire (PAC2002) adds what they lack."""


def _rolling_understeer() -> float:
    """The understeer gradient [rad/(m/s^2)] the rolling resistance adds: the outer
    wheels' extra load gives a yaw moment against the turn, f_r m h a_y (the lateral load
    transfer's moment m a_y h times f_r), which the axles balance with dF_yf = -dF_yr =
    M / l: f_r m h (1/C_F + 1/C_R) / l (C_F, C_R per axle)."""
    v = VEHICLE
    f_r = VehicleFile().spec.resistance.rolling_resistance_coefficient
    moment = f_r * v.mass * v.cg_height / v.wheelbase
    return moment * (1 / (2 * v.cornering_stiffness_front) + 1 / (2 * v.cornering_stiffness_rear))


def _aligning_understeer() -> float:
    """The understeer gradient [rad/(m/s^2)] of the PAC2002 tire's pneumatic trail
    (Gillespie's aligning-torque understeer): the trails t move the axle forces back,
    a -> a - t_f, b -> b + t_r, so to first order K grows by m/l (t_r/C_F + t_f/C_R);
    t = F_z (QDZ1 + QDZ2 dfz) R0/F_z0 LTR at zero slip and the static loads (the .tir's
    closed form)."""
    v = VEHICLE
    tir = VehicleFile().tir
    q = tir.coefficients
    fz0 = q["FNOMIN"] * q.get("LFZO", 1.0)
    weight = v.mass * GRAVITY / (2 * v.wheelbase)

    def trail(fz: float) -> float:
        dfz = (fz - fz0) / fz0
        return (fz * (q["QDZ1"] + q.get("QDZ2", 0.0) * dfz) * tir.unloaded_radius / fz0
                * q.get("LTR", 1.0))

    t_f, t_r = trail(weight * v.b), trail(weight * v.a)
    return v.mass / v.wheelbase * (t_r / (2 * v.cornering_stiffness_front)
                                   + t_f / (2 * v.cornering_stiffness_rear))


def _variant(tmp: Path, name: str, **changes: Any) -> Path:
    """A copy of a shipped manoeuvre file with some keys changed (one file per change)."""
    data = read_toml(MANEUVER_DIR / f"{name}.toml") | changes
    path = tmp / f"{name}_{len(list(tmp.glob('*.toml')))}.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    return path


def _linear_run(profile: Any, speed: float, duration: float, sample: float) -> pd.DataFrame:
    """The steering profile itself (not held per sample, as the plants get it) through
    the exact linear response on a 1 ms grid, sampled like the plants' logs."""
    t = np.arange(0.0, duration + FINE_DT / 2, FINE_DT)
    wheel = np.array([profile(x) for x in t])
    response = linear_response(VEHICLE, speed, t, np.radians(wheel) / VEHICLE.steering_ratio)
    keep = np.arange(round(sample / FINE_DT), len(t), round(sample / FINE_DT))
    return pd.DataFrame({
        "time_s": t[keep], "steering_wheel_deg": wheel[keep],
        "yaw_rate_deg_s": np.degrees(response.yaw_rate[keep]), "ay_m_s2": response.ay[keep],
        "sideslip_deg": np.degrees(np.arctan2(response.v[keep], speed)),
        "y_m": response.y[keep],
    })  # fmt: skip


# ---------------------------------------------------------------- step response metrics
def test_step_characteristics_match_second_order_closed_forms() -> None:
    zeta, omega, t0 = 0.4, 8.0, 0.3
    wd = omega * math.sqrt(1 - zeta**2)

    def y(tau: np.ndarray | float) -> np.ndarray | float:
        tau = np.maximum(tau, 0.0)
        return 1 - np.exp(-zeta * omega * tau) * (
            np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))

    t = np.arange(0.0, 6.0, 1e-4)
    c = step_characteristics(t, 2.5 * y(t - t0), t0, steady_from=5.0)
    assert c.steady == pytest.approx(2.5, rel=1e-6)
    assert c.peak_response_time == pytest.approx(math.pi / wd, abs=2e-4)
    assert c.overshoot == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)),
                                        rel=1e-4)
    t90 = brentq(lambda tau: y(tau) - 0.9, 1e-6, math.pi / wd)
    t10 = brentq(lambda tau: y(tau) - 0.1, 1e-6, t90)
    assert c.response_time == pytest.approx(t90, abs=2e-4)
    assert c.rise_time == pytest.approx(t90 - t10, abs=2e-4)


# ---------------------------------------------------------------- ISO 7401 step steer
# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("maneuvers")


@pytest.fixture(scope="module")
def step_steer(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    folder = tmp_path_factory.mktemp("step")
    return run_maneuver(str(_variant(folder, "iso7401_step_steer", models=MODELS)),
                        folder / "out")


def test_step_steer_reaches_the_target_lateral_acceleration(step_steer: dict) -> None:
    for model in ("multibody", "single_track"):
        for direction, sign in (("left", 1), ("right", -1)):
            values = step_steer["models"][model][direction]
            assert sign * values["ay_steady_m_s2"] == pytest.approx(4.0, rel=0.011)


def test_single_track_step_steer_matches_the_exact_linear_response(step_steer: dict) -> None:
    spec: StepSteerSpec = load_maneuver("iso7401_step_steer").spec
    values = step_steer["models"]["single_track"]["left"]
    amplitude = values["steering_wheel_amplitude_deg"]
    reference = step_metrics(spec, _linear_run(
        ramp_step(amplitude, spec.steer_start_s, spec.steer_ramp_s),
        spec.speed_m_s, spec.duration_s, spec.sample_time_s), amplitude)
    # a_y is the period mean extended by half a period (lkbench.vehicle.kinematics), exact
    # to O(dt^2): here 2e-5 of the steady value at 100 Hz, 0.002 points of an overshoot in %
    ay_overshoot_tol = 3e-3
    for key, expected in reference.items():
        if key.endswith("time_s"):
            assert values[key] == pytest.approx(expected, abs=1e-3), key
        elif key == "ay_overshoot_pct":
            assert values[key] == pytest.approx(expected, abs=ay_overshoot_tol), key
        else:
            assert values[key] == pytest.approx(expected, rel=2e-3, abs=1e-3), key


def test_step_steer_steady_gains_against_the_closed_form(step_steer: dict) -> None:
    """r/delta_H = u / ((l + K u^2) i_s); within 0.2 % (single track), 5 % (multi-body on
    the simple Magic Formula; -3.9 % measured). The default PAC2002 car has 11.2 % less
    gain (0.2564 vs 0.2887 1/s): at 0.4 g its aligning-torque understeer and its
    degressive K_y(F_z) under load transfer add to K; band 5-15 % less, and less than the
    simple law's."""
    u = load_maneuver("iso7401_step_steer").spec.speed_m_s
    yaw_gain = u / (VEHICLE.wheelbase + VEHICLE.understeer_gradient * u**2)
    yaw_gain_deg = yaw_gain / VEHICLE.steering_ratio  # deg/s per steering-wheel deg
    for model, tolerance in (("single_track", 2e-3), ("multibody_magic_formula", 0.05)):
        for direction in ("left", "right"):
            values = step_steer["models"][model][direction]
            assert values["yaw_rate_gain_1_s"] == pytest.approx(yaw_gain_deg, rel=tolerance)
            assert values["ay_gain_m_s2_deg"] == pytest.approx(
                math.radians(u * yaw_gain_deg), rel=tolerance)
    for direction in ("left", "right"):
        pac = step_steer["models"]["multibody"][direction]["yaw_rate_gain_1_s"]
        simple = step_steer["models"]["multibody_magic_formula"][direction]["yaw_rate_gain_1_s"]
        assert 0.85 * yaw_gain_deg < pac < 0.95 * yaw_gain_deg and pac < simple
    assert linear_amplitude_deg(VEHICLE, u, 4.0) == pytest.approx(
        step_steer["models"]["single_track"]["left"]["steering_wheel_amplitude_deg"], rel=1e-9)


def test_multibody_step_steer_transients_near_the_linear_model(step_steer: dict) -> None:
    """Roll, load transfer and compliance slow the multi-body car: within 25 % of the
    linear model's response time; the same in both directions."""
    linear = step_steer["models"]["single_track"]["left"]
    left, right = (step_steer["models"]["multibody"][d] for d in ("left", "right"))
    for key in ("yaw_rate_response_time_s", "ay_response_time_s"):
        assert left[key] == pytest.approx(linear[key], rel=0.25), key
        assert right[key] == pytest.approx(left[key], rel=5e-3), key
    assert 0.0 < left["yaw_rate_overshoot_pct"] < 2 * linear["yaw_rate_overshoot_pct"]


# ---------------------------------------------------------------- sine with dwell
def test_sine_with_dwell_profile() -> None:
    spec = SineWithDwellSpec(name="x", procedure="sine_with_dwell")
    profile = sine_with_dwell(100.0, 0.5, 0.7, 0.5)
    period = 1 / 0.7
    assert profile(0.5 + period / 4) == pytest.approx(100.0)
    assert profile(0.5 + 0.75 * period + 0.25) == pytest.approx(-100.0)
    assert profile(completion_of_steer(spec) + 1e-6) == 0.0
    t = np.arange(0.0, 3.0, 1e-4)
    assert np.max(np.abs(np.diff([profile(x) for x in t]))) < 100 * 2 * math.pi * 0.7 * 2e-4


def test_fmvss_amplitude_series() -> None:
    """S7.9: 1.5 A in steps of 0.5 A to the greater of 6.5 A and 270 deg (300 deg cap)."""
    series = fmvss_amplitudes(28.0)
    assert series[:3] == pytest.approx([42.0, 56.0, 70.0])
    assert series[-2:] == pytest.approx([266.0, 270.0]) and len(series) == 18
    assert fmvss_amplitudes(45.0)[-1] == pytest.approx(6.5 * 45.0)
    assert fmvss_amplitudes(50.0)[-1] == 300.0 and max(fmvss_amplitudes(50.0)) == 300.0
    exact = fmvss_amplitudes(30.0)  # 9.0 A is the final 270 deg: run once
    assert exact[-2:] == pytest.approx([255.0, 270.0]) and len(exact) == 16


def test_swd_metrics_on_a_synthetic_response() -> None:
    """Yaw rate with two negative local peaks after the reversal: the first one counts;
    values at COS + 1.0 s and COS + 1.75 s and the displacement at BOS + 1.07 s are
    read off known functions."""
    spec = SineWithDwellSpec(name="x", procedure="sine_with_dwell")
    cos_ = completion_of_steer(spec)
    t = np.round(np.arange(0.01, cos_ + 2.0 + 1e-9, 0.01), 10)
    bumps = [(1.2, 10.0, 0.2), (1.9, -20.0, 0.15), (2.6, -25.0, 0.15)]
    yaw_rate = sum(h * np.exp(-(((t - c) / w) ** 2)) for c, h, w in bumps)
    tail = t > 3.0
    yaw_rate[tail] = -0.1 * np.exp(-(t[tail] - 3.0))
    run = pd.DataFrame({"time_s": t, "yaw_rate_deg_s": yaw_rate, "y_m": 0.5 * t**2})
    metrics = swd_metrics(spec, run, 100.0)
    bos = metrics["bos_s"]
    for amplitude in (100.0, -100.0):
        profile = sine_with_dwell(amplitude, spec.steer_start_s, 0.7, 0.5)
        assert abs(profile(bos)) == pytest.approx(5.0, rel=1e-9)  # the 5 deg instant
        assert abs(profile(bos - 1e-3)) < 5.0 < abs(profile(bos + 1e-3))
    assert metrics["yaw_rate_peak_deg_s"] == pytest.approx(-20.0, rel=1e-3)
    assert metrics["yaw_rate_peak_time_s"] == pytest.approx(1.9)
    for key, offset in (("yaw_rate_ratio_1_0", 1.0), ("yaw_rate_ratio_1_75", 1.75)):
        expected = -0.1 * math.exp(-(cos_ + offset - 3.0)) / metrics["yaw_rate_peak_deg_s"]
        assert metrics[key] == pytest.approx(expected, rel=1e-3), key
    assert metrics["lateral_displacement_m"] == pytest.approx(0.5 * (bos + 1.07) ** 2, rel=1e-3)
    assert swd_metrics(spec, run, -100.0)["lateral_displacement_m"] == pytest.approx(
        -0.5 * (bos + 1.07) ** 2, rel=1e-3)


@pytest.fixture(scope="module")
def swd(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    folder = tmp_path_factory.mktemp("swd")
    path = _variant(folder, "sine_with_dwell", amplitude_factors=[2.0, 5.0, 6.5, 7.0],
                    directions=["left"], models=MODELS)
    return run_maneuver(str(path), folder / "out"), path


def test_sis_delta_03g_against_the_linear_ramp_response(swd: tuple[dict, Path]) -> None:
    """On a ramp of rate w a linear a_y/delta transfer function G lags by T = -G'(0)/G(0):
    delta_H(0.3 g) = steady angle + w T, with G'(0) = -C A^-2 B from the state space. The
    multi-body car on the simple law: its steady angle also has the rolling-resistance
    understeer (``_rolling_understeer``), within 3 % (28.3 deg, +2.6 %). The default PAC2002
    car needs 30.0 deg, +9.5 % over the linear ramp response: the aligning torque and
    K_y(F_z) the linear model lacks (as the step steer's gain); band 5-12 % more."""
    summary, path = swd
    spec: SineWithDwellSpec = load_maneuver(str(path)).spec
    u = spec.speed_m_s
    a, b = single_track_matrices(VEHICLE, u)
    c, d = a[0] + np.array([0.0, u]), b[0, 0]
    gain = d - c @ np.linalg.solve(a, b)[:, 0]
    slope = -c @ np.linalg.solve(a, np.linalg.solve(a, b))[:, 0]
    expected = linear_amplitude_deg(VEHICLE, u, 0.3 * GRAVITY) - spec.sis_rate_deg_s * slope / gain
    assert summary["models"]["single_track"]["delta_0_3g_deg"] == pytest.approx(expected,
                                                                                 rel=5e-3)
    steady = linear_amplitude_deg(VEHICLE, u, 0.3 * GRAVITY)
    with_rolling = expected + steady * _rolling_understeer() * u**2 / (
        VEHICLE.wheelbase + VEHICLE.understeer_gradient * u**2)
    simple = summary["models"]["multibody_magic_formula"]["delta_0_3g_deg"]
    assert simple == pytest.approx(with_rolling, rel=0.03)
    assert 1.05 * expected < summary["models"]["multibody"]["delta_0_3g_deg"] < 1.12 * expected


def test_single_track_sine_with_dwell_matches_the_exact_linear_response(
    swd: tuple[dict, Path],
) -> None:
    summary, path = swd
    spec: SineWithDwellSpec = load_maneuver(str(path)).spec
    for row in summary["models"]["single_track"]["left"]["runs"]:
        amplitude = row["amplitude_deg"]
        profile = sine_with_dwell(amplitude, spec.steer_start_s, spec.frequency_hz, spec.dwell_s)
        duration = completion_of_steer(spec) + spec.after_steer_s
        reference = swd_metrics(spec, _linear_run(profile, spec.speed_m_s, duration,
                                                  spec.sample_time_s), amplitude)
        assert row["yaw_rate_peak_deg_s"] == pytest.approx(reference["yaw_rate_peak_deg_s"],
                                                           rel=2e-3)
        assert row["lateral_displacement_m"] == pytest.approx(
            reference["lateral_displacement_m"], rel=5e-3)
        for key in ("yaw_rate_ratio_1_0", "yaw_rate_ratio_1_75"):
            assert row[key] == pytest.approx(reference[key], abs=1e-3), key
        assert row["pass"] and not row["spun_out"]


def test_multibody_sine_with_dwell_outcomes(swd: tuple[dict, Path]) -> None:
    """Both multi-body tires: linear range (2x) as the linear model, 5x beyond the 1.83 m
    displacement. On the simple Magic Formula, 6.5x fails FMVSS 126 (yaw-rate ratio 0.87
    at 1 s; it spun before the road load slowed the coasting car) and 7x spins (no ESC).
    On the default PAC2002 tire the car passes at 6.5x and 7x (yaw-rate ratio 0.02 at 1 s,
    measured; its amplitudes are 6 % larger, from delta_0.3g 30.0 deg)."""
    summary, _ = swd
    linear = {r["factor"]: r for r in summary["models"]["single_track"]["left"]["runs"]}
    for model in ("multibody", "multibody_magic_formula"):
        rows = {r["factor"]: r for r in summary["models"][model]["left"]["runs"]}
        assert rows[2.0]["pass"] and abs(rows[2.0]["yaw_rate_ratio_1_0"]) < 0.05
        assert rows[2.0]["lateral_displacement_m"] == pytest.approx(
            linear[2.0]["lateral_displacement_m"], rel=0.10)
        assert rows[5.0]["lateral_displacement_m"] >= 1.83
    rows = {r["factor"]: r for r in summary["models"]["multibody_magic_formula"]["left"]["runs"]}
    assert not rows[6.5]["pass"] and rows[6.5]["yaw_rate_ratio_1_0"] > 0.35
    assert rows[7.0]["spun_out"] and not rows[7.0]["pass"]
    assert summary["models"]["multibody_magic_formula"]["pass"] is False
    rows = {r["factor"]: r for r in summary["models"]["multibody"]["left"]["runs"]}
    for factor in (6.5, 7.0):
        assert rows[factor]["pass"] and not rows[factor]["spun_out"]


def test_sis_holds_the_speed_and_the_dwell_runs_coast(swd: tuple[dict, Path]) -> None:
    _, path = swd
    out = path.parent / "out"
    sis = pd.read_csv(out / "multibody_sis_left.csv")
    dwell = pd.read_csv(out / "multibody_left_00.csv")  # the smallest amplitude
    u = load_maneuver(str(path)).spec.speed_m_s
    assert (sis["vx_m_s"] - u).abs().max() < 0.05
    assert dwell["vx_m_s"].iloc[-1] < u - 0.2


# ---------------------------------------------------------------- ISO 4138
@pytest.fixture(scope="module")
def circular(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    folder = tmp_path_factory.mktemp("iso4138")
    path = _variant(folder, "iso4138_constant_radius",
                    speeds_m_s=[8.0, 10.0, 12.0, 14.0, 20.0, 24.0], models=MODELS)
    return run_maneuver(str(path), folder / "out")


def test_iso4138_gradients_against_the_analytic_single_track_values(circular: dict) -> None:
    """Acceptance: U against K = m/l (b/2C_f - a/2C_r) within 5 % on the multi-body
    plant (required; held here to 2 % on the simple Magic Formula, whose tires are the
    single-track model's) and 1 % on the single track; sideslip gradient -m a / (2 C_r l)
    likewise. The multi-body car also has rolling resistance (``_rolling_understeer``; the
    sideslip gradient grows by f_r m h / (l C_R)). Measured on the simple law: +1.1 % and
    +0.8 % from these. The default PAC2002 car: U 2.73 deg/g against 2.41 on the simple
    law; the difference, 0.33 deg/g, is the aligning-torque understeer of the .tir's
    pneumatic trail (closed form ``_aligning_understeer``, 0.14 deg/g) plus the aligning
    moments steering the front wheels back through the steering compliance and K_y(F_z):
    held between 1x and 3x the closed form (2.3x measured). Its sideslip gradient, set
    by the rear axle's C_R, stays within 2 % (-0.8 %)."""
    v = VEHICLE
    sideslip = -v.mass * v.a / (2 * v.cornering_stiffness_rear * v.wheelbase)
    f_r = VehicleFile().spec.resistance.rolling_resistance_coefficient
    rolling_slip = f_r * v.mass * v.cg_height / (v.wheelbase * 2 * v.cornering_stiffness_rear)
    simple_u = v.understeer_gradient + _rolling_understeer()
    expected = {
        "single_track": (v.understeer_gradient, sideslip, 0.01),
        "multibody_magic_formula": (simple_u, sideslip + rolling_slip, 0.02),
    }
    for model, (understeer, slip, tolerance) in expected.items():
        values = circular["models"][model]
        assert values["understeer_gradient_rad_m_s2"] == pytest.approx(understeer,
                                                                       rel=tolerance)
        assert values["sideslip_gradient_rad_m_s2"] == pytest.approx(slip, rel=tolerance)
        assert values["points_fitted"] == 4
    pac = circular["models"]["multibody"]
    extra = (pac["understeer_gradient_rad_m_s2"]
             - circular["models"]["multibody_magic_formula"]["understeer_gradient_rad_m_s2"])
    assert _aligning_understeer() < extra < 3 * _aligning_understeer()
    assert pac["sideslip_gradient_rad_m_s2"] == pytest.approx(sideslip + rolling_slip, rel=0.02)
    assert pac["points_fitted"] == 4


def test_iso4138_multibody_understeer_grows_beyond_the_linear_range(circular: dict) -> None:
    points = circular["models"]["multibody"]["points"]
    assert points[-1]["lateral_acceleration_m_s2"] > 5.0
    assert points[-1]["understeer_gradient_local_rad_m_s2"] > 1.2 * VEHICLE.understeer_gradient
    linear = circular["models"]["single_track"]["points"]
    assert linear[-1]["understeer_gradient_local_rad_m_s2"] == pytest.approx(
        VEHICLE.understeer_gradient, rel=0.01)


# ---------------------------------------------------------------- files and CLI
def test_manoeuvre_files_validate_with_one_line_errors(tmp_path: Path) -> None:
    for name in ("iso7401_step_steer", "sine_with_dwell", "iso4138_constant_radius"):
        load_maneuver(name)
    cases = {
        "procedure": _variant(tmp_path, "iso7401_step_steer", procedure="iso9999"),
        "steer_ramp_s": _variant(tmp_path, "iso7401_step_steer", steer_ramp_s="fast"),
    }
    for key, path in cases.items():
        with pytest.raises(ConfigError) as info:
            load_maneuver(str(path))
        assert info.value.key == key and "\n" not in str(info.value)
    slow = _variant(tmp_path, "iso7401_step_steer", steer_ramp_s=0.5)
    with pytest.raises(ConfigError, match=r"0\.15 s"):
        load_maneuver(str(slow))
    with pytest.raises(LkbenchError, match="no model on plant 'bicycle'"):
        run_maneuver("iso7401_step_steer", tmp_path / "out", ["bicycle"])
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("name", "changes", "key"), [
    ("sine_with_dwell", {"after_steer_s": 1.0}, "after_steer_s"),
    ("sine_with_dwell", {"amplitude_factors": [2.0, 1.5]}, ""),
    ("sine_with_dwell", {"amplitude_factors": []}, ""),
    ("iso7401_step_steer", {"sample_time_s": 0.05}, ""),
    ("iso7401_step_steer", {"models": [{"label": "b", "plant": "bicycle"}]}, "models.0.plant"),
    ("sine_with_dwell", {"dwell_plant_options": {"multibdy": {"coast_from_s": 0.5}}}, ""),
])  # fmt: skip
def test_inconsistent_manoeuvre_files_are_refused(
    tmp_path: Path, name: str, changes: dict[str, Any], key: str
) -> None:
    with pytest.raises(ConfigError) as info:
        load_maneuver(str(_variant(tmp_path, name, **changes)))
    assert info.value.key == key and "\n" not in str(info.value)
    assert "Value error" not in str(info.value)  # the validator's sentence, as written


def test_a_too_short_sis_fails_with_its_context(tmp_path: Path) -> None:
    path = _variant(tmp_path, "sine_with_dwell", sis_duration_s=1.0, directions=["left"])
    with pytest.raises(RunFailed, match=r"single_track: slowly increasing steer, left: a_y "
                                        r"reaches 0\.1\d+ g, .*lengthen sis_duration_s"):
        run_maneuver(str(path), tmp_path / "out", ["single_track"])
    assert not (tmp_path / "out").exists()


def test_a_delta_03g_below_the_bos_angle_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("lkbench.maneuvers.sine_with_dwell.delta_at_03g", lambda *_: 3.0)
    path = _variant(tmp_path, "sine_with_dwell", directions=["left"])
    with pytest.raises(RunFailed, match=r"single_track: delta_0\.3g = 3\.0 deg: the series "
                                        r"would start below the 5\.0 deg"):
        run_maneuver(str(path), tmp_path / "out", ["single_track"])


def test_gradients_need_two_measured_points_in_the_fit_range() -> None:
    points = pd.DataFrame({"lateral_acceleration_m_s2": [1.9, 2.04, 3.0],
                           "steering_wheel_angle_deg": [30.0, 31.0, 35.0],
                           "path_curvature_1_m": [0.01] * 3, "sideslip_deg": [0.4, 0.3, 0.1]})
    with pytest.raises(RunFailed, match="only 1 measured point"):
        gradients(points, VEHICLE.wheelbase, VEHICLE.steering_ratio, 2.0)
    assert gradients(points, VEHICLE.wheelbase, VEHICLE.steering_ratio, 2.1)[
        "points_fitted"] == 2


def test_a_bad_plant_option_is_named_by_its_key_in_the_file(tmp_path: Path) -> None:
    models = [{"label": "linear", "plant": "single_track", "options": {"max_step": 0.001}}]
    path = _variant(tmp_path, "iso7401_step_steer", models=models)
    with pytest.raises(ConfigError, match="unknown key") as info:
        run_maneuver(str(path), tmp_path / "out")
    assert info.value.key == "models.0.options.max_step"
    assert not (tmp_path / "out").exists()


def test_a_bad_dwell_option_is_named_before_anything_runs(tmp_path: Path) -> None:
    path = _variant(tmp_path, "sine_with_dwell", dwell_plant_options={
        "multibody": {"coast_from": 0.5}})
    with pytest.raises(ConfigError, match="unknown key") as info:
        run_maneuver(str(path), tmp_path / "out")
    assert info.value.key == "dwell_plant_options.multibody.coast_from"


def test_an_unknown_driver_is_named_before_anything_runs(tmp_path: Path) -> None:
    path = _variant(tmp_path, "iso4138_constant_radius", controller="nobody")
    with pytest.raises(ConfigError, match="unknown controller 'nobody'") as info:
        run_maneuver(str(path), tmp_path / "out")
    assert info.value.key == "controller"


def test_cli_maneuver_runs_one_plant(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["maneuver", "iso7401_step_steer", "--plant",
                                      "single_track", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "left.yaw_rate_gain_1_s" in result.output
    folder = tmp_path / "iso7401_step_steer"
    assert {p.name for p in folder.iterdir()} == {
        MARKER, "summary.json", "single_track_left.csv", "single_track_right.csv",
        "single_track.png"}
