"""Issue 14, outputs: names and paths stay inside --out, nothing of the user's is replaced
or followed through a link, writes are atomic, modes follow the umask, and an unusable
--out is one line before any work.

Every case runs the real command line (in-process, or in a subprocess where a process
limit is needed) on the single-track plant.
"""

from __future__ import annotations

import contextlib
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lkbench.outputs import MARKER, MAX_NAME_LENGTH, folder_name, output_path
from lkbench.replay.trajectory import Trajectory
from lkbench.scenario.config import load_scenario
from lkbench.vehicle.multibody import replay_model
from tests.test_bad_inputs import GOOD_SCENARIO, assert_clean_failure

RUN = ("-c", "cubic", "--plant", "single_track")
SHORT = ("--set", "duration_s=2.0")
"""Two seconds of the lane change (its step is at 1 s): every file of a run folder."""


def _files(root: Path) -> set[str]:
    """Every path under ``root`` (relative), to show that nothing else was written."""
    return {str(p.relative_to(root)) for p in root.rglob("*")}


# --- names that would leave --out --------------------------------------------------------

BAD_NAMES = [
    ("absolute path", "/tmp/lkbench-escape", "must be letters, digits"),
    ("parent folder", "..", "must be letters, digits"),
    ("parents and a folder", "../../x", "must be letters, digits"),
    ("a folder inside", "a/b", "must be letters, digits"),
    ("NUL", "a\\u0000b", "must be letters, digits"),
    ("300 characters", "n" * 300, f"must be at most {MAX_NAME_LENGTH} characters"),
    ("empty", "", "must be letters, digits"),
    ("hidden", ".hidden", "must be letters, digits"),
]


@pytest.mark.parametrize(("name", "message"), [c[1:] for c in BAD_NAMES],
                         ids=[c[0] for c in BAD_NAMES])
def test_a_scenario_name_that_is_not_a_folder_name_is_refused(cli, tmp_path, name, message):
    path = tmp_path / "named.toml"
    path.write_text(GOOD_SCENARIO.replace('name = "lane_change"', f'name = "{name}"'))
    out = tmp_path / "out"
    result = cli("run", str(path), *RUN, "--out", str(out))
    assert_clean_failure(result, f"{path}: name: {message}", out)
    assert _files(tmp_path) == {"named.toml"}


@pytest.mark.parametrize("name", ["../../x", "ABSOLUTE", ".."])
def test_a_name_set_on_the_command_line_is_checked_too(cli, tmp_path, name):
    name = str(tmp_path / "escape") if name == "ABSOLUTE" else name
    out = tmp_path / "deep" / "out"
    result = cli("run", "lane_change", *RUN, "--set", f'name="{name}"', "--out", str(out))
    assert_clean_failure(result, "(with --set): name: must be letters, digits", out)
    assert _files(tmp_path) == set()


@pytest.mark.parametrize("name", ["../../x", "ABSOLUTE"])
def test_a_sweep_name_that_is_not_a_folder_name_is_refused(cli, tmp_path, name):
    name = str(tmp_path / "escape") if name == "ABSOLUTE" else name
    path = tmp_path / "sweep.toml"
    path.write_text(f'name = "{name}"\nscenario = "lane_change"\nplant = "single_track"\n'
                    'controllers = ["cubic"]\n')
    out = tmp_path / "out"
    assert_clean_failure(cli("sweep", str(path), "--out", str(out)),
                         f"{path}: name: must be letters, digits", out)
    assert _files(tmp_path) == {"sweep.toml"}


def test_controller_and_plant_names_become_one_folder_each():
    assert folder_name("cubic") == "cubic"
    assert folder_name("tests.plugins.crashing:Diverge") == "tests.plugins.crashing_Diverge"
    for name in ("..", ".", "/", "a/../../b", "x" * 300, "", "\0"):
        folder = folder_name(name)
        assert "/" not in folder and folder not in ("", ".", "..")
        assert len(folder) <= MAX_NAME_LENGTH and not folder.startswith(".")
    assert folder_name("x" * 300) != folder_name("x" * 301)  # the hash keeps them apart
    with pytest.raises(Exception, match="cannot be a file or folder name"):
        output_path(Path("out"), "..")


