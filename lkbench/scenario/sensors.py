"""Virtual look-down and look-ahead sensors with seeded uniform pose noise.

Signal definitions (also in ``Measurement`` and docs/control.md): every reading is the
*lane relative to the vehicle* in vehicle axes (ISO 8855, y left), so a positive value
asks for a left turn. The lane is the road centre line shifted by the active lane
offset (a lane change moves it at the step time).

The sensors see a noisy pose: uniform noise of +-position on X and on Y [m] and +-yaw
[rad], drawn from one ``numpy.random.Generator`` per run; the same seed gives the same
readings bit for bit.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from lkbench.interfaces import Measurement, Pose
from lkbench.scenario.road import Road, RoadTracker, wrap_angle


class LaneGeometry(NamedTuple):
    """True (noise-free) position of the CG relative to the lane, for logging and metrics.

    ``offset`` [m] is the CG's signed distance from the lane centre, left > 0;
    ``station`` [m] the arc length of its foot; ``curvature`` [1/m] the lane curvature
    there; ``heading_error`` [rad] vehicle yaw minus lane heading.
    """

    station: float
    offset: float
    curvature: float
    heading_error: float


class LaneReference:
    """The lane to follow: a road centre line plus a lane offset that may step in time."""

    def __init__(self, road: Road, step_time: float | None = None, step_offset: float = 0.0):
        self.road = road
        self.step_time = step_time
        self.step_offset = step_offset
        self._tracker = RoadTracker(road)

    def shift(self, time: float) -> float:
        """Lateral shift [m] of the target lane from the centre line at ``time`` [s]."""
        if self.step_time is not None and time >= self.step_time:
            return self.step_offset
        return 0.0

    def geometry(self, pose: Pose, time: float) -> LaneGeometry:
        """Where the CG at ``pose`` lies relative to the lane at ``time``."""
        proj = self._tracker.project(pose.x, pose.y)
        shift = self.shift(time)
        k = proj.point.curvature
        return LaneGeometry(
            station=proj.point.s,
            offset=proj.offset - shift,
            curvature=k / (1.0 - k * shift),
            heading_error=wrap_angle(pose.yaw - proj.point.heading),
        )


class Sensors:
    """Look-down and look-ahead measurements at preview distance L [m]."""

    def __init__(
        self,
        lane: LaneReference,
        preview_distance: float,
        position_noise: float = 0.0,
        yaw_noise: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.lane = lane
        self.preview_distance = preview_distance
        self.position_noise = position_noise
        self.yaw_noise = yaw_noise
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._preview = RoadTracker(lane.road)

    def noisy_pose(self, pose: Pose) -> Pose:
        """The pose as a GPS/INS would report it: true pose plus uniform noise (``pose``
        itself without noise)."""
        if self.position_noise <= 0.0 and self.yaw_noise <= 0.0:
            return pose
        x, y, yaw = pose.x, pose.y, pose.yaw
        if self.position_noise > 0.0:
            dx, dy = self.rng.uniform(-self.position_noise, self.position_noise, 2)
            x, y = x + float(dx), y + float(dy)
        if self.yaw_noise > 0.0:
            yaw += float(self.rng.uniform(-self.yaw_noise, self.yaw_noise))
        return Pose(x, y, yaw)

    def measure(
        self, pose: Pose, speed: float, time: float, steer_applied: float = 0.0,
        true_geometry: LaneGeometry | None = None,
    ) -> Measurement:
        """Readings at ``time`` [s] for a vehicle at (true) ``pose`` moving at ``speed`` [m/s].

        ``steer_applied`` [rad], the road-wheel angle applied over the last period, is
        passed through (the steering actuator reports it, not a sensor of the lane).
        ``true_geometry``, the lane geometry of ``pose`` at ``time`` if the caller has it,
        saves projecting the CG again when the sensors are noise-free.
        """
        seen = self.noisy_pose(pose)
        cos_yaw, sin_yaw = math.cos(seen.yaw), math.sin(seen.yaw)
        shift = self.lane.shift(time)

        at_cg = (true_geometry if true_geometry is not None and seen is pose
                 else self.lane.geometry(seen, time))
        lateral_cg = -at_cg.offset / math.cos(at_cg.heading_error)

        L = self.preview_distance
        px, py = seen.x + L * cos_yaw, seen.y + L * sin_yaw
        proj = self._preview.project(px, py)
        foot = proj.point
        yaw_error = wrap_angle(foot.heading - seen.yaw)
        preview_offset = (shift - proj.offset) / math.cos(yaw_error)
        # Lane point at the preview point: the foot shifted onto the target lane.
        tx = foot.x - shift * math.sin(foot.heading) - seen.x
        ty = foot.y + shift * math.cos(foot.heading) - seen.y
        target_heading = math.atan2(-sin_yaw * tx + cos_yaw * ty, cos_yaw * tx + sin_yaw * ty)
        k = foot.curvature
        return Measurement(
            time=time,
            lateral_offset_cg=lateral_cg,
            yaw_error_cg=-at_cg.heading_error,
            preview_offset=preview_offset,
            preview_yaw_error=yaw_error,
            target_heading=target_heading,
            preview_curvature=k / (1.0 - k * shift),
            preview_distance=L,
            speed=speed,
            steer_applied=steer_applied,
        )
