"""Gated lanes (cone lines) and how far a vehicle's footprint stays inside them.

Course frame = the earth-fixed frame (ISO 8855, X, Y on the road plane [m]). A gate is
a lane between two cone lines parallel to X, from ``x_start`` to ``x_end``. The cone
lines are taken as continuous: at every logged sample, the part of the footprint
rectangle (at the CG pose x, y, yaw) that lies within the gate's X range must lie
between them. The clearance of a sample is the smaller distance from that part to either
line [m]; negative means the body is over the line (a cone is hit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from lkbench.vehicle.footprint import Footprint


@dataclass(frozen=True)
class Gate:
    """A gated lane: X range [m] and the Y of its right and left cone lines [m]."""

    label: str
    x_start: float
    x_end: float
    y_right: float
    y_left: float

    @property
    def centre(self) -> float:
        """Y of the lane centre [m]."""
        return 0.5 * (self.y_right + self.y_left)

    @property
    def width(self) -> float:
        """Lane width between the cone lines [m]."""
        return self.y_left - self.y_right


def footprint_corners(
    x: np.ndarray, y: np.ndarray, yaw: np.ndarray, footprint: Footprint
) -> tuple[np.ndarray, np.ndarray]:
    """X, Y [m] of the footprint corners, each (N, 4), for N CG poses."""
    local = footprint.corners()
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return (x[:, None] + c * local[:, 0] - s * local[:, 1],
            y[:, None] + s * local[:, 0] + c * local[:, 1])


def lateral_extent_in_slab(
    cx: np.ndarray, cy: np.ndarray, x_start: float, x_end: float
) -> tuple[np.ndarray, np.ndarray]:
    """Min and max Y [m] of each convex polygon (corners cx, cy, (N, K)) within
    x_start <= X <= x_end; NaN where the polygon does not reach into that range.

    Y is linear along an edge, so its extremes over the clipped polygon are at the ends
    of the clipped edges.
    """
    px, py = cx, cy
    qx, qy = np.roll(cx, -1, axis=1), np.roll(cy, -1, axis=1)
    dx = qx - px
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (x_start - px) / dx, (x_end - px) / dx
    vertical = dx == 0.0
    inside = (px >= x_start) & (px <= x_end)
    lo = np.where(vertical, np.where(inside, 0.0, np.inf), np.maximum(0.0, np.minimum(ta, tb)))
    hi = np.where(vertical, np.where(inside, 1.0, -np.inf), np.minimum(1.0, np.maximum(ta, tb)))
    valid = lo <= hi
    ends = np.concatenate([np.where(valid, py + lo * (qy - py), np.nan),
                           np.where(valid, py + hi * (qy - py), np.nan)], axis=1)
    reached = np.asarray(valid.any(axis=1))
    with np.errstate(all="ignore"):
        low = np.where(reached, np.nanmin(np.where(reached[:, None], ends, 0.0), axis=1), np.nan)
        high = np.where(reached, np.nanmax(np.where(reached[:, None], ends, 0.0), axis=1), np.nan)
    return low, high


def clearance(
    gate: Gate, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, footprint: Footprint
) -> np.ndarray:
    """Per sample: distance [m] from the footprint to the nearer cone line of ``gate``
    (negative: over it); NaN where no part of the footprint is within the gate."""
    low, high = lateral_extent_in_slab(*footprint_corners(x, y, yaw, footprint),
                                       gate.x_start, gate.x_end)
    return np.minimum(gate.y_left - high, low - gate.y_right)


def gate_metrics(
    frame: pd.DataFrame, gates: tuple[Gate, ...], footprint: Footprint
) -> dict[str, float]:
    """Clearances, deviations, pass count and entry speed of a run through ``gates``.

    A gate is passed if its clearance never went negative and the whole footprint got
    past its end. Per gate ``label``: ``clearance_<label>_m`` (min clearance, NaN if the
    body never reached it) and ``y_dev_max_<label>_m`` (max |CG Y - lane centre| while
    the CG is within the gate). ``min_clearance_m`` is the least over the gates (NaN if
    one was never reached); ``entry_speed_km_h`` the CG speed as it enters the first.
    """
    x, y, yaw = (frame[c].to_numpy() for c in ("x_m", "y_m", "yaw_rad"))
    rear_x = np.min(footprint_corners(x, y, yaw, footprint)[0], axis=1)
    metrics: dict[str, float] = {}
    lowest: list[float] = []
    passed = 0
    for gate in gates:
        margin = clearance(gate, x, y, yaw, footprint)
        reached = ~np.isnan(margin)
        least = float(np.min(margin[reached])) if reached.any() else math.nan
        within = (x >= gate.x_start) & (x <= gate.x_end)
        deviation = float(np.max(np.abs(y[within] - gate.centre))) if within.any() else math.nan
        metrics[f"clearance_{gate.label}_m"] = least
        metrics[f"y_dev_max_{gate.label}_m"] = deviation
        passed += int(least >= 0.0 and bool(np.any(rear_x > gate.x_end)))
        lowest.append(least)
    metrics["gates_passed"] = float(passed)
    metrics["min_clearance_m"] = min(lowest) if not any(map(math.isnan, lowest)) else math.nan
    speed = np.hypot(frame["vx_m_s"].to_numpy(), frame["vy_m_s"].to_numpy())
    entered = np.nonzero(x >= gates[0].x_start)[0]
    metrics["entry_speed_km_h"] = 3.6 * float(speed[entered[0]]) if entered.size else math.nan
    return metrics
