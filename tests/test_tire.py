"""The tire element against hand-computed forces: the law alone and the MuJoCo callback;
and the compiled module it lives in: taken from the installed package, refused with one
line when missing, damaged or mismatched."""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import lkbench
from lkbench.vehicle import resistance, tire

TIRE = tire.TireParams(
    cornering_stiffness=60000.0,
    longitudinal_stiffness=100000.0,
    friction=0.9,
    unloaded_radius=0.33,
    radial_stiffness=200000.0,
    radial_damping=400.0,
)
FZ = 4000.0


def test_linear_law_slope_is_cornering_stiffness() -> None:
    for tan_alpha in (1e-4, 0.02, 0.3):
        fx, fy = tire.tire_law(tire.TireLaw.LINEAR, FZ, 0.0, tan_alpha, TIRE)
        assert fx == 0.0
        assert fy == pytest.approx(-60000.0 * tan_alpha, rel=1e-12)


def test_fiala_slope_at_zero_and_hand_values() -> None:
    h = 1e-6
    _, fy = tire.tire_law(tire.TireLaw.FIALA, FZ, 0.0, h, TIRE)
    assert fy / h == pytest.approx(-60000.0, rel=1e-4)
    # s = C |tan a| / (3 mu Fz) = 0.5  ->  |Fy| = mu Fz (1 - 0.5^3)
    tan_alpha = 0.5 * 3 * 0.9 * FZ / 60000.0
    _, fy = tire.tire_law(tire.TireLaw.FIALA, FZ, 0.0, tan_alpha, TIRE)
    assert fy == pytest.approx(-0.9 * FZ * 0.875, rel=1e-12)


@pytest.mark.parametrize("tan_alpha", [0.2, 0.5, 2.0])
def test_fiala_saturates_at_mu_fz(tan_alpha: float) -> None:
    _, fy = tire.tire_law(tire.TireLaw.FIALA, FZ, 0.0, tan_alpha, TIRE)
    assert fy == pytest.approx(-0.9 * FZ, rel=1e-12)


def test_combined_slip_shares_the_friction_circle() -> None:
    kappa, tan_alpha = 0.2, 0.2  # far beyond sliding
    fx, fy = tire.tire_law(tire.TireLaw.FIALA, FZ, kappa, tan_alpha, TIRE)
    assert math.hypot(fx, fy) == pytest.approx(0.9 * FZ, rel=1e-12)
    assert fy / fx == pytest.approx(-60000.0 / 100000.0, rel=1e-12)


def test_no_load_no_force() -> None:
    assert tire.tire_law(tire.TireLaw.FIALA, 0.0, 0.1, 0.1, TIRE) == (0.0, 0.0)


def _one_wheel() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    body = spec.worldbody.add_body(name="wheel", mass=20.0, inertia=[0.6, 1.0, 0.6])
    body.add_freejoint()
    tire.add_tires(spec, 1)
    model = spec.compile()
    tire.configure(model, ["wheel"], [TIRE], tire.TireLaw.LINEAR, min_speed=1.0)
    tire.install()
    return model, mujoco.MjData(model)


def test_callback_vertical_load_and_slip_forces_by_hand() -> None:
    model, data = _one_wheel()
    height, speed, v_lat, v_up = 0.31, 20.0, 0.4, -0.05
    spin = speed / height * (1.0 - 0.01)  # slip ratio -1 %
    data.qpos[:3] = [0.0, 0.0, height]
    data.qvel[:6] = [speed, v_lat, v_up, 0.0, spin, 0.0]  # angular velocity in body axes
    mujoco.mj_forward(model, data)
    out = tire.TireOutputs(model, data)

    fz = 200000.0 * (0.33 - height) - 400.0 * v_up
    kappa = -(speed - spin * height) / speed
    assert out.fz[0] == pytest.approx(fz, rel=1e-9)
    assert out.kappa[0] == pytest.approx(kappa, rel=1e-9)
    assert out.tan_alpha[0] == pytest.approx(v_lat / speed, rel=1e-9)
    assert out.fy[0] == pytest.approx(-60000.0 * v_lat / speed, rel=1e-9)
    assert out.fx[0] == pytest.approx(100000.0 * kappa, rel=1e-9)
    # the force acts at the contact point (0, 0, 0): on the free joint it is the force
    # itself and the moment about the body centre, r x F with r = (0, 0, -height)
    force = np.array([out.fx[0], out.fy[0], out.fz[0]])
    moment = np.cross([0.0, 0.0, -height], force)
    np.testing.assert_allclose(data.qfrc_passive[:3], force, rtol=1e-9)
    np.testing.assert_allclose(data.qfrc_passive[3:], moment, rtol=1e-9, atol=1e-9)


