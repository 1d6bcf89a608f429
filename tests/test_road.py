"""Road projection on lines, arcs, clothoids and lane shifts against independent answers."""

import math
from functools import partial

import numpy as np
import pytest
from scipy.integrate import quad

from lkbench.scenario.road import Arc, Clothoid, Line, Road, RoadPoint, Shift, chain, wrap_angle

ORIGIN = RoadPoint(0.0, 0.0, 0.0, 0.0, 0.0)


def test_line_projection_is_the_dot_product():
    heading = math.radians(30)
    road = Road(chain([partial(Line, 100.0)], RoadPoint(0, 1.0, 2.0, heading, 0)))
    # A point 40 m along and 3 m to the right of the line.
    x = 1.0 + 40 * math.cos(heading) + 3 * math.sin(heading)
    y = 2.0 + 40 * math.sin(heading) - 3 * math.cos(heading)
    proj = road.project(x, y)
    assert proj.point.s == pytest.approx(40.0, abs=1e-9)
    assert proj.offset == pytest.approx(-3.0, abs=1e-9)
    assert proj.point.heading == pytest.approx(heading)
    assert proj.point.curvature == 0.0


@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_arc_projection_matches_polar_coordinates(turn):
    radius = 300.0
    road = Road(chain([partial(Line, 50.0), partial(Arc, 900.0, curvature=turn / radius)],
                      ORIGIN))
    theta = 0.7  # swept angle [rad] into the arc
    centre = np.array([50.0, turn * radius])
    r = radius + 2.0  # 2 m outside the circle
    point = centre + r * np.array([math.sin(theta), -turn * math.cos(theta)])
    proj = road.project(*point)
    assert proj.point.s == pytest.approx(50.0 + radius * theta, abs=1e-9)
    # outside a left turn is to the right (negative), outside a right turn to the left
    assert proj.offset == pytest.approx(-turn * 2.0, abs=1e-9)
    assert proj.point.heading == pytest.approx(turn * theta, abs=1e-12)
    assert proj.point.curvature == pytest.approx(turn / radius)


def test_arc_winding_more_than_once_uses_the_hint():
    radius = 20.0
    road = Road(chain([partial(Arc, 3 * math.pi * radius, curvature=1 / radius)], ORIGIN))
    point = road.at(2.2 * math.pi * radius)  # second lap
    assert road.project(point.x, point.y, s_hint=2.1 * math.pi * radius).point.s == (
        pytest.approx(2.2 * math.pi * radius, abs=1e-6))
    assert road.project(point.x, point.y, s_hint=0.1).point.s == pytest.approx(
        0.2 * math.pi * radius, abs=1e-6)


def test_clothoid_positions_match_quadrature():
    k0, k1, length = 0.0, 1 / 150.0, 120.0
    road = Road(chain([partial(Clothoid, length, curvature_start=k0, curvature_end=k1)], ORIGIN))

    def heading(s):
        return k0 * s + 0.5 * (k1 - k0) / length * s * s

    for s in (10.0, 60.0, 120.0):
        x = quad(lambda q: math.cos(heading(q)), 0, s)[0]
        y = quad(lambda q: math.sin(heading(q)), 0, s)[0]
        p = road.at(s)
        assert (p.x, p.y) == pytest.approx((x, y), abs=1e-5)
        assert p.heading == pytest.approx(heading(s))
        assert p.curvature == pytest.approx(k0 + (k1 - k0) * s / length)
        # a point 1.5 m to the left of it projects back onto it
        proj = road.project(p.x - 1.5 * math.sin(p.heading), p.y + 1.5 * math.cos(p.heading))
        assert proj.point.s == pytest.approx(s, abs=1e-3)
        assert proj.offset == pytest.approx(1.5, abs=1e-4)


def test_road_continues_straight_beyond_its_ends():
    road = Road(chain([partial(Arc, 100.0, curvature=0.01)], ORIGIN))
    end = road.at(100.0)
    ahead = road.point_ahead(90.0, 30.0)
    assert ahead.s == pytest.approx(120.0)
    assert ahead.heading == pytest.approx(end.heading)
    assert ahead.x == pytest.approx(end.x + 20 * math.cos(end.heading))
    assert road.at(-5.0).x == pytest.approx(-5.0)


def test_segments_chain_continuously():
    road = Road(chain([partial(Line, 30.0),
                       partial(Clothoid, 40.0, curvature_start=0.0, curvature_end=0.02),
                       partial(Arc, 50.0, curvature=0.02)], ORIGIN))
    for seg_end in (30.0, 70.0):
        before, after = road.at(seg_end - 1e-7), road.at(seg_end + 1e-7)
        assert (before.x, before.y, before.heading) == pytest.approx(
            (after.x, after.y, after.heading), abs=1e-5)


def test_wrap_angle_range():
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(0.5 - 4 * math.pi) == pytest.approx(0.5)


# --- lane shift: y = d/2 (1 - cos(pi x / L)) in the start frame ----------------------

SHIFT_L, SHIFT_D = 30.0, 3.6
SHIFT_HEADING = math.radians(25.0)
SHIFT_START = RoadPoint(10.0, 5.0, -2.0, SHIFT_HEADING, 0.0)


def _eta(xi):
    return 0.5 * SHIFT_D * (1 - np.cos(np.pi * xi / SHIFT_L))


