"""Offscreen replay of a multi-body run: frames of the car on the road with its target lane.

The run's model is rebuilt from its ``config.toml`` (vehicle file, perturbation,
``[plants.multibody]`` options) and every frame sets the recorded ``qpos`` of the
sample nearest to the frame time (``trajectory.npz``, at the control rate) and runs
``mj_fwdPosition``. Drawn on top, as flat boxes 1 cm thick on the road: the target lane
at that frame's time (so a lane step shows as a jump of the lane), its centre line
dashed yellow and its edges at +-``LANE_HALF_WIDTH_M`` white, from ``DRAW_BEHIND_M``
behind to ``DRAW_AHEAD_M`` ahead of the car. On a gated course (ISO 3888-1) the cones
stand on the cone lines instead of the lane edges, ``CONE_SPACING_M`` apart, red.
The road has no texture, so the model's world-fixed planes and lights follow the car;
the lane markings show its motion.

Cameras: ``chase`` looks along the chassis heading from behind and above; ``top``
looks straight down with global X to the right and Y up (like ``figure.png``).
Frames: ISO 8855 (x forward, y left, z up), SI units.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from lkbench.errors import LkbenchError
from lkbench.replay.trajectory import TRAJECTORY_FILE, Trajectory
from lkbench.scenario.config import Scenario, scenario_from_dict
from lkbench.scenario.gates import Gate
from lkbench.scenario.road import lane_polyline
from lkbench.scenario.sensors import LaneReference
from lkbench.validation import read_toml
from lkbench.vehicle.multibody import replay_model

CONFIG_FILE = "config.toml"
CAMERAS = ("chase", "top")
LANE_HALF_WIDTH_M = 1.75
"""Half the lane width [m]: the paper's lane change moves by one 3.5 m lane."""
LINE_WIDTH_M = 0.15
DASH_M = 3.0
"""Length of a centre-line dash and of the gap after it [m]."""
EDGE_SEGMENT_M = 3.0
DRAW_BEHIND_M, DRAW_AHEAD_M = 30.0, 100.0
LINE_HEIGHT_M = 0.005
"""Half-thickness of the line boxes, which lie on the road plane z = 0 [m]."""
CONE_SPACING_M = 2.5
CONE_HALF_SIZE_M = (0.15, 0.15, 0.35)
CONE_RGBA = (1.0, 0.1, 0.0, 1.0)
"""Traffic-cone red (the lane centre line is yellow)."""
CENTRE_RGBA = (1.0, 0.8, 0.0, 1.0)
EDGE_RGBA = (1.0, 1.0, 1.0, 1.0)
CHASE_DISTANCE_M, CHASE_ELEVATION_DEG, CHASE_LEAD_M = 12.0, -25.0, 2.0
"""Chase camera: distance from, and elevation of the view (deg, < 0 down) towards, a point
``CHASE_LEAD_M`` ahead of the chassis origin. Steep enough that the view ends on the road
plane (the model has no sky)."""
TOP_DISTANCE_M = 30.0
HEADLIGHT_AMBIENT, HEADLIGHT_DIFFUSE = 0.3, 0.6
"""The camera's headlight, brighter than MuJoCo's default: the model's lights are dim."""
FrameProgress = Callable[[int, int], None]
"""Called as progress(frames_done, frames_total)."""


@dataclass(frozen=True)
class RenderOptions:
    """Frame rate [1/s], image size [pixels] and camera (one of ``CAMERAS``)."""

    fps: float = 30.0
    width: int = 640
    height: int = 360
    camera: str = "chase"

    def check(self) -> None:
        """Raise a one-line error naming the bad option."""
        if not (math.isfinite(self.fps) and 0.0 < self.fps <= 1000.0):
            raise LkbenchError(f"--fps: must be in (0, 1000], got {self.fps}")
        for name, value in (("--width", self.width), ("--height", self.height)):
            if not 16 <= value <= 4096:
                raise LkbenchError(f"{name}: must be between 16 and 4096 pixels, got {value}")
        if self.camera not in CAMERAS:
            raise LkbenchError(f"--camera: unknown camera {self.camera!r} "
                               f"(known: {', '.join(CAMERAS)})")


@dataclass(frozen=True)
class Replay:
    """A run directory loaded for replay: its scenario, lane, model and recorded motion."""

    scenario: Scenario
    lane: LaneReference
    model: mujoco.MjModel
    trajectory: Trajectory


