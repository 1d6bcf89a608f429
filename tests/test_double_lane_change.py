"""ISO 3888-1 double lane change: cone layout, reference path, closed loop on both plants."""

import math

import numpy as np
import pytest

from lkbench.scenario.config import load_scenario
from lkbench.scenario.double_lane_change import layout
from lkbench.scenario.gates import clearance
from lkbench.sim.loop import RunSetup
from lkbench.sim.runner import run_one
from lkbench.vehicle.footprint import load_footprint

W = 1.78  # the sedan's overall width: wheel outer faces (tests/test_footprint.py)


def test_layout_numbers_for_the_sedan():
    course = layout(W, lane_offset=3.5, approach=50.0, exit=50.0)
    s1, s3, s5 = course.gates
    assert course.section_starts == pytest.approx((50, 65, 95, 120, 145, 160))
    assert (s1.x_start, s1.x_end, s3.x_start, s3.x_end, s5.x_start, s5.x_end) == (
        pytest.approx((50, 65, 95, 120, 145, 160)))
    assert (s1.width, s3.width, s5.width) == pytest.approx((2.208, 2.386, 2.564))
    assert s3.y_right - s1.y_right == pytest.approx(3.5)
    assert s5.y_right == pytest.approx(s1.y_right)
    assert s1.centre == pytest.approx(0.0)


def test_reference_path_is_the_gate_centre_and_shifts_within_sections_2_and_4():
    scenario = load_scenario("iso3888_1")
    road = scenario.build_road()
    course = scenario.course
    assert course is not None
    for gate in course.gates:
        for x in np.linspace(gate.x_start, gate.x_end, 7):
            proj = road.project(float(x), gate.centre)
            assert proj.offset == pytest.approx(0.0, abs=1e-9)
            assert proj.point.heading == pytest.approx(0.0, abs=1e-12)
    # the half-cosine over section 2 at its midpoint: half the shift, peak slope
    s1, s3, _ = course.gates
    mid = road.project(80.0, 0.5 * (s1.centre + s3.centre))
    assert mid.offset == pytest.approx(0.0, abs=1e-9)
    d = s3.centre - s1.centre
    assert math.tan(mid.point.heading) == pytest.approx(d * math.pi / (2 * 30.0), rel=1e-9)


def test_scenario_gates_come_from_the_vehicle_width():
    course = load_scenario("iso3888_1").course
    assert course is not None
    assert load_footprint().width == pytest.approx(W)
    assert course.gates[1].width == pytest.approx(1.2 * W + 0.25)


# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("double_lane_change")


@pytest.fixture(scope="module", params=["single_track", "multibody"])
def pass_at_80(request):
    scenario = load_scenario("iso3888_1")
    return scenario, run_one(scenario, RunSetup(request.param, "proposed_hinf", 0))


def test_a_controller_passes_every_gate_at_80_km_h_on_both_plants(pass_at_80):
    _, result = pass_at_80
    m = result.metrics
    assert m["entry_speed_km_h"] == pytest.approx(80.0, abs=3.0)  # the standard's 80 +- 3
    assert m["gates_passed"] == 3
    assert m["min_clearance_m"] > 0.0
    assert m["steering_wheel_max_deg"] == pytest.approx(16.0 * m["delta_max_deg"])


def test_closed_loop_clearance_matches_the_corners_of_the_logged_body(pass_at_80):
    """Where the body is wholly within a gate, the clearance is that of its corners."""
    scenario, result = pass_at_80
    frame, body = result.timeseries, load_footprint()
    x, y, yaw = (frame[c].to_numpy() for c in ("x_m", "y_m", "yaw_rad"))
    for gate in scenario.course.gates:
        whole = (x + body.rear - 0.5 >= gate.x_start) & (x + body.front + 0.5 <= gate.x_end)
        ys = [y[whole] + np.sin(yaw[whole]) * cx + np.cos(yaw[whole]) * cy
              for cx, cy in body.corners()]
        expected = np.minimum(gate.y_left - np.max(ys, axis=0), np.min(ys, axis=0) - gate.y_right)
        got = clearance(gate, x[whole], y[whole], yaw[whole], body)
        assert got == pytest.approx(expected, abs=1e-12)
        assert result.metrics[f"clearance_{gate.label}_m"] <= expected.min() + 1e-12
