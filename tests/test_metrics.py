"""Each metric on synthetic signals with known answers."""

import math

import numpy as np
import pandas as pd
import pytest

from lkbench.sim.metrics import MetricSettings, compute_metrics, settling_time


def _frame(t, offset, steer=None, yaw_rate=None, ay=None, curvature=None, station=None):
    n = len(t)
    zeros = np.zeros(n)
    return pd.DataFrame({
        "time_s": t, "lane_offset_m": offset,
        "steer_applied_rad": zeros if steer is None else steer,
        "yaw_rate_rad_s": zeros if yaw_rate is None else yaw_rate,
        "ay_m_s2": zeros if ay is None else ay,
        "lane_curvature_1_m": zeros if curvature is None else curvature,
        "lane_station_m": 22.0 * t if station is None else station,
    })


def test_settling_time_of_a_first_order_decay():
    t = np.arange(0, 10, 0.001)
    signal = -3.5 * np.exp(-t / 0.5)
    # |signal| <= 0.07 once t >= 0.5 ln(50)
    assert settling_time(t, signal, 0.0, 0.07) == pytest.approx(0.5 * math.log(50), abs=2e-3)


def test_settling_time_is_nan_if_never_inside_and_zero_if_always():
    t = np.linspace(0, 1, 11)
    assert math.isnan(settling_time(t, np.ones(11), 0.0, 0.1))
    assert settling_time(t, np.zeros(11), 0.0, 0.1) == 0.0


def test_lane_change_metrics_on_a_damped_oscillation():
    t = np.arange(0, 8, 0.01)
    after = t >= 1.0
    tau = t - 1.0
    # offset from the target lane: starts at -3.5, overshoots to the left (+)
    offset = np.where(after, -3.5 * np.exp(-tau) * np.cos(2 * tau), 0.0)
    steer = np.radians(5.0) * np.sin(t)
    frame = _frame(t, offset, steer=steer, yaw_rate=np.radians(-20.0) * np.sin(t),
                   ay=-6.0 * np.cos(t))
    m = compute_metrics(frame, MetricSettings(0.07, None, 1.0, 3.5))
    assert m["delta_max_deg"] == pytest.approx(5.0, rel=1e-4)
    assert m["yaw_rate_max_deg_s"] == pytest.approx(20.0, rel=1e-4)
    assert m["a_y_max_m_s2"] == pytest.approx(6.0)
    assert m["y_e_max_m"] == pytest.approx(np.max(offset), rel=1e-12)
    assert m["y_e_max_m"] > 0.5
    outside = np.nonzero(np.abs(offset) > 0.07)[0][-1]
    assert m["t_s_s"] == pytest.approx(t[outside + 1] - 1.0)
    assert "delta_std_deg" not in m


def test_lane_change_without_overshoot_has_zero_y_e_max():
    t = np.arange(0, 8, 0.01)
    offset = np.where(t >= 1.0, -3.5 * np.exp(-(t - 1.0)), 0.0)
    m = compute_metrics(_frame(t, offset), MetricSettings(0.07, None, 1.0, 3.5))
    assert m["y_e_max_m"] == 0.0


def test_circle_steady_metrics_sign_outward():
    t = np.arange(0, 30, 0.01)
    station = 22.0 * t
    curvature = np.where(station >= 50.0, 1 / 300.0, 0.0)
    rng = np.random.default_rng(1)
    steer = np.where(station >= 50.0, 0.016 + 0.001 * rng.standard_normal(t.size), 0.0)
    offset = np.where(station >= 50.0, -0.2, 0.0)  # 0.2 m to the right = outside a left turn
    frame = _frame(t, offset, steer=steer, curvature=curvature, station=station)
    m = compute_metrics(frame, MetricSettings(0.07, 270.0))
    window = station >= 270.0
    assert m["y_e_mean_m"] == pytest.approx(0.2)
    assert m["delta_std_deg"] == pytest.approx(math.degrees(np.std(steer[window])))
    # event is the curve entry; the offset jumps there and stays at the steady mean
    assert m["t_s_s"] == 0.0
    assert m["y_e_max_m"] == pytest.approx(0.2)


def test_right_turn_outside_is_to_the_left():
    t = np.arange(0, 20, 0.01)
    station = 22.0 * t
    frame = _frame(t, np.full(t.size, 0.3), curvature=np.full(t.size, -1 / 300.0),
                   station=station)
    assert compute_metrics(frame, MetricSettings(0.07, 100.0))["y_e_mean_m"] == pytest.approx(0.3)
