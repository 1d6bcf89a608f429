"""``lkbench render``: recorded motion, offscreen frames with the lane, GIF/MP4, bad inputs."""

from __future__ import annotations

import dataclasses
import itertools
import os
import shutil
import sys
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest
from PIL import Image, ImageSequence

from lkbench.cli import main
from lkbench.headless import prefer_egl
from lkbench.outputs import MARKER
from lkbench.replay.render import RenderOptions, _draw_lane, frame_rows, load_replay, render_frames
from lkbench.replay.trajectory import TRAJECTORY_FILE, Trajectory
from tests.test_bad_inputs import assert_clean_failure

DURATION_S = 1.5
"""Long enough to include the lane step at 1.0 s the runs are given (``LANE_STEP``)."""
LANE_STEP = ("--set", "lane_step.time_s=1.0", "--set", "lane_step.offset_m=3.5")
FPS = 10
FRAMES = 15  # t = 0.0, 0.1, ..., 1.4 (the last sample is at 1.49 s)
SMALL = ("--fps", str(FPS), "--width", "160", "--height", "96")


# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("render")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """A short multibody and a short single-track lane change (cubic controller)."""
    out = tmp_path_factory.mktemp("runs")
    for plant in ("multibody", "single_track"):
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(sys, "argv", ["lkbench", "run", "lane_change", "--plant", plant,
                                        "-c", "cubic", "--set", f"duration_s={DURATION_S}",
                                        *LANE_STEP, "--out", str(out / plant)])
            try:
                main()
            except SystemExit as exc:
                assert exc.code in (0, None), exc.code
    return out


def multibody_run(runs: Path) -> Path:
    return runs / "multibody" / "lane_change" / "multibody" / "cubic"


def is_lane_yellow(rgb: np.ndarray) -> np.ndarray:
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    return (r > 180) & (g > 130) & (b < 90)


def test_multibody_run_records_qpos_at_every_row(runs):
    folder = multibody_run(runs)
    trajectory = Trajectory.load(folder / TRAJECTORY_FILE)
    series = pd.read_csv(folder / "timeseries.csv")
    np.testing.assert_allclose(trajectory.time_s, series["time_s"])
    assert trajectory.qpos.shape[1] == load_replay(folder).model.nq
    # the chassis free joint moves forward with the car: 22 m/s
    travelled = trajectory.qpos[-1, 0] - trajectory.qpos[0, 0]
    assert travelled == pytest.approx(22.0 * series["time_s"].iloc[-1], rel=0.02)
    assert not (runs / "single_track" / "lane_change" / "single_track" / "cubic"
                / TRAJECTORY_FILE).exists()


def test_render_gif_frames_show_the_moving_car_and_the_lane_step(cli, runs, tmp_path):
    target = tmp_path / "video" / "lane_change.gif"
    result = cli("render", str(multibody_run(runs)), "--out", str(target), *SMALL)
    assert result.code == 0, result.err
    with Image.open(target) as gif:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)]
    assert len(frames) == FRAMES
    assert frames[0].shape == (96, 160, 3)
    for frame in frames:
        assert frame.std() > 10.0  # not blank
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 8  # not one colour
        assert is_lane_yellow(frame).sum() > 5  # the lane centre line is drawn
    for a, b in itertools.pairwise(frames):
        assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.2  # the car moves
    # the target lane steps 3.5 m to the left at 1.0 s: its centre line jumps left in view
    columns = [np.nonzero(is_lane_yellow(frames[i]))[1].mean() for i in (9, 11)]
    assert columns[1] < columns[0] - 20