def load_replay(run_dir: Path) -> Replay:
    """Read ``config.toml`` and ``trajectory.npz`` of a run directory and rebuild its model."""
    config = run_dir / CONFIG_FILE
    if not config.is_file():
        raise LkbenchError(f"{config}: file not found (not a run directory of lkbench run)")
    scenario = scenario_from_dict(read_toml(config), str(config), run_dir)
    if scenario.spec.plant != "multibody":
        raise LkbenchError(f"{config}: plant is {scenario.spec.plant!r}; only a multibody run "
                           "has a motion to replay (lkbench run --plant multibody)")
    path = run_dir / TRAJECTORY_FILE
    trajectory = Trajectory.load(path)
    model = replay_model(scenario.plant_context("multibody"))
    if trajectory.qpos.shape[1] != model.nq:
        raise LkbenchError(f"{path}: qpos has {trajectory.qpos.shape[1]} columns but the "
                           f"model of {config} has nq = {model.nq}")
    return Replay(scenario, scenario.lane_reference(), model, trajectory)


MAX_FRAMES = 100_000
"""Most frames of one video (docs/limits.md): 55 min at 30 fps."""


def check_frame_count(replay: Replay, options: RenderOptions) -> None:
    """A one-line error, before any frame, for a video of more than ``MAX_FRAMES`` frames."""
    span = float(replay.trajectory.time_s[-1] - replay.trajectory.time_s[0])
    count = span * options.fps + 1
    if count > MAX_FRAMES:
        raise LkbenchError(f"--fps: {span:g} s of motion at {options.fps:g} fps is "
                           f"{count:.6g} frames; at most {MAX_FRAMES:,} (lower --fps)")


def frame_rows(time_s: np.ndarray, fps: float) -> np.ndarray:
    """Index of the sample nearest to each frame time t0, t0 + 1/fps, ... <= the last."""
    count = math.floor((time_s[-1] - time_s[0]) * fps + 1e-9) + 1
    frame_times = time_s[0] + np.arange(count) / fps
    return np.rint(np.interp(frame_times, time_s, np.arange(len(time_s)))).astype(int)


def render_frames(
    replay: Replay, options: RenderOptions, progress: FrameProgress | None = None
) -> Iterator[np.ndarray]:
    """The frames of the replay, each (height, width, 3) uint8 RGB."""
    model = copy.deepcopy(replay.model)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, options.width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, options.height)
    model.vis.quality.offsamples = 0  # no multisampling: 2.5x faster in software GL
    model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
    model.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE
    data = mujoco.MjData(model)
    chassis = model.jnt_qposadr[model.joint("chassis").id]  # free joint: position, quaternion
    planes = np.flatnonzero((model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE)
                            & (model.geom_bodyid == 0))
    lights = np.flatnonzero(model.light_bodyid == 0)
    plane_xy, light_xy = model.geom_pos[planes, :2].copy(), model.light_pos[lights, :2].copy()
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    trajectory = replay.trajectory
    rows = frame_rows(trajectory.time_s, options.fps)
    hint: float | None = None
    with _renderer(model, options) as renderer:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0  # shadows: 2x the time
        for done, row in enumerate(rows, start=1):
            data.qpos[:] = trajectory.qpos[row]
            position = data.qpos[chassis : chassis + 3].copy()
            w, x, y, z = data.qpos[chassis + 3 : chassis + 7]
            yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
            model.light_pos[lights, :2] = light_xy + position[:2]
            mujoco.mj_fwdPosition(model, data)  # positions of bodies, tendons, lights
            data.geom_xpos[planes, :2] = plane_xy + position[:2]  # world geoms are static
            _aim(camera, options.camera, position, yaw)
            renderer.update_scene(data, camera)
            course = replay.scenario.course
            hint = _draw_lane(renderer.scene, replay.lane, position, float(trajectory.time_s[row]),
                              hint, edges=course is None)
            if course is not None:
                _draw_cones(renderer.scene, course.gates, position)
            yield renderer.render()
            if progress is not None:
                progress(done, len(rows))


def frame_count(replay: Replay, options: RenderOptions) -> int:
    """How many frames ``render_frames`` yields."""
    return len(frame_rows(replay.trajectory.time_s, options.fps))