def test_callback_wheel_in_the_air_has_no_force() -> None:
    model, data = _one_wheel()
    data.qpos[:3] = [0.0, 0.0, 0.5]
    data.qvel[:6] = [10.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_passive, 0.0)


def test_callback_ignores_models_without_tires() -> None:
    tire.install()
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.qfrc_passive, 0.0)


def test_magic_formula_slope_peak_and_sliding_by_hand() -> None:
    h = 1e-6
    _, fy = tire.tire_law(tire.TireLaw.MAGIC, FZ, 0.0, h, TIRE)
    assert fy / h == pytest.approx(-60000.0, rel=1e-4)
    # E = 0: the peak mu Fz is reached where C atan(B x) = pi/2, B = C_alpha / (C mu Fz)
    shape, peak = 1.3, 0.9 * FZ
    b = 60000.0 / (shape * peak)
    x_peak = math.tan(math.pi / (2 * shape)) / b
    _, fy = tire.tire_law(tire.TireLaw.MAGIC, FZ, 0.0, x_peak, TIRE)
    assert fy == pytest.approx(-peak, rel=1e-9)
    # far beyond the peak: mu Fz sin(C pi/2)
    _, fy = tire.tire_law(tire.TireLaw.MAGIC, FZ, 0.0, 1e6, TIRE)
    assert fy == pytest.approx(-peak * math.sin(shape * math.pi / 2), rel=1e-6)
    # third order near zero: F/F0 = 1 - u^2 (1/(3 C^2) + 1/6), u = F0 / (mu Fz)
    tan_alpha = 0.01
    u = 60000.0 * tan_alpha / peak
    _, fy = tire.tire_law(tire.TireLaw.MAGIC, FZ, 0.0, tan_alpha, TIRE)
    expected = 60000.0 * tan_alpha * (1 - u**2 * (1 / (3 * shape**2) + 1 / 6))
    assert -fy == pytest.approx(expected, rel=2e-3)


def test_callback_relaxation_length_lags_the_lateral_slip() -> None:
    model, data = _one_wheel()
    sigma = 0.5
    relaxed = dataclasses.replace(TIRE, relaxation_length=sigma)
    tire.configure(model, ["wheel"], [relaxed], tire.TireLaw.LINEAR, min_speed=1.0)
    speed, v_lat = 20.0, 0.4
    data.qpos[:3] = [0.0, 0.0, 0.31]
    data.qvel[:6] = [speed, v_lat, 0.0, 0.0, speed / 0.31, 0.0]
    mujoco.mj_forward(model, data)  # one evaluation from a relaxed state of 0
    out = tire.TireOutputs(model, data)
    gain = model.opt.timestep * speed / sigma  # backward Euler over one step
    assert out.fy[0] == pytest.approx(-60000.0 * gain / (1 + gain) * v_lat / speed, rel=1e-9)


def test_module_is_the_one_built_into_the_installed_package() -> None:
    tire.install()
    module = importlib.import_module(tire.EXTENSION)
    built = Path(module.__file__).resolve()
    assert built.parent == Path(lkbench.__file__).resolve().parent / "vehicle"
    maps = Path("/proc/self/maps")
    if not maps.exists():
        pytest.skip("needs /proc/self/maps to see which files are loaded")
    fields = [line.split(maxsplit=5) for line in maps.read_text().splitlines()]
    mapped = {Path(f[5]) for f in fields if len(f) == 6}
    assert {path for path in mapped if path.name.startswith(("tire", "_tire"))} == {built}