def _eta_slope(xi):
    return 0.5 * SHIFT_D * np.pi / SHIFT_L * np.sin(np.pi * xi / SHIFT_L)


def _to_start_frame(x, y):
    dx, dy = x - SHIFT_START.x, y - SHIFT_START.y
    c, s = math.cos(SHIFT_HEADING), math.sin(SHIFT_HEADING)
    return dx * c + dy * s, -dx * s + dy * c


def _quad_arc_length(xi):
    return quad(lambda q: math.sqrt(1 + _eta_slope(q) ** 2), 0, xi, epsabs=1e-13)[0]


def test_shift_length_is_the_arc_length_and_stations_are_arc_lengths():
    seg = Shift(SHIFT_L, SHIFT_START, SHIFT_D)
    assert seg.length == pytest.approx(_quad_arc_length(SHIFT_L), abs=1e-9)
    assert seg.length > SHIFT_L
    for s_local in np.linspace(0, seg.length, 13):
        p = seg.at(float(s_local))
        xi, eta = _to_start_frame(p.x, p.y)
        assert p.s == pytest.approx(SHIFT_START.s + s_local)
        assert eta == pytest.approx(_eta(xi), abs=1e-9)
        assert _quad_arc_length(xi) == pytest.approx(s_local, abs=1e-8)
    end = seg.at(seg.length)
    assert _to_start_frame(end.x, end.y) == pytest.approx((SHIFT_L, SHIFT_D), abs=1e-9)
    assert end.heading == pytest.approx(SHIFT_HEADING, abs=1e-12)


def test_shift_heading_and_curvature_match_finite_differences():
    seg = Shift(SHIFT_L, SHIFT_START, SHIFT_D)
    h = 1e-3
    for s_local in np.linspace(0.01, seg.length - 0.01, 17):
        back, p, ahead = (seg.at(float(s_local) + d) for d in (-h, 0.0, h))
        heading = math.atan2(ahead.y - back.y, ahead.x - back.x)
        assert p.heading == pytest.approx(heading, abs=1e-6)
        # curvature = d heading / ds, from headings of the chords on either side
        h_back = math.atan2(p.y - back.y, p.x - back.x)
        h_ahead = math.atan2(ahead.y - p.y, ahead.x - p.x)
        assert p.curvature == pytest.approx((h_ahead - h_back) / h, abs=1e-5)


def test_shift_peak_curvature_is_the_closed_form_at_the_ends():
    seg = Shift(SHIFT_L, SHIFT_START, -SHIFT_D)  # a shift to the right: curvature < 0 first
    peak = SHIFT_D * math.pi**2 / (2 * SHIFT_L**2)
    assert seg.peak_curvature == pytest.approx(peak)
    assert seg.at(0.0).curvature == pytest.approx(-peak)
    assert seg.at(seg.length).curvature == pytest.approx(peak)
    inner = [abs(seg.at(float(s)).curvature) for s in np.linspace(0, seg.length, 301)]
    assert max(inner) == pytest.approx(peak)


def test_shift_projection_matches_the_nearest_point_of_a_dense_polyline():
    road = Road(chain([partial(Line, 20.0), partial(Shift, SHIFT_L, offset=SHIFT_D),
                       partial(Line, 20.0)], SHIFT_START))
    # dense polyline of the whole road in its start frame (straights, shift, straights)
    xi = np.linspace(-20.0, SHIFT_L + 40.0, 300_001)
    spacing = xi[1] - xi[0]  # a vertex is at most spacing/2 from the true foot
    shift_xi = np.clip(xi - 20.0, 0.0, SHIFT_L)
    eta = _eta(shift_xi)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-10, SHIFT_L + 40, 120), rng.uniform(-6, 9, 120)])
    # points right at the joints and at the ends of the shift's curved part
    points = np.vstack([points, [[20.0, 0.3], [20.0, -4.0], [50.0, 3.0], [50.0, 7.0],
                                 [35.0, 1.8], [19.9, 2.5], [50.1, 1.0]]])
    c, s = math.cos(SHIFT_HEADING), math.sin(SHIFT_HEADING)
    for a, b in points:
        x, y = SHIFT_START.x + a * c - b * s, SHIFT_START.y + a * s + b * c
        d2 = (xi - a) ** 2 + (eta - b) ** 2
        nearest = int(np.argmin(d2))
        proj = road.project(x, y)
        assert abs(proj.offset) == pytest.approx(math.sqrt(d2[nearest]), abs=spacing)
        foot_xi, foot_eta = _to_start_frame(proj.point.x, proj.point.y)
        assert (foot_xi, foot_eta) == pytest.approx((xi[nearest], eta[nearest]), abs=2e-3)
        if abs(proj.offset) > spacing:
            assert math.copysign(1.0, proj.offset) == math.copysign(1.0, b - eta[nearest])


def test_shifts_chain_continuously_with_lines_and_arcs():
    road = Road(chain([partial(Line, 15.0), partial(Shift, 30.0, offset=3.5),
                       partial(Arc, 20.0, curvature=0.01), partial(Shift, 25.0, offset=-3.4),
                       partial(Line, 15.0)], ORIGIN))
    joints = np.cumsum([seg.length for seg in road.segments])[:-1]
    for joint in joints:
        before, after = road.at(joint - 1e-7), road.at(joint + 1e-7)
        assert (before.x, before.y, before.heading) == pytest.approx(
            (after.x, after.y, after.heading), abs=1e-6)