# --- the user's folders are neither replaced nor reached through links ---------------------


def test_an_existing_folder_without_the_marker_is_kept(cli, tmp_path):
    out = tmp_path / "out"
    user = out / "lane_change" / "single_track" / "cubic"
    user.mkdir(parents=True)
    (user / "thesis.tex").write_text("years of work")
    result = cli("run", "lane_change", *RUN, *SHORT, "--out", str(out))
    assert result.code == 2, result.err
    assert result.err.strip() == (f"error: {user}: exists and was not written by lkbench (no "
                                  f"{MARKER} file in it); not replaced: move it away or "
                                  "choose another --out")
    assert _files(out) == {"lane_change", "lane_change/single_track",
                           "lane_change/single_track/cubic",
                           "lane_change/single_track/cubic/thesis.tex"}


def test_a_folder_lkbench_wrote_is_replaced_by_the_next_run(cli, tmp_path):
    out = tmp_path / "out"
    assert cli("run", "lane_change", *RUN, *SHORT, "--out", str(out)).code == 0
    folder = out / "lane_change" / "single_track" / "cubic"
    assert (folder / MARKER).is_file()
    (folder / "stale.txt").write_text("from the first run")
    assert cli("run", "lane_change", *RUN, *SHORT, "--out", str(out)).code == 0
    assert not (folder / "stale.txt").exists() and (folder / "metrics.json").is_file()
    assert not [p for p in folder.parent.iterdir() if p.name.startswith(".")]


def test_a_file_where_a_folder_goes_is_one_line_before_the_run(cli, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "lane_change").write_text("a note")
    result = cli("run", "lane_change", *RUN, *SHORT, "--out", str(out))
    assert result.code == 2
    assert result.err.strip() == (f"error: {out / 'lane_change'}: is a file where lkbench "
                                  "needs a folder; move it away or choose another --out")
    assert (out / "lane_change").read_text() == "a note"


def test_a_link_inside_out_is_not_followed(cli, tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "lane_change").symlink_to(elsewhere)
    result = cli("run", "lane_change", *RUN, *SHORT, "--out", str(out))
    assert result.code == 2
    assert result.err.strip() == (f"error: {out / 'lane_change'}: is a symbolic link; lkbench "
                                  "does not write through links inside its output folder "
                                  "(remove it)")
    assert list(elsewhere.iterdir()) == []


# --- unusable --out ------------------------------------------------------------------------


@pytest.mark.parametrize("command", [
    ("run", "lane_change", *RUN), ("sweep", "paper_mass"), ("jturn",),
    ("maneuver", "iso7401_step_steer"), ("design", "proposed_hinf"), ("leaderboard",),
    ("reproduce",),
])
def test_an_out_that_is_a_file_is_one_line(cli, tmp_path, command):
    out = tmp_path / "out.txt"
    out.write_text("not a folder")
    result = cli(*command, "--out", str(out))
    assert result.code == 2, result.err
    assert result.err.strip() == f"error: --out: {out}: is a file, not a folder"
    assert out.read_text() == "not a folder"


def test_an_out_below_a_file_is_one_line(cli, tmp_path):
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "out"
    result = cli("run", "lane_change", *RUN, "--out", str(out))
    assert result.code == 2
    assert result.err.strip() == f"error: --out: {out}: cannot create it, {out.parent} is a file"


@contextlib.contextmanager
def _read_only_folder(folder: Path):
    """``folder`` made read-only for this process: by its mode, or for root (whom modes do
    not stop) by a read-only tmpfs mounted on it; skips if neither is possible."""
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            yield folder
        finally:
            folder.chmod(0o755)
        return
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)],
                             capture_output=True)
    if mounted.returncode != 0:
        pytest.skip("running as root without the right to mount a read-only tmpfs")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def test_a_read_only_out_is_one_line_before_any_run(cli, tmp_path):
    with _read_only_folder(tmp_path / "ro") as folder:
        result = cli("run", "lane_change", *RUN, "--out", str(folder))
        assert result.code == 2
        assert result.err.strip() == f"error: --out: {folder}: folder is not writable"
        below = folder / "out"
        result = cli("sweep", "paper_mass", "--out", str(below))
        assert result.code == 2
        assert result.err.strip() == (f"error: --out: {below}: cannot create it, {folder} is "
                                      "not writable")