def test_render_default_output_is_a_gif_in_the_run_dir(cli, runs, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(multibody_run(runs), folder)
    result = cli("render", str(folder), "--camera", "top", "--fps", "2", "--width", "64",
                 "--height", "48")
    assert result.code == 0, result.err
    with Image.open(folder / "render.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (64, 48)
    hidden = {p.name for p in folder.iterdir() if p.name.startswith(".")}
    assert hidden == {MARKER}  # the run folder's own marker; no temporary file is left


def test_render_mp4(cli, runs, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    target = tmp_path / "lane_change.mp4"
    result = cli("render", str(multibody_run(runs)), "--out", str(target), *SMALL)
    assert result.code == 0, result.err
    reader = imageio_ffmpeg.read_frames(str(target))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 96)
    frames = [np.frombuffer(f, np.uint8).reshape(96, 160, 3) for f in reader]
    assert len(frames) == FRAMES
    assert all(f.std() > 10.0 for f in frames)


def test_road_is_drawn_under_the_car_far_from_the_origin(runs):
    """The model's road plane is 400 m wide: the replay moves it with the car."""
    replay = load_replay(multibody_run(runs))
    model, qpos = replay.model, replay.trajectory.qpos.copy()
    for joint in np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE):
        qpos[:, model.jnt_qposadr[joint]] += 1000.0  # X [m]
    far = dataclasses.replace(replay, trajectory=Trajectory(replay.trajectory.time_s, qpos))
    frame = next(render_frames(far, RenderOptions(fps=1, width=64, height=48, camera="top")))
    assert (frame.max(axis=2) > 0).all()  # no background showing through


def test_frame_rows_pick_the_nearest_sample():
    time_s = np.arange(100) * 0.01  # 100 Hz, 0 .. 0.99 s
    assert frame_rows(time_s, 30.0).tolist() == [round(i / 0.3) for i in range(30)]
    assert frame_rows(time_s, 1.0).tolist() == [0]


def test_lane_stays_within_maxgeom(runs):
    replay = load_replay(multibody_run(runs))
    scene = mujoco.MjvScene(replay.model, maxgeom=12)
    _draw_lane(scene, replay.lane, np.zeros(3), 0.0, None, edges=True)
    assert scene.ngeom == 12


def test_prefer_egl_only_when_unset_and_libegl_loads(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    prefer_egl()
    assert os.environ["MUJOCO_GL"] == "osmesa"  # the user's choice wins
    monkeypatch.delenv("MUJOCO_GL")
    prefer_egl()
    assert os.environ.get("MUJOCO_GL") == ("egl" if sys.platform.startswith("linux") else None)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr("lkbench.headless.EGL_LIBRARY", "libno-such-egl.so.1")
    prefer_egl()  # MUJOCO_GL=egl without libEGL would make ``import mujoco`` fail
    assert "MUJOCO_GL" not in os.environ


# --- bad inputs: one line naming the file, exit 2, no video ------------------------------


def bad_run_dirs(runs: Path, tmp_path: Path) -> dict[str, tuple[Path, str]]:
    good = multibody_run(runs)
    empty = tmp_path / "empty"
    empty.mkdir()
    no_trajectory = tmp_path / "no_trajectory"
    shutil.copytree(good, no_trajectory)
    (no_trajectory / TRAJECTORY_FILE).unlink()
    corrupt = tmp_path / "corrupt"
    shutil.copytree(good, corrupt)
    (corrupt / TRAJECTORY_FILE).write_text("not a zip")
    single = runs / "single_track" / "lane_change" / "single_track" / "cubic"
    return {
        "not a run dir": (empty, f"{empty / 'config.toml'}: file not found"),
        "no trajectory": (no_trajectory, f"{no_trajectory / TRAJECTORY_FILE}: file not found"),
        "corrupt trajectory": (corrupt, f"{corrupt / TRAJECTORY_FILE}: not a trajectory file"),
        "single-track run": (single, f"{single / 'config.toml'}: plant is 'single_track'"),
    }


@pytest.mark.parametrize("case", ["not a run dir", "no trajectory", "corrupt trajectory",
                                  "single-track run"])
def test_bad_run_dir(cli, runs, tmp_path, case):
    folder, message = bad_run_dirs(runs, tmp_path)[case]
    out = tmp_path / "out.gif"
    assert_clean_failure(cli("render", str(folder), "--out", str(out)), message, out)


@pytest.mark.parametrize(("args", "message"), [
    (["--camera", "drone"], "--camera: unknown camera 'drone' (known: chase, top)"),
    (["--fps", "0"], "--fps: must be in (0, 1000]"),
    (["--width", "8"], "--width: must be between 16 and 4096 pixels"),
    (["--out", "OUT/video.avi"], "video.avi: unknown video format '.avi'"),
])
def test_bad_render_options(cli, runs, tmp_path, args, message):
    out = tmp_path / "out"
    args = [a.replace("OUT", str(out)) for a in args]
    assert_clean_failure(cli("render", str(multibody_run(runs)), *args), message, out)


def is_cone_red(rgb: np.ndarray) -> np.ndarray:
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    return (r > 200) & (g < 120) & (b < 80)


def test_gated_course_shows_its_cones_and_no_lane_edges(cli, tmp_path):
    result = cli("run", "iso3888_1_60", "--plant", "multibody", "-c", "pure_pursuit",
                 "--set", "duration_s=3.0", "--out", str(tmp_path))
    assert result.code == 0, result.err
    replay = load_replay(tmp_path / "iso3888_1_60" / "multibody" / "pure_pursuit")
    options = RenderOptions(fps=1.0, width=240, height=136, camera="chase")
    frames = list(render_frames(replay, options))
    assert len(frames) == 3
    cones = [int(is_cone_red(frame).sum()) for frame in frames]
    assert cones[0] > 5 and cones[2] > 2 * cones[0]  # the cones come closer
    for frame in frames:
        assert is_lane_yellow(frame).sum() > 5
        white = (frame.astype(int).min(axis=2) > 230).sum()
        assert white < 5  # the gated course has cone lines, not the +-1.75 m lane edges
