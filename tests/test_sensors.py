"""Sensor geometry against hand computations; noise bounds; seed determinism."""

import math
from functools import partial

import numpy as np
import pytest

from lkbench.interfaces import Pose
from lkbench.scenario.road import Arc, Line, Road, RoadPoint, chain
from lkbench.scenario.sensors import LaneReference, Sensors

ORIGIN = RoadPoint(0.0, 0.0, 0.0, 0.0, 0.0)
STRAIGHT = Road(chain([partial(Line, 500.0)], ORIGIN))


def test_straight_lane_readings_by_hand():
    # vehicle 0.5 m right of the lane centre, yawed 2 deg to the left, lane 3.5 m left
    lane = LaneReference(STRAIGHT, step_time=0.0, step_offset=3.5)
    yaw, L = math.radians(2.0), 20.0
    m = Sensors(lane, L).measure(Pose(10.0, -0.5, yaw), 22.0, 1.0)
    assert m.lateral_offset_cg == pytest.approx(4.0 / math.cos(yaw))
    assert m.preview_yaw_error == pytest.approx(-yaw)
    # preview point at Y = -0.5 + L sin(yaw); lane at Y = 3.5; measured along vehicle y
    assert m.preview_offset == pytest.approx((3.5 - (-0.5 + L * math.sin(yaw))) / math.cos(yaw))
    # lane point below the preview point at X = 10 + L cos(yaw), Y = 3.5
    tx, ty = L * math.cos(yaw), 4.0
    expected = math.atan2(-math.sin(yaw) * tx + math.cos(yaw) * ty,
                          math.cos(yaw) * tx + math.sin(yaw) * ty)
    assert m.target_heading == pytest.approx(expected)
    assert m.preview_curvature == 0.0


def test_on_a_circle_the_preview_sees_the_curve():
    radius, L = 300.0, 20.0
    road = Road(chain([partial(Arc, 1000.0, curvature=1 / radius)], ORIGIN))
    p = road.at(100.0)
    m = Sensors(LaneReference(road), L).measure(Pose(p.x, p.y, p.heading), 22.0, 0.0)
    # the preview point, L along the tangent, is sqrt(R^2 + L^2) from the centre: its foot
    # on the circle is atan(L/R) further round, and the lane lies inside (to the left)
    angle = math.atan(L / radius)
    gap = math.hypot(radius, L) - radius
    assert m.preview_yaw_error == pytest.approx(angle, rel=1e-9)
    assert m.preview_offset == pytest.approx(gap / math.cos(angle), rel=1e-9)
    assert m.lateral_offset_cg == pytest.approx(0.0, abs=1e-9)
    assert m.preview_curvature == pytest.approx(1 / radius)


def test_lane_step_switches_at_its_time():
    lane = LaneReference(STRAIGHT, step_time=1.0, step_offset=3.5)
    sensors = Sensors(lane, 20.0)
    assert sensors.measure(Pose(5, 0, 0), 22, 0.99).lateral_offset_cg == 0.0
    assert sensors.measure(Pose(5, 0, 0), 22, 1.0).lateral_offset_cg == pytest.approx(3.5)


def test_noise_is_uniform_within_bounds():
    sensors = Sensors(LaneReference(STRAIGHT), 20.0, position_noise=0.02,
                      yaw_noise=math.radians(2.0), rng=np.random.default_rng(7))
    poses = [sensors.noisy_pose(Pose(50.0, 0.0, 0.0)) for _ in range(20000)]
    dx = np.array([p.x - 50.0 for p in poses])
    dy = np.array([p.y for p in poses])
    dyaw = np.array([p.yaw for p in poses])
    for values, bound in ((dx, 0.02), (dy, 0.02), (dyaw, math.radians(2.0))):
        assert np.max(np.abs(values)) <= bound
        assert np.max(np.abs(values)) > 0.99 * bound  # fills the band
        assert np.std(values) == pytest.approx(bound / math.sqrt(3), rel=0.03)  # uniform


def _readings(seed):
    sensors = Sensors(LaneReference(STRAIGHT), 20.0, 0.01, math.radians(1.0),
                      np.random.default_rng(seed))
    return [sensors.measure(Pose(float(k), 0.1, 0.01), 22.0, k * 0.01) for k in range(200)]


def test_same_seed_same_readings_bit_for_bit():
    assert _readings(3) == _readings(3)
    assert _readings(3) != _readings(4)


def test_without_noise_readings_are_exact():
    sensors = Sensors(LaneReference(STRAIGHT), 20.0)
    assert sensors.noisy_pose(Pose(1.0, 2.0, 0.3)) == Pose(1.0, 2.0, 0.3)
