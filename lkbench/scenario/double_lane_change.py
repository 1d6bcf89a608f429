"""ISO 3888-1 double lane change: the cone layout and the reference path through it.

Course frame = earth-fixed (ISO 8855, X forward along the course, Y left) [m]. The car
starts at the origin, heading +X, on the centre line of section 1, which starts after
``approach`` metres. Sections 1..5 have the lengths of ``SECTION_LENGTHS``; sections 1,
3 and 5 are gated lanes whose widths depend on the vehicle's overall width w:
1.1 w + 0.25, 1.2 w + 0.25 and 1.3 w + 0.25 m. Definition taken for the lateral
placement (left lane change): section 3's right-hand cone line lies ``lane_offset``
(3.5 m) to the left of section 1's; section 5's right-hand cone line is in line with
section 1's. The reference path is the centre of the gates, joined by half-cosine lane
shifts over sections 2 and 4 (``lkbench.scenario.road.Shift``), then straight for ``exit``
metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from lkbench.scenario.gates import Gate
from lkbench.scenario.road import Line, SegmentBuilder, Shift

SECTION_LENGTHS = (15.0, 30.0, 25.0, 25.0, 15.0)
"""Lengths of sections 1..5 [m]."""
GATE_WIDTH_FACTORS = {1: 1.1, 3: 1.2, 5: 1.3}
"""Gated section -> lane width per vehicle width; every lane is 0.25 m wider still."""
GATE_WIDTH_ALLOWANCE = 0.25
"""[m] added to every gated lane width."""


@dataclass(frozen=True)
class DoubleLaneChange:
    """The laid-out course: gated lanes and the reference path's segments."""

    gates: tuple[Gate, Gate, Gate]
    segments: list[SegmentBuilder]
    section_starts: tuple[float, ...]
    """X [m] where sections 1..5 start, then where section 5 ends."""


def lane_width(section: int, vehicle_width: float) -> float:
    """Width [m] of the gated lane of ``section`` (1, 3 or 5); ``vehicle_width`` [m]."""
    return GATE_WIDTH_FACTORS[section] * vehicle_width + GATE_WIDTH_ALLOWANCE


def layout(
    vehicle_width: float, lane_offset: float = 3.5, approach: float = 50.0, exit: float = 50.0
) -> DoubleLaneChange:
    """The course for a vehicle ``vehicle_width`` [m] wide (see the module docstring)."""
    starts = [approach]
    for length in SECTION_LENGTHS:
        starts.append(starts[-1] + length)
    right_1 = -0.5 * lane_width(1, vehicle_width)
    rights = {1: right_1, 3: right_1 + lane_offset, 5: right_1}

    def gate(n: int) -> Gate:
        right = rights[n]
        return Gate(f"s{n}", starts[n - 1], starts[n], right, right + lane_width(n, vehicle_width))

    g1, g3, g5 = gate(1), gate(3), gate(5)
    segments: list[SegmentBuilder] = [
        partial(Line, approach + SECTION_LENGTHS[0]),
        partial(Shift, SECTION_LENGTHS[1], offset=g3.centre - g1.centre),
        partial(Line, SECTION_LENGTHS[2]),
        partial(Shift, SECTION_LENGTHS[3], offset=g5.centre - g3.centre),
        partial(Line, SECTION_LENGTHS[4] + exit),
    ]
    return DoubleLaneChange((g1, g3, g5), segments, tuple(starts))