def test_a_full_disk_is_exit_1_in_one_line_and_leaves_no_temporary_file(tmp_path):
    """A file-size limit (``ulimit -f``) below the size of ``timeseries.csv``: the write
    fails with EFBIG. The imports and matplotlib's font cache come before the limit."""
    out = tmp_path / "out"
    script = (
        "import io, resource, sys\n"
        "import matplotlib.pyplot as plt\n"
        "from lkbench.cli import main\n"
        "plt.figure().savefig(io.BytesIO())\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, resource.getrlimit("
        "resource.RLIMIT_FSIZE)[1]))\n"
        f"sys.argv = ['lkbench', 'run', 'lane_change', {', '.join(map(repr, RUN))}, "
        f"'--out', {str(out)!r}]\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    folder = out / "lane_change" / "single_track" / "cubic"
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip() == f"error: {folder}: cannot write (File too large)"
    assert "Traceback" not in done.stderr
    assert _files(out) == {"lane_change", "lane_change/single_track"}  # no .tmp, no folder


# --- modes follow the umask ---------------------------------------------------------------


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_modes_follow_the_umask(cli, tmp_path, umask):
    out = tmp_path / "out"
    previous = os.umask(umask)
    try:
        assert cli("run", "lane_change", *RUN, *SHORT, "--out", str(out)).code == 0
    finally:
        os.umask(previous)
    folder = out / "lane_change" / "single_track" / "cubic"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o777 & ~umask
    for file in folder.iterdir():
        assert stat.S_IMODE(file.stat().st_mode) == 0o666 & ~umask, file.name


# --- lkbench render ------------------------------------------------------------------------


def _fake_run_dir(tmp_path: Path, time_s: np.ndarray) -> Path:
    """A multibody run folder whose ``trajectory.npz`` has the given times (and the
    model's number of generalized positions)."""
    folder = tmp_path / "run"
    folder.mkdir()
    config = folder / "config.toml"
    config.write_text(
        GOOD_SCENARIO.replace('name = "lane_change"', 'name = "lane_change"\nplant = "multibody"'))
    nq = replay_model(load_scenario(str(config)).plant_context("multibody")).nq
    Trajectory(time_s, np.zeros((len(time_s), nq))).save(folder / "trajectory.npz")
    return folder


def test_render_to_an_existing_folder_is_one_line(cli, tmp_path):
    run_dir = _fake_run_dir(tmp_path, np.array([0.0, 0.01]))
    target = tmp_path / "video.gif"
    target.mkdir()
    result = cli("render", str(run_dir), "--out", str(target))
    assert result.code == 2
    assert result.err.strip() == f"error: --out: {target}: is a folder; give a file name"


def test_render_of_a_reversed_time_span_is_one_line(cli, tmp_path):
    run_dir = _fake_run_dir(tmp_path, np.array([2.0, 1.0, 0.0]))
    result = cli("render", str(run_dir))
    assert result.code == 2
    assert result.err.strip() == (f"error: {run_dir / 'trajectory.npz'}: time_s must increase "
                                  "from row to row")
    assert not (run_dir / "render.gif").exists()


def test_render_of_a_huge_time_span_is_one_line(cli, tmp_path):
    run_dir = _fake_run_dir(tmp_path, np.array([0.0, 1e9]))
    result = cli("render", str(run_dir))
    assert result.code == 2, result.err
    assert result.err.strip() == ("error: --fps: 1e+09 s of motion at 30 fps is 3e+10 frames; "
                                  "at most 100,000 (lower --fps)")
