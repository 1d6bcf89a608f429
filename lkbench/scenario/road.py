"""Road centre-line geometry from chained segments (line, arc, clothoid, lane shift).

Global frame (ISO 8855, earth-fixed): X, Y on the road plane [m], headings [rad]
counter-clockwise from X. Curvature [1/m] is positive for a left turn. Lateral offsets
are signed positive to the *left* of the centre line, looking along increasing arc
length s. Beyond its ends the road continues as straight lines, so a preview point
past the last segment is still defined.

Projection (the foot of a point on the centre line) is global: the nearest point of the
whole road. A moving point is followed with :class:`RoadTracker` instead, which searches
only near the last foot: on a road that crosses itself, or runs close past itself, the
tracked foot stays on the branch the point is on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

TWO_PI = 2.0 * math.pi
TRACK_MARGIN_M = 5.0
"""Stations a tracked foot may move beyond ``TRACK_GAIN`` times the distance its point
moved [m]: more than sensor noise and rounding, far less than any loop of a road."""
TRACK_GAIN = 2.0
"""A foot moves by the distance its point moves times R / (R - d) (R radius of
curvature, d offset towards its centre): at most 2 while d <= R / 2."""
Window = tuple[float, float]
"""Stations [m] (first, last) a projection may return."""


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] mapped to (-pi, pi]."""
    wrapped = math.remainder(angle, TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped


class RoadPoint(NamedTuple):
    """Centre-line point: arc length s [m], position [m], heading [rad], curvature [1/m].

    Like :class:`Projection` a named tuple, not a dataclass: several are made per
    projection, a control period projects twice, and a tuple is made in a fifth of the
    time."""

    s: float
    x: float
    y: float
    heading: float
    curvature: float


class Projection(NamedTuple):
    """Foot of a point on the centre line and the point's signed offset from it [m], left > 0."""

    point: RoadPoint
    offset: float


class Segment(Protocol):
    """A piece of centre line parameterised by local arc length in [0, length]."""

    @property
    def length(self) -> float:
        """Arc length of the piece [m]."""
        ...

    @property
    def start(self) -> RoadPoint:
        """Where the piece starts."""
        ...

    def at(self, s_local: float) -> RoadPoint: ...

    def project(
        self, x: float, y: float, s_hint: float | None, window: Window | None = None
    ) -> Projection:
        """Nearest point to (x, y) of the piece, at stations inside ``window`` if given."""
        ...


def _clamp(s_local: float, length: float, start: float, window: Window | None) -> float:
    """``s_local`` within [0, length] and, if given, within ``window`` (global stations)."""
    s_local = min(max(s_local, 0.0), length)
    if window is not None:
        s_local = min(max(s_local, window[0] - start), window[1] - start)
    return s_local


def _offset_from(point: RoadPoint, x: float, y: float) -> float:
    """Signed distance of (x, y) along the left normal of ``point``."""
    return _normal_offset(point, x, y, math.cos(point.heading), math.sin(point.heading))


def _normal_offset(point: RoadPoint, x: float, y: float, cos: float, sin: float) -> float:
    """:func:`_offset_from` with the heading's cosine and sine given."""
    return -(x - point.x) * sin + (y - point.y) * cos


@dataclass(frozen=True)
class Line:
    """Straight segment of ``length`` [m] starting at ``start``."""

    length: float
    start: RoadPoint
    _cos: float = field(init=False, repr=False, compare=False)
    _sin: float = field(init=False, repr=False, compare=False)
    """The direction (cos, sin of the heading), used by every call: set once."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "_cos", math.cos(self.start.heading))
        object.__setattr__(self, "_sin", math.sin(self.start.heading))

    def at(self, s_local: float) -> RoadPoint:
        start = self.start
        return RoadPoint(start.s + s_local, start.x + s_local * self._cos,
                         start.y + s_local * self._sin, start.heading, 0.0)

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: Window | None = None
    ) -> Projection:
        start, cos, sin = self.start, self._cos, self._sin
        along = (x - start.x) * cos + (y - start.y) * sin
        foot = self.at(_clamp(along, self.length, start.s, window))
        return Projection(foot, _normal_offset(foot, x, y, cos, sin))


@dataclass(frozen=True)
class Arc:
    """Circular segment of ``length`` [m] and signed ``curvature`` [1/m] (left > 0)."""

    length: float
    start: RoadPoint
    curvature: float

    @property
    def centre(self) -> tuple[float, float]:
        h, k = self.start.heading, self.curvature
        return self.start.x - math.sin(h) / k, self.start.y + math.cos(h) / k

    def at(self, s_local: float) -> RoadPoint:
        k = self.curvature
        h = self.start.heading + k * s_local
        cx, cy = self.centre
        return RoadPoint(
            self.start.s + s_local, cx + math.sin(h) / k, cy - math.cos(h) / k, h, k
        )

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: Window | None = None
    ) -> Projection:
        k = self.curvature
        cx, cy = self.centre
        sign = math.copysign(1.0, k)
        # (sin h, -cos h) points from the centre to the curve for k > 0, away for k < 0.
        ux, uy = sign * (x - cx), sign * (y - cy)
        heading = math.atan2(ux, -uy)
        circumference = TWO_PI / abs(k)
        s_local = (sign * (heading - self.start.heading)) % TWO_PI / abs(k)
        if s_hint is not None:
            target = s_hint - self.start.s
            s_local += circumference * round((target - s_local) / circumference)
        elif s_local > self.length and s_local - self.length > circumference - s_local:
            s_local -= circumference
        foot = self.at(_clamp(s_local, self.length, self.start.s, window))
        return Projection(foot, _offset_from(foot, x, y))


class Clothoid:
    """Segment whose curvature varies linearly from ``curvature_start`` to ``curvature_end``.

    Headings are exact; positions are integrated on a fine grid (trapezoidal rule on
    0.05 m steps, error well below a micrometre for road curvatures) and interpolated.
    """

    GRID_STEP = 0.05

    def __init__(
        self, length: float, start: RoadPoint, curvature_start: float, curvature_end: float
    ) -> None:
        self.length = length
        self.start = start
        self.curvature_start = curvature_start
        self.curvature_end = curvature_end
        n = max(2, math.ceil(length / self.GRID_STEP) + 1)
        self._s = np.linspace(0.0, length, n)
        heading = self._heading(self._s)
        ds = np.diff(self._s)
        cos_h, sin_h = np.cos(heading), np.sin(heading)
        self._x = start.x + np.concatenate(([0.0], np.cumsum(0.5 * ds * (cos_h[1:] + cos_h[:-1]))))
        self._y = start.y + np.concatenate(([0.0], np.cumsum(0.5 * ds * (sin_h[1:] + sin_h[:-1]))))

    def _heading(self, s_local: np.ndarray | float) -> np.ndarray | float:
        rate = (self.curvature_end - self.curvature_start) / self.length
        return self.start.heading + self.curvature_start * s_local + 0.5 * rate * s_local**2

    def at(self, s_local: float) -> RoadPoint:
        rate = (self.curvature_end - self.curvature_start) / self.length
        return RoadPoint(
            self.start.s + s_local,
            float(np.interp(s_local, self._s, self._x)),
            float(np.interp(s_local, self._s, self._y)),
            float(self._heading(s_local)),
            self.curvature_start + rate * s_local,
        )

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: Window | None = None
    ) -> Projection:
        first, last = 0, len(self._s)
        if window is not None:  # grid points inside the window (and the ones around it)
            first = max(int(np.searchsorted(self._s, window[0] - self.start.s)) - 1, 0)
            last = min(int(np.searchsorted(self._s, window[1] - self.start.s)) + 1, last)
        i = first + int(np.argmin((self._x[first:last] - x) ** 2 + (self._y[first:last] - y) ** 2))
        best: Projection | None = None
        for j in (i - 1, i):
            if j < 0 or j + 1 >= len(self._s):
                continue
            dx, dy = self._x[j + 1] - self._x[j], self._y[j + 1] - self._y[j]
            frac = ((x - self._x[j]) * dx + (y - self._y[j]) * dy) / (dx * dx + dy * dy)
            s_local = self._s[j] + min(max(frac, 0.0), 1.0) * (self._s[j + 1] - self._s[j])
            foot = self.at(_clamp(float(s_local), self.length, self.start.s, window))
            candidate = Projection(foot, _offset_from(foot, x, y))
            if best is None or _distance(candidate, x, y) < _distance(best, x, y):
                best = candidate
        assert best is not None
        return best


class Shift:
    """Lane shift: the centre line moves ``offset`` [m] sideways (left > 0) over
    ``base_length`` [m] measured along the start heading, on a half-cosine.

    In the start frame (xi along the start heading, eta to its left):
    eta(xi) = offset/2 * (1 - cos(pi xi / base_length)), so the heading is the start
    heading at both ends. Curvature kappa = eta'' / (1 + eta'^2)^(3/2) peaks in magnitude
    at both ends (where eta' = 0) at offset pi^2 / (2 base_length^2) and reverses
    smoothly in the middle. ``length`` is the true arc length, an incomplete elliptic
    integral of the second kind; stations are mapped to xi by Newton's method.
    """

    GRID_POINTS = 65
    """Samples of xi that seed the foot-point search of ``project``."""

    def __init__(self, base_length: float, start: RoadPoint, offset: float) -> None:
        from scipy.special import ellipeinc  # 0.15 s to import: only for a road with a shift

        self._ellipeinc = ellipeinc
        self.base_length = base_length
        self.start = start
        self.offset = offset
        self._k = math.pi / base_length
        self._m = -((0.5 * offset * self._k) ** 2)
        self.length = self._arc_length(base_length)
        self._grid = np.linspace(0.0, base_length, self.GRID_POINTS)
        self._grid_eta = 0.5 * offset * (1.0 - np.cos(self._k * self._grid))

    @property
    def peak_curvature(self) -> float:
        """max |curvature| [1/m], reached at both ends."""
        return abs(self.offset) * math.pi**2 / (2.0 * self.base_length**2)

    def _arc_length(self, xi: float) -> float:
        return float(self._ellipeinc(self._k * xi, self._m)) / self._k

    def _derivatives(self, xi: float) -> tuple[float, float, float]:
        """eta, d eta / d xi, d2 eta / d xi2 at ``xi``."""
        half, k = 0.5 * self.offset, self._k
        c = math.cos(k * xi)
        return half * (1.0 - c), half * k * math.sin(k * xi), half * k * k * c

    def _xi_at(self, s_local: float) -> float:
        """Inverse of the arc length: Newton on s(xi) = s_local (s' = sqrt(1 + eta'^2))."""
        s_local = min(max(s_local, 0.0), self.length)
        xi = s_local * self.base_length / self.length
        for _ in range(50):
            slope = self._derivatives(xi)[1]
            step = (self._arc_length(xi) - s_local) / math.sqrt(1.0 + slope * slope)
            xi = min(max(xi - step, 0.0), self.base_length)
            if abs(step) < 1e-12 * self.base_length:
                break
        return xi

    def _point(self, xi: float, s_local: float) -> RoadPoint:
        eta, slope, second = self._derivatives(xi)
        h = self.start.heading
        c, s = math.cos(h), math.sin(h)
        return RoadPoint(
            self.start.s + s_local,
            self.start.x + c * xi - s * eta,
            self.start.y + s * xi + c * eta,
            h + math.atan(slope),
            second / (1.0 + slope * slope) ** 1.5,
        )

    def at(self, s_local: float) -> RoadPoint:
        return self._point(self._xi_at(s_local), s_local)

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: Window | None = None
    ) -> Projection:
        h = self.start.heading
        dx, dy = x - self.start.x, y - self.start.y
        xi_p = dx * math.cos(h) + dy * math.sin(h)
        eta_p = -dx * math.sin(h) + dy * math.cos(h)
        xi = self._foot(xi_p, eta_p)
        s_local = self._arc_length(xi)
        inside = _clamp(s_local, self.length, self.start.s, window)
        foot = self._point(xi, s_local) if inside == s_local else self.at(inside)
        return Projection(foot, _offset_from(foot, x, y))

    def _foot(self, xi_p: float, eta_p: float) -> float:
        """xi of the nearest curve point to (xi_p, eta_p), clamped to [0, base_length].

        The nearest grid sample brackets the minimum of the squared distance; Newton on
        its derivative g = (xi - xi_p) + (eta - eta_p) eta' refines it, falling back to
        bisection whenever a step would leave the bracket.
        """
        grid = self._grid
        i = int(np.argmin((grid - xi_p) ** 2 + (self._grid_eta - eta_p) ** 2))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]

        def g(xi: float) -> tuple[float, float]:
            eta, slope, second = self._derivatives(xi)
            return (xi - xi_p) + (eta - eta_p) * slope, 1.0 + slope * slope + (eta - eta_p) * second

        if g(lo)[0] >= 0.0:
            return float(lo)
        if g(hi)[0] <= 0.0:
            return float(hi)
        xi = float(grid[i])
        for _ in range(60):
            value, slope = g(xi)
            if value == 0.0:
                return xi
            if value > 0.0:
                hi = xi
            else:
                lo = xi
            candidate = xi - value / slope if slope > 0.0 else math.nan
            # a converged Newton step lands on the bracket's end it just set: accept it
            nxt = candidate if lo <= candidate <= hi else 0.5 * (lo + hi)
            if abs(nxt - xi) < 1e-12 * self.base_length:
                return nxt
            xi = nxt
        return xi


def _distance(projection: Projection, x: float, y: float) -> float:
    return math.hypot(x - projection.point.x, y - projection.point.y)


class Road:
    """A centre line made of chained segments, extended straight beyond both ends."""

    def __init__(self, segments: list[Segment]) -> None:
        if not segments:
            raise ValueError("a road needs at least one segment")
        self.segments = segments
        self.length = sum(seg.length for seg in segments)
        first, last = segments[0], segments[-1]
        end = last.at(last.length)
        head = first.start
        back = RoadPoint(-1e6, head.x - 1e6 * math.cos(head.heading),
                         head.y - 1e6 * math.sin(head.heading), head.heading, 0.0)
        self._before = Line(1e6, back)
        self._after = Line(1e6, RoadPoint(end.s, end.x, end.y, end.heading, 0.0))
        self._starts = np.array([seg.start.s for seg in segments])
        # every piece with its first and last station [m], the straight extensions included
        self._pieces: tuple[tuple[Segment, float, float], ...] = tuple(
            (seg, seg.start.s, seg.start.s + seg.length)
            for seg in (self._before, *segments, self._after))

    def at(self, s: float) -> RoadPoint:
        """Centre-line point at arc length ``s`` [m]."""
        if s < 0.0:
            return self._before.at(1e6 + s)
        if s > self.length:
            return self._after.at(s - self.length)
        i = int(np.searchsorted(self._starts, s, side="right")) - 1
        seg = self.segments[i]
        return seg.at(min(s - seg.start.s, seg.length))

    def project(
        self, x: float, y: float, s_hint: float | None = None, window: Window | None = None
    ) -> Projection:
        """Nearest centre-line point to (x, y) [m], among the stations in ``window`` if given.

        ``s_hint`` [m], the arc length found last time, picks the branch of an arc that
        winds more than once and breaks ties in favour of the nearer station.
        """
        best: Projection | None = None
        best_key = (math.inf, math.inf)
        for seg, first, last in self._pieces:
            if window is not None and not (first <= window[1] and window[0] <= last):
                continue
            candidate = seg.project(x, y, s_hint, window)
            distance = _distance(candidate, x, y)
            closeness = abs(candidate.point.s - s_hint) if s_hint is not None else 0.0
            key = (round(distance, 9), closeness)
            if key < best_key:
                best, best_key = candidate, key
        assert best is not None
        return best

    def point_ahead(self, s: float, distance: float) -> RoadPoint:
        """Centre-line point ``distance`` [m] further along the road from station ``s``."""
        return self.at(s + distance)


class RoadTracker:
    """The foot of a moving point on a road, followed continuously.

    The first projection is global; each later one searches the stations within
    ``TRACK_MARGIN_M + TRACK_GAIN * d`` of the last foot, d [m] the distance the point
    moved since. A crossing or a nearby branch of the road is thus never mistaken for
    the branch the point follows.
    """

    def __init__(self, road: Road) -> None:
        self.road = road
        self._hint: float | None = None
        self._last = (0.0, 0.0)

    def project(self, x: float, y: float) -> Projection:
        if self._hint is None:
            proj = self.road.project(x, y)
        else:
            reach = TRACK_MARGIN_M + TRACK_GAIN * math.hypot(x - self._last[0], y - self._last[1])
            proj = self.road.project(x, y, self._hint, (self._hint - reach, self._hint + reach))
        self._hint, self._last = proj.point.s, (x, y)
        return proj


SegmentBuilder = Callable[[RoadPoint], Segment]
"""Makes a segment that starts at the given point (e.g. ``functools.partial(Line, 30.0)``)."""


def chain(builders: list[SegmentBuilder], origin: RoadPoint) -> list[Segment]:
    """Consecutive segments, each starting where the previous one ends (position, heading)."""
    segments: list[Segment] = []
    start = origin
    for build in builders:
        seg = build(start)
        segments.append(seg)
        end = seg.at(seg.length)
        start = RoadPoint(end.s, end.x, end.y, end.heading, end.curvature)
    return segments


def lane_polyline(road: Road, stations: np.ndarray, shifts: np.ndarray) -> np.ndarray:
    """(N, 2) global X, Y [m] of the target lane centre at the given stations and shifts."""
    points = [road.at(float(s)) for s in stations]
    return np.array(
        [(p.x - d * np.sin(p.heading), p.y + d * np.cos(p.heading)) for p, d in zip(
            points, shifts, strict=True)]
    )