def _renderer(model: mujoco.MjModel, options: RenderOptions) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, options.height, options.width)
    except Exception as exc:  # the GL backend's own errors are many and multi-line
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        backend = os.environ.get("MUJOCO_GL", "unset")
        raise LkbenchError(f"cannot open an offscreen OpenGL context (MUJOCO_GL={backend}): "
                           f"{reason}; headless Linux needs libEGL (Debian: libegl1 "
                           "libegl-mesa0) and MUJOCO_GL=egl set before mujoco is first "
                           "imported (lkbench sets it when imported first)") from None


def _aim(camera: mujoco.MjvCamera, kind: str, position: np.ndarray, yaw: float) -> None:
    """Point the free camera at the car whose chassis origin is at ``position`` [m]."""
    if kind == "chase":
        lead = CHASE_LEAD_M * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        camera.lookat[:] = position + lead + (0.0, 0.0, 0.6)
        camera.distance = CHASE_DISTANCE_M
        camera.azimuth = math.degrees(yaw)
        camera.elevation = CHASE_ELEVATION_DEG
    else:
        camera.lookat[:] = position
        camera.distance = TOP_DISTANCE_M
        camera.azimuth = 90.0
        camera.elevation = -90.0


def _draw_lane(
    scene: mujoco.MjvScene, lane: LaneReference, position: np.ndarray, time: float,
    hint: float | None, edges: bool,
) -> float:
    """Add the target lane near the car to ``scene`` (its centre; its edges if ``edges``);
    return the car's station [m]."""
    station = lane.road.project(float(position[0]), float(position[1]), hint).point.s
    shift = lane.shift(time)
    first, last = station - DRAW_BEHIND_M, station + DRAW_AHEAD_M
    dashes = np.arange(math.floor(first / (2 * DASH_M)) * 2 * DASH_M, last, 2 * DASH_M)
    ends = np.sort(np.concatenate([dashes, dashes + DASH_M]))
    centre = lane_polyline(lane.road, ends, np.full(len(ends), shift))
    _add_segments(scene, centre[0::2], centre[1::2], CENTRE_RGBA)
    stations = np.arange(math.floor(first / EDGE_SEGMENT_M) * EDGE_SEGMENT_M,
                         last + EDGE_SEGMENT_M, EDGE_SEGMENT_M)
    for side in (-1.0, 1.0) if edges else ():
        offsets = np.full(len(stations), shift + side * LANE_HALF_WIDTH_M)
        edge = lane_polyline(lane.road, stations, offsets)
        _add_segments(scene, edge[:-1], edge[1:], EDGE_RGBA)
    return station


def _draw_cones(scene: mujoco.MjvScene, gates: Sequence[Gate], position: np.ndarray) -> None:
    """Cones along both cone lines of every gate near the car (global X, Y) [m]."""
    near = (position[0] - DRAW_BEHIND_M, position[0] + DRAW_AHEAD_M)
    for gate in gates:
        count = max(2, round((gate.x_end - gate.x_start) / CONE_SPACING_M) + 1)
        for x in np.linspace(gate.x_start, gate.x_end, count):
            for y in (gate.y_right, gate.y_left):
                if not near[0] <= x <= near[1] or scene.ngeom >= scene.maxgeom:
                    continue
                geom = scene.geoms[scene.ngeom]
                mujoco.mjv_initGeom(
                    geom, mujoco.mjtGeom.mjGEOM_BOX, np.array(CONE_HALF_SIZE_M),
                    np.array([x, y, CONE_HALF_SIZE_M[2]]), np.eye(3).ravel(),
                    np.array(CONE_RGBA, dtype=np.float32))
                geom.emission = 1.0
                scene.ngeom += 1


def _add_segments(
    scene: mujoco.MjvScene, starts: np.ndarray, ends: np.ndarray, rgba: tuple[float, ...]
) -> None:
    """Flat boxes on the road from each start to each end (X, Y) [m], while ``maxgeom``
    leaves room; unlit (emission 1) so their colour does not depend on the light."""
    for start, end in zip(starts, ends, strict=True):
        if scene.ngeom >= scene.maxgeom:
            return
        dx, dy = end - start
        c, s = math.cos(math.atan2(dy, dx)), math.sin(math.atan2(dy, dx))
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_BOX,
            np.array([0.5 * math.hypot(dx, dy), 0.5 * LINE_WIDTH_M, LINE_HEIGHT_M]),
            np.array([0.5 * (start[0] + end[0]), 0.5 * (start[1] + end[1]), LINE_HEIGHT_M]),
            np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]), np.array(rgba, dtype=np.float32),
        )  # fmt: skip
        geom.emission = 1.0
        scene.ngeom += 1
