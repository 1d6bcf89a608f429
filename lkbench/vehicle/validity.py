"""The multi-body plant checks its own state: a run outside the model's valid range ends.

Checked at the settled start (once per build) and after every control step; the first
check that fails raises ``RunFailed`` naming it, its value and its limit:

- settled start: the vertical tire loads sum to the weight m*g within ``LOAD_TOLERANCE``
  (the car stands still on its tires: the settle converged);
- loop closure: every kinematic loop (ball joints, tie rods) closed to ``MAX_LOOP_GAP_M``;
- wheel lift-off: every wheel carries load (F_z > 0: the point-contact tire has no
  meaning in the air, and two wheels up is the onset of a rollover);
- suspension travel: no stop crushed solid: every wheel within the bump and rebound
  travel of the vehicle file's ``[suspension]`` table plus ``stop_crush_m``, measured
  from the design position in the chassis frame (up = bump > 0). Within the travel the
  wheel is free, over the next ``stop_crush_m`` the stop's spring holds it (mjcf.py);
  a wheel beyond has crushed the stop, which the model cannot represent;
- spin: the sideslip angle |beta| = |atan2(v_y, v_x)| of the CG within the plant's
  ``max_sideslip_deg`` (beyond it the car is spinning, not being steered).

The values are sampled at the control instants (every ``1/rate_hz``), like the time series.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from lkbench.errors import RunFailed

LOAD_TOLERANCE = 0.005
"""Settled tire loads may differ from the weight by this fraction (0.5 %)."""
MAX_LOOP_GAP_M = 0.0005
"""Largest loop-closure error [m]: 0.5 mm; the sedan stays below 0.15 mm in every
reference run (docs/model.md), a soft or unstable integration opens the loops by mm."""


@dataclass(frozen=True)
class Limits:
    """The stops and limits a state is checked against (SI; angles in rad)."""

    bump_m: float
    """Travel up to the bump stop [m]."""
    rebound_m: float
    """Travel down to the rebound stop [m]."""
    crush_m: float
    """How far a stop compresses before it is solid [m]."""
    max_sideslip: float


def wheel_heights(data: mujoco.MjData, chassis: int, wheels: Sequence[int]) -> list[float]:
    """Heights [m] of the wheel centres above the chassis origin, along the chassis z axis."""
    r = data.xmat[chassis].tolist()
    ox, oy, oz = data.xpos[chassis].tolist()
    heights = []
    for wheel in wheels:
        x, y, z = data.xpos[wheel].tolist()
        heights.append(r[2] * (x - ox) + r[5] * (y - oy) + r[8] * (z - oz))
    return heights


def check_settled(
    loads: np.ndarray, weight: float, loop_gap: float, travel: Sequence[float],
    wheels: Sequence[str], limits: Limits,
) -> None:
    """The settled car at rest: loads [N] sum to ``weight`` [N], loops closed, wheels
    between their stops. Raises RunFailed."""
    total = float(np.sum(loads))
    if abs(total - weight) > LOAD_TOLERANCE * weight:
        raise RunFailed(f"multibody plant: the settled tire loads sum to {total:.0f} N, "
                        f"{100 * (total / weight - 1):+.2f} % off the weight {weight:.0f} N "
                        f"(limit {100 * LOAD_TOLERANCE:g} %): the car did not settle")
    check_state(loads, loop_gap, travel, 0.0, 1.0, wheels, limits, None)


def check_state(
    loads: Sequence[float] | np.ndarray, loop_gap: float, travel: Sequence[float], vy: float,
    vx: float, wheels: Sequence[str], limits: Limits, time: float | None,
) -> None:
    """One state: loads [N], largest loop gap [m], wheel travel [m] (up > 0) and the CG
    velocity (vx, vy) [m/s] in vehicle axes. Raises RunFailed naming what failed and
    when: at ``time`` [s], or at the settled start (None)."""
    # fast path while every limit holds: the conjunction of the checks below (keep the two
    # in step), which run only to name the limit broken
    if (loop_gap <= MAX_LOOP_GAP_M and min(loads) > 0.0
            and max(travel) <= limits.bump_m + limits.crush_m
            and -min(travel) <= limits.rebound_m + limits.crush_m
            and abs(math.atan2(vy, vx)) <= limits.max_sideslip):
        return
    when = "at the settled start" if time is None else f"at t={time:.3f} s"
    if loop_gap > MAX_LOOP_GAP_M:
        raise RunFailed(f"multibody plant: a kinematic loop is open by {1000 * loop_gap:.2f} mm "
                        f"{when} (limit {1000 * MAX_LOOP_GAP_M:g} mm)")
    for wheel, load, up in zip(wheels, loads, travel, strict=True):
        name = wheel.removeprefix("wheel_")
        if load <= 0.0:
            raise RunFailed(f"multibody plant: wheel {name} lifted off {when}")
        for kind, beyond, stop in (("up in bump", up, limits.bump_m),
                                   ("down in rebound", -up, limits.rebound_m)):
            if beyond > stop + limits.crush_m:
                raise RunFailed(f"multibody plant: wheel {name} is {1000 * beyond:.0f} mm "
                                f"{kind} {when}: its {kind.split()[-1]} stop (at "
                                f"{1000 * stop:.0f} mm) is crushed beyond its "
                                f"{1000 * limits.crush_m:.0f} mm")
    sideslip = math.atan2(vy, vx)
    if abs(sideslip) > limits.max_sideslip:
        raise RunFailed(f"multibody plant: the car spins: sideslip {math.degrees(sideslip):+.1f}° "
                        f"{when} (limit max_sideslip_deg = {math.degrees(limits.max_sideslip):g})")
