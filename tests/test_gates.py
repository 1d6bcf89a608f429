"""Cone-line clearance of a footprint rectangle against closed forms and brute force."""

import math

import numpy as np
import pandas as pd
import pytest

from lkbench.scenario.gates import Gate, clearance, gate_metrics
from lkbench.vehicle.footprint import Footprint

# deliberately asymmetric about the CG
BODY = Footprint(front=2.0, rear=-2.4, left=0.9, right=-0.8)


def _brute_force_clearance(gate, x, y, yaw, body, n=441):
    """Clearance from a dense grid of points covering the rectangle."""
    u, v = np.meshgrid(np.linspace(body.rear, body.front, n), np.linspace(body.right, body.left, n))
    px = x + math.cos(yaw) * u - math.sin(yaw) * v
    py = y + math.sin(yaw) * u + math.cos(yaw) * v
    inside = (px >= gate.x_start) & (px <= gate.x_end)
    if not inside.any():
        return math.nan
    return min(gate.y_left - py[inside].max(), py[inside].min() - gate.y_right)


def test_straight_pass_at_a_known_offset():
    gate = Gate("g", 10.0, 25.0, -1.5, 1.5)
    x = np.linspace(0.0, 40.0, 401)
    y, yaw = np.full_like(x, 0.3), np.zeros_like(x)
    margin = clearance(gate, x, y, yaw, BODY)
    # left: 1.5 - (0.3 + 0.9) = 0.3; right: (0.3 - 0.8) + 1.5 = 1.0
    reached = (x + BODY.front >= 10.0) & (x + BODY.rear <= 25.0)
    assert np.allclose(margin[reached], 0.3)
    assert np.isnan(margin[~reached]).all()


def test_a_yawed_body_pokes_out_by_its_front_left_corner():
    psi = math.radians(6.0)
    gate = Gate("g", 0.0, 40.0, -1.5, 1.2)
    margin = clearance(gate, np.array([20.0]), np.array([0.3]), np.array([psi]), BODY)
    corner_y = 0.3 + BODY.front * math.sin(psi) + BODY.left * math.cos(psi)
    assert corner_y - 1.2 == pytest.approx(0.2041, abs=1e-4)  # by hand: 0.3 + 0.2091 + 0.8951 - 1.2
    assert margin[0] == pytest.approx(1.2 - corner_y, abs=1e-12)


def test_only_the_part_within_the_gate_counts():
    psi = math.radians(8.0)
    gate = Gate("g", 10.0, 25.0, -1.5, 1.5)
    # CG 1.5 m before the gate: the front-left corner is inside; the body's left edge
    # crosses X = 10 lower than that corner.
    x, y = 8.5, 0.3
    margin = clearance(gate, np.array([x]), np.array([y]), np.array([psi]), BODY)[0]
    corner_y = y + BODY.front * math.sin(psi) + BODY.left * math.cos(psi)
    assert margin == pytest.approx(1.5 - corner_y, abs=1e-12)
    # a right turn: the front-right corner goes down, the rear-left corner (behind the
    # gate) is the highest point of the body but does not count
    margin = clearance(gate, np.array([x]), np.array([y]), np.array([-psi]), BODY)[0]
    rear_left_y = y - BODY.rear * math.sin(psi) + BODY.left * math.cos(psi)
    assert 1.5 - rear_left_y < margin


@pytest.mark.parametrize("seed", range(3))
def test_clearance_matches_a_dense_point_grid(seed):
    rng = np.random.default_rng(seed)
    gate = Gate("g", 10.0, 25.0, -1.1, 1.3)
    x = rng.uniform(4.0, 31.0, 30)
    y = rng.uniform(-0.8, 0.8, 30)
    yaw = rng.uniform(-0.4, 0.4, 30)
    margin = clearance(gate, x, y, yaw, BODY)
    for k in range(30):
        expected = _brute_force_clearance(gate, x[k], y[k], yaw[k], BODY)
        if math.isnan(expected):
            assert math.isnan(margin[k])
        else:
            assert margin[k] == pytest.approx(expected, abs=0.01)  # grid step 10 mm


def _frame(x, y, yaw, vx):
    return pd.DataFrame({"x_m": x, "y_m": y, "yaw_rad": yaw, "vx_m_s": vx,
                         "vy_m_s": np.zeros_like(x)})


def test_gate_metrics_of_a_straight_pass():
    gates = (Gate("a", 10.0, 20.0, -1.0, 1.2), Gate("b", 30.0, 40.0, -1.4, 1.0))
    x = np.linspace(0.0, 60.0, 601)
    vx = np.linspace(20.0, 21.0, 601)
    m = gate_metrics(_frame(x, np.full_like(x, 0.1), np.zeros_like(x), vx), gates, BODY)
    assert m["clearance_a_m"] == pytest.approx(1.2 - 1.0)
    assert m["clearance_b_m"] == pytest.approx(1.0 - 1.0)
    assert m["y_dev_max_a_m"] == pytest.approx(0.1 - 0.1)
    assert m["y_dev_max_b_m"] == pytest.approx(0.1 + 0.2)
    assert m["gates_passed"] == 2
    assert m["min_clearance_m"] == pytest.approx(0.0)
    assert m["entry_speed_km_h"] == pytest.approx(3.6 * vx[100])  # first sample at X = 10


def test_a_gate_hit_or_not_reached_is_not_passed():
    gates = (Gate("a", 10.0, 20.0, -1.0, 1.2), Gate("b", 30.0, 40.0, -1.4, 1.0))
    x = np.linspace(0.0, 38.0, 381)  # ends with the body inside gate b
    y = np.where(x < 25.0, 0.35, 0.0)  # 0.35 + 0.9 is 0.05 m over gate a's left line
    m = gate_metrics(_frame(x, y, np.zeros_like(x), np.full_like(x, 20.0)), gates, BODY)
    assert m["clearance_a_m"] == pytest.approx(-0.05)
    assert m["clearance_b_m"] == pytest.approx(0.1)
    assert m["gates_passed"] == 0
    assert m["min_clearance_m"] == pytest.approx(-0.05)