def _python(script: str, *args: str, cwd: Path, env: dict[str, str] | None = None):
    return subprocess.run([sys.executable, "-c", script, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def test_runs_without_a_compiler_and_writes_nothing_to_user_folders(tmp_path: Path) -> None:
    home = tmp_path / "home"
    home.mkdir()
    env = {"PATH": str(tmp_path / "empty-bin"), "HOME": str(home),
           "XDG_CACHE_HOME": str(home / ".cache"), "CC": str(tmp_path / "no-cc")}
    script = (
        "from lkbench.vehicle import tire\n"
        "law = tire.TireParams(80000.0, 100000.0, 1.0, 0.3, 2e5, 1e3)\n"
        "print(tire.tire_law(tire.TireLaw.LINEAR, 4000.0, 0.0, 0.01, law))\n"
        "tire.install()\n"
    )
    result = _python(script, cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr
    fx, fy = eval(result.stdout)
    assert fx == 0.0
    assert fy == pytest.approx(-800.0, rel=1e-12)
    assert list(home.rglob("*")) == []


PROBE = """
import importlib.machinery, importlib.util, sys
from pathlib import Path
import mujoco
from lkbench.errors import LkbenchError
from lkbench.vehicle import tire
case, origin = sys.argv[1], sys.argv[2]
real_find_spec = importlib.util.find_spec
def find_spec(name, package=None):
    if name != tire.EXTENSION or case in ("mujoco", "layout", "source"):
        return real_find_spec(name, package)
    return None if case == "missing" else importlib.machinery.ModuleSpec(name, None, origin=origin)
importlib.util.find_spec = find_spec
if case == "mujoco":
    mujoco.mj_version = lambda: 4000099
if case == "layout":
    tire.N_OUTPUTS += 1
if case == "source":
    tire.SOURCES = (Path(origin), *tire.SOURCES[1:])
try:
    tire.install()
    print("loaded")
except LkbenchError as exc:
    print(exc)
"""


NP, NO, NL = tire.N_PARAMS, tire.N_OUTPUTS, len(tire.TireLaw)
NC, ND = len(tire.PAC_KEYS), resistance.N_DRAG
"""Table sizes of the module (the layout case adds an output)."""


@pytest.mark.parametrize(
    ("case", "cause"),
    [
        ("missing", f"the compiled module {tire.EXTENSION} is not installed"),
        ("truncated_1/8", "is truncated"),  # inside the mapped segments: SIGBUS if loaded
        ("truncated_1/2", "is truncated"),
        ("truncated_9/10", "is truncated"),  # only the section table and debug info cut
        ("not_a_library", "cannot load"),
        ("no_symbols", "undefined symbol: lk_tire_build_info"),
        ("mujoco", f"was built for MuJoCo {mujoco.__version__}, this is MuJoCo 4.0.99"),
        ("layout", f"has tables of sizes [4, {NP}, {NO}, {NL}, {NC}, {ND}], tire.py expects "
                   f"[4, {NP}, {NO + 1}, {NL}, {NC}, {ND}]"),
        ("source", "was built from another version of"),  # tire.c edited, not rebuilt
    ],
)
def test_broken_module_is_one_line_naming_cause_and_fallback(
    tmp_path: Path, case: str, cause: str
) -> None:
    built = Path(importlib.util.find_spec(tire.EXTENSION).origin)
    origin = tmp_path / built.name
    if case.startswith("truncated_"):
        numerator, denominator = map(int, case.removeprefix("truncated_").split("/"))
        origin.write_bytes(built.read_bytes()[: built.stat().st_size * numerator // denominator])
    elif case == "not_a_library":
        origin.write_text("not a shared library\n")
    elif case == "no_symbols":
        origin = tire._libmujoco()  # a good shared library, without the tire functions
    elif case == "source":
        origin = tmp_path / "tire.c"
        origin.write_text(tire.SOURCE.read_text() + "/* edited */\n")
    env = {**os.environ, "PYTHONFAULTHANDLER": "1"}  # a crash prints where
    result = _python(PROBE, case, str(origin), cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr  # no crash (SIGBUS on a truncated file)
    assert result.stderr == ""
    lines = result.stdout.splitlines()
    assert len(lines) == 1, result.stdout
    assert lines[0].startswith("tire model unavailable: ")
    assert cause in lines[0]
    assert lines[0].endswith("use --plant single_track")
