"""The PAC2002 tire from a ``.tir`` file: the parser's one-line errors, the native C law
against CommonRoad's independent PAC2002 functions and against the formula's closed
forms, and the law in the MuJoCo vehicle (its outputs and the steering load).

Sign mapping to CommonRoad (``vehiclemodels.utils.tire_model``): lkbench's slips are
the ISO/TYDEX ones, kappa > 0 driving and tan(alpha) > 0 for a contact point sliding to
the left; CommonRoad's ``formula_longitudinal`` takes the braking slip s = -kappa (it
negates it), ``formula_lateral`` the ISO slip angle (tan(alpha) here: both use the
number as the Magic Formula's alpha*), and both return ISO forces. The combined-slip
``formula_lateral_comb`` gets the ISO kappa, as PAC2002 defines it (CommonRoad's own
multi-body model passes its braking slip s there, which mirrors the kappa shift RHY1
and the kappa-induced side force RVY5/RVY6; their sign is the one difference found). CommonRoad's
functions have no load dependence in the coefficients (K_y = p_ky1 F_z, mu_y = p_dy1)
and no aligning moment: each load of the grid maps the .tir's load-dependent values at
that load into their coefficients (p_ky1 = K_y(F_z)/F_z, p_dy1 = mu_y(F_z), ...);
the load dependence itself and M_z are checked against the closed forms.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from vehiclemodels.utils import tire_model as commonroad
from vehiclemodels.utils.tireParameters import TireParameters

from lkbench.errors import ConfigError
from lkbench.interfaces import Pose
from lkbench.vehicle import tire
from lkbench.vehicle.mjcf import build_model
from lkbench.vehicle.multibody import MultibodyOptions, MultibodyPlant
from lkbench.vehicle.params import Perturbation, load_vehicle_params
from lkbench.vehicle.tir import TirFile, read_tir
from lkbench.vehicle.vehicle_file import VEHICLE_DIR, VehicleFile
from tests.test_bad_inputs import GOOD_VEHICLE, REPO

TIR = VEHICLE_DIR / "sedan_215_55R17.tir"
SHIPPED = read_tir(TIR)
LOADS = (1500.0, 3317.5, 4285.3, 6000.0, 8000.0)
SLIPS = np.linspace(-0.3, 0.3, 25)
R0 = SHIPPED.unloaded_radius


def _with(tir: TirFile, **changes: float) -> TirFile:
    return dataclasses.replace(tir, coefficients=tir.coefficients | changes)


SHIFTED = _with(SHIPPED, PHX1=0.004, RHX1=0.01, RHY1=0.01, RBY3=0.02, REX1=-0.3, REX2=0.2,
                REY1=-0.4, REY2=0.1, PEY2=-0.2, PDX2=-0.1, PKX2=-1.0)
"""The shipped tire with the shifts and curvatures CommonRoad's functions also have."""


def _law(tir: TirFile, fz: float, kappa: float, tan_alpha: float) -> tuple[float, float, float]:
    return tire.pac2002(tir.vector(), tir.unloaded_radius, fz, kappa, tan_alpha)


def _commonroad_parameters(t: TirFile, fz: float) -> TireParameters:
    """CommonRoad's coefficients for the .tir tire at load ``fz`` (module docstring); of
    the scaling factors LKX, LKY, LMUX and LMUY (the others are 1 here)."""
    assert all(t[k] == 1.0 for k in tire.PAC_KEYS
               if k.startswith("L") and k not in ("LKX", "LKY", "LMUX", "LMUY"))
    dfz = (fz - t["FNOMIN"]) / t["FNOMIN"]
    k_x = fz * (t["PKX1"] + t["PKX2"] * dfz) * math.exp(t["PKX3"] * dfz) * t["LKX"]
    k_y = t["PKY1"] * t["FNOMIN"] * math.sin(2 * math.atan(fz / (t["PKY2"] * t["FNOMIN"])))
    k_y *= t["LKY"]
    return TireParameters(
        p_cx1=t["PCX1"], p_dx1=(t["PDX1"] + t["PDX2"] * dfz) * t["LMUX"], p_dx3=0.0,
        p_ex1=(t["PEX1"] + t["PEX2"] * dfz + t["PEX3"] * dfz**2), p_kx1=k_x / fz,
        p_hx1=t["PHX1"] + t["PHX2"] * dfz, p_vx1=0.0,
        r_bx1=t["RBX1"], r_bx2=t["RBX2"], r_cx1=t["RCX1"], r_ex1=t["REX1"] + t["REX2"] * dfz,
        r_hx1=t["RHX1"],
        p_cy1=t["PCY1"], p_dy1=(t["PDY1"] + t["PDY2"] * dfz) * t["LMUY"], p_dy3=0.0,
        p_ey1=t["PEY1"] + t["PEY2"] * dfz, p_ky1=k_y / fz, p_hy1=0.0, p_hy3=0.0,
        p_vy1=0.0, p_vy3=0.0,
        r_by1=t["RBY1"], r_by2=t["RBY2"], r_by3=t["RBY3"], r_cy1=t["RCY1"],
        r_ey1=t["REY1"] + t["REY2"] * dfz, r_hy1=t["RHY1"] + t["RHY2"] * dfz,
        r_vy1=t["RVY1"] + t["RVY2"] * dfz, r_vy3=0.0, r_vy4=t["RVY4"], r_vy5=t["RVY5"],
        r_vy6=t["RVY6"],
    )  # fmt: skip


def _commonroad(t: TirFile, fz: float, kappa: float, tan_alpha: float) -> tuple[float, float]:
    """(F_x, F_y) of CommonRoad's PAC2002 combined-slip functions, lkbench's signs."""
    p = _commonroad_parameters(t, fz)
    s = -kappa  # CommonRoad's longitudinal slip is positive when braking
    fx0 = commonroad.formula_longitudinal(s, 0.0, fz, p)
    fy0, mu_y = commonroad.formula_lateral(tan_alpha, 0.0, fz, p)
    fx = commonroad.formula_longitudinal_comb(s, tan_alpha, fx0, p)
    fy = commonroad.formula_lateral_comb(kappa, tan_alpha, 0.0, mu_y, fz, fy0, p)
    return fx, fy


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| relative to the largest |b| of the set."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ---------------------------------------------------------------- against CommonRoad
@pytest.mark.parametrize("tir", [SHIPPED, SHIFTED], ids=["shipped", "shifted"])
def test_forces_match_commonroad_pure_and_combined_within_1_percent(tir: TirFile) -> None:
    """Over alpha, kappa in [-0.3, 0.3] and F_z 1.5-8 kN: measured 2e-16 (the same
    equations, evaluated in another language and another order)."""
    worst = 0.0
    for fz in LOADS:
        ours, theirs = [], []
        for kappa in SLIPS:
            for tan_alpha in SLIPS:
                ours.append(_law(tir, fz, kappa, tan_alpha)[:2])
                theirs.append(_commonroad(tir, fz, kappa, tan_alpha))
        ours_a, theirs_a = np.array(ours), np.array(theirs)
        for axis in (0, 1):
            worst = max(worst, _relative(ours_a[:, axis], theirs_a[:, axis]))
        pure_y = [_law(tir, fz, 0.0, a)[1] for a in SLIPS]
        pure_x = [_law(tir, fz, k, 0.0)[0] for k in SLIPS]
        p = _commonroad_parameters(tir, fz)
        worst = max(worst, _relative(np.array(pure_y), np.array(
            [commonroad.formula_lateral(a, 0.0, fz, p)[0] for a in SLIPS])))
        worst = max(worst, _relative(np.array(pure_x), np.array(
            [commonroad.formula_longitudinal(-k, 0.0, fz, p) for k in SLIPS])))
    assert worst < 0.01
    assert worst < 1e-9  # the same equations: anything larger is a formula difference


# ---------------------------------------------------------------- closed forms
def test_cornering_and_slip_stiffness_follow_the_closed_forms_in_load() -> None:
    """K_y = PKY1 FNOMIN sin(2 atan(F_z / (PKY2 FNOMIN))), K_x = F_z (PKX1 + PKX2 dfz)
    exp(PKX3 dfz): the slopes of the C law at zero slip, within 1e-6 (1 %: required)."""
    t, h = SHIFTED, 1e-6
    fz0 = t["FNOMIN"]
    for fz in LOADS:
        dfz = (fz - fz0) / fz0
        k_y = t["PKY1"] * fz0 * math.sin(2 * math.atan(fz / (t["PKY2"] * fz0)))
        slope_y = (_law(t, fz, 0.0, h)[1] - _law(t, fz, 0.0, -h)[1]) / (2 * h)
        assert slope_y == pytest.approx(k_y, rel=1e-6)
        k_x = fz * (t["PKX1"] + t["PKX2"] * dfz) * math.exp(t["PKX3"] * dfz)
        shift = t["PHX1"]  # the slope is that of the shifted curve at kappa = -S_Hx
        slope_x = (_law(t, fz, -shift + h, 0.0)[0] - _law(t, fz, -shift - h, 0.0)[0]) / (2 * h)
        assert slope_x == pytest.approx(k_x, rel=1e-6)
        assert t.cornering_stiffness(fz) == pytest.approx(-k_y, rel=1e-12)


def test_peak_forces_are_mu_fz_with_the_load_dependent_friction() -> None:
    for fz in LOADS:
        dfz = (fz - SHIPPED["FNOMIN"]) / SHIPPED["FNOMIN"]
        slips = np.linspace(0.0, 0.6, 6001)
        peak_y = max(abs(_law(SHIPPED, fz, 0.0, a)[1]) for a in slips)
        peak_x = max(_law(SHIPPED, fz, k, 0.0)[0] for k in slips)
        assert peak_y == pytest.approx((SHIPPED["PDY1"] + SHIPPED["PDY2"] * dfz) * fz, rel=1e-6)
        assert peak_x == pytest.approx((SHIPPED["PDX1"] + SHIPPED["PDX2"] * dfz) * fz, rel=1e-6)


def test_aligning_moment_is_minus_trail_times_force_and_aligning_stiffness() -> None:
    """Pure slip: M_z = -t F_y with t = D_t cos(C_t atan(B_t a - E_t (B_t a - atan(B_t a))))
    cos(alpha), D_t = F_z (QDZ1 + QDZ2 dfz) R0 / FNOMIN; at zero slip dM_z/d alpha =
    -D_t K_y. Checked with a residual torque (QDZ6, QDZ7, QBZ9) and a trail shift too."""
    t = SHIPPED
    fz0 = t["FNOMIN"]
    for fz in LOADS:
        dfz = (fz - fz0) / fz0
        d_t = fz * (t["QDZ1"] + t["QDZ2"] * dfz) * R0 / fz0
        b_t = t["QBZ1"] + t["QBZ2"] * dfz
        k_y = t["PKY1"] * fz0 * math.sin(2 * math.atan(fz / (t["PKY2"] * fz0)))
        h = 1e-6
        stiffness = (_law(t, fz, 0.0, h)[2] - _law(t, fz, 0.0, -h)[2]) / (2 * h)
        assert stiffness == pytest.approx(-d_t * k_y, rel=1e-6)
        for a in SLIPS:
            x = b_t * a
            trail = d_t * math.cos(t["QCZ1"] * math.atan(x - t["QEZ1"] * (x - math.atan(x))))
            _, fy, mz = _law(t, fz, 0.0, a)
            assert mz == pytest.approx(-trail * fy / math.sqrt(1 + a * a), rel=1e-9, abs=1e-9)
    residual = _with(t, QDZ6=0.004, QDZ7=-0.001, QBZ9=5.0)
    for fz in LOADS:
        dfz = (fz - fz0) / fz0
        d_r = fz * (0.004 - 0.001 * dfz) * R0
        for a in (0.0, 0.05, -0.12):
            extra = _law(residual, fz, 0.0, a)[2] - _law(t, fz, 0.0, a)[2]
            assert extra == pytest.approx(d_r * math.cos(math.atan(5.0 * a))
                                          / math.sqrt(1 + a * a), rel=1e-9)


def test_combined_slip_weighting_and_equivalent_slip_of_the_trail() -> None:
    """F_y(a, k) = G_yk F_y(a, 0) with G_yk = cos(RCY1 atan(B k)), B = RBY1 cos(atan(RBY2 a));
    F_x likewise with G_xa; M_z(a, k) = -t(a_eq) F_y(a, k), a_eq = sqrt(a^2 + (K_x/K_y)^2
    k^2): t(a_eq) from the pure-slip law at a_eq (cos(alpha) of the actual alpha)."""
    t = SHIPPED
    for fz in (3317.5, 6000.0):
        dfz = (fz - t["FNOMIN"]) / t["FNOMIN"]
        k_x = fz * t["PKX1"] * math.exp(t["PKX3"] * dfz)
        k_y = -t.cornering_stiffness(fz)
        for kappa in (-0.08, 0.02, 0.1):
            for a in (-0.1, 0.03, 0.2):
                fx, fy, mz = _law(t, fz, kappa, a)
                fx0 = _law(t, fz, kappa, 0.0)[0]
                fy0 = _law(t, fz, 0.0, a)[1]
                g_yk = math.cos(t["RCY1"] * math.atan(
                    t["RBY1"] * math.cos(math.atan(t["RBY2"] * a)) * kappa))
                g_xa = math.cos(t["RCX1"] * math.atan(
                    t["RBX1"] * math.cos(math.atan(t["RBX2"] * kappa)) * a))
                assert fy == pytest.approx(g_yk * fy0, rel=1e-12)
                assert fx == pytest.approx(g_xa * fx0, rel=1e-12)
                a_eq = math.copysign(math.hypot(a, k_x / k_y * kappa), a)
                _, fy_eq, mz_eq = _law(t, fz, 0.0, a_eq)
                trail = -mz_eq / fy_eq * math.sqrt(1 + a_eq**2) / math.sqrt(1 + a * a)
                assert mz == pytest.approx(-trail * fy, rel=1e-9)


def test_shipped_tire_gives_the_paper_cornering_stiffness_at_the_static_loads() -> None:
    vehicle = VehicleFile()
    rear = 80000.0 / SHIPPED.cornering_stiffness(3317.487)
    assert vehicle.spec.tire.lky_rear == 1.0 and rear == pytest.approx(1.0, abs=1e-5)
    front = SHIPPED.scaled(vehicle.spec.tire.lky_front).cornering_stiffness(4285.263)
    assert front == pytest.approx(52000.0, rel=1e-6)
    params = load_vehicle_params()  # at the compiled car's static loads: the paper's values
    assert params.cornering_stiffness_front == pytest.approx(52000.0, rel=1e-12)
    assert params.cornering_stiffness_rear == pytest.approx(80000.0, rel=1e-12)


# ---------------------------------------------------------------- one wheel in MuJoCo
def _one_wheel(sigma: float) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A free wheel without gravity carrying the shipped tire, PAC2002 law."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.worldbody.add_body(name="wheel", mass=20.0, inertia=[0.6, 1.0, 0.6]).add_freejoint()
    tire.add_tires(spec, 1)
    model = spec.compile()
    params = tire.TireParams(
        cornering_stiffness=1.0, longitudinal_stiffness=1.0, friction=1.0,
        unloaded_radius=R0, radial_stiffness=SHIPPED.vertical_stiffness,
        radial_damping=SHIPPED.vertical_damping, relaxation_length=sigma,
        pac2002=SHIPPED.vector())  # fmt: skip
    tire.configure(model, ["wheel"], [params], tire.TireLaw.PAC2002, min_speed=1.0)
    tire.install()
    return model, mujoco.MjData(model)


def _roll(model: mujoco.MjModel, data: mujoco.MjData) -> tire.TireOutputs:
    """The wheel 20 mm into the road at 20 m/s, sliding left at 0.6 m/s, slip ratio +2 %."""
    height, speed = R0 - 0.02, 20.0
    data.qpos[:3] = [0.0, 0.0, height]
    data.qvel[:6] = [speed, 0.6, 0.0, 0.0, speed * 1.02 / height, 0.0]
    mujoco.mj_forward(model, data)
    return tire.TireOutputs(model, data)


def test_one_wheel_applies_the_pac2002_force_and_aligning_moment() -> None:
    model, data = _one_wheel(0.0)
    out = _roll(model, data)
    fz = SHIPPED.vertical_stiffness * 0.02
    assert out.fz[0] == pytest.approx(fz, rel=1e-9)
    assert out.kappa[0] == pytest.approx(0.02, rel=1e-9)
    assert out.tan_alpha[0] == pytest.approx(0.6 / 20.0, rel=1e-9)
    fx, fy = _commonroad(SHIPPED, fz, 0.02, 0.03)
    assert (out.fx[0], out.fy[0]) == pytest.approx((fx, fy), rel=1e-9)
    assert out.fy[0] < 0 < out.mz[0]  # ISO: a slip to the left, a force to the right
    # on the free joint: the force, and r x F + M_z n about the centre, r = (0, 0, -r_l)
    force = np.array([out.fx[0], out.fy[0], out.fz[0]])
    moment = np.cross([0.0, 0.0, -(R0 - 0.02)], force) + np.array([0.0, 0.0, out.mz[0]])
    np.testing.assert_allclose(data.qfrc_passive[:3], force, rtol=1e-9)
    np.testing.assert_allclose(data.qfrc_passive[3:], moment, rtol=1e-9, atol=1e-9)


def test_one_wheel_relaxes_over_the_load_dependent_length() -> None:
    """With relaxation on, PAC2002 lags tan(alpha) over sigma_alpha = PTY1 sin(2 atan(F_z /
    (PTY2 FNOMIN))) R0 at the current load: one backward-Euler step from rest."""
    model, data = _one_wheel(1.0)  # > 0: on; the length comes from the .tir
    out = _roll(model, data)
    fz = SHIPPED.vertical_stiffness * 0.02
    sigma = SHIPPED["PTY1"] * math.sin(2 * math.atan(fz / (SHIPPED["PTY2"] * SHIPPED[
        "FNOMIN"]))) * R0
    gain = model.opt.timestep * 20.0 / sigma
    relaxed = gain / (1 + gain) * 0.03
    assert out.tan_alpha_relaxed[0] == pytest.approx(relaxed, rel=1e-9)
    assert out.fy[0] == pytest.approx(_law(SHIPPED, fz, 0.02, relaxed)[1], rel=1e-9)


def test_the_cornering_stiffness_perturbation_scales_lky_on_every_wheel() -> None:
    """Sweeps of cornering_stiffness_scale act through LKY: the whole K_y(F_z) curve of
    PAC2002 and the simple laws' C_alpha scale alike, as the single track's C_f, C_r."""
    vehicle = VehicleFile()
    lky = vehicle.spec.tire
    model = build_model(vehicle, cornering_stiffness_scale=1.3)
    table = model.numeric(tire.NUMERIC_NAME).data[tire.N_HEADER:].reshape(4, tire.N_PARAMS)
    pac = table[:, tire.N_SIMPLE:]
    expected = np.array([lky.lky_front] * 2 + [lky.lky_rear] * 2) * 1.3
    np.testing.assert_allclose(pac[:, tire.PAC_KEYS.index("LKY")], expected, rtol=1e-12)
    params = Perturbation(cornering_stiffness_scale=1.3).apply(load_vehicle_params())
    np.testing.assert_allclose(table[:, 4], [params.cornering_stiffness_front] * 2
                               + [params.cornering_stiffness_rear] * 2, rtol=1e-12)


# ---------------------------------------------------------------- in the vehicle
@pytest.fixture(scope="module")
def turning() -> MultibodyPlant:
    """The sedan in a steady left turn at 20 m/s, ~0.4 g, on PAC2002 tires."""
    plant = MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())
    plant.reset(Pose(0.0, 0.0, 0.0), 20.0)
    for k in range(500):
        plant.step(math.radians(2.75) if k > 10 else 0.0, 0.01)
    return plant


def test_the_simulated_tires_are_commonroads_pac2002_at_their_slips(turning) -> None:
    """The native law on the physics path: each wheel's logged F_x, F_y at its logged load
    and slips against CommonRoad's functions, M_z against -t F_y (within 1 %)."""
    tires = turning.tires
    tir = VehicleFile().tir
    lky = VehicleFile().spec.tire
    for i, axle_factor in enumerate((lky.lky_front, lky.lky_front, lky.lky_rear, lky.lky_rear)):
        scaled = tir.scaled(axle_factor)
        fz, kappa, tan_alpha = tires.fz[i], tires.kappa[i], tires.tan_alpha[i]
        fx, fy = _commonroad(scaled, fz, kappa, tan_alpha)
        assert tires.fy[i] == pytest.approx(fy, rel=0.01)
        assert abs(tires.fx[i] - fx) < 0.01 * abs(fy)
        assert tires.mz[i] == pytest.approx(_law(scaled, fz, kappa, tan_alpha)[2], rel=1e-9)
        assert tires.mz[i] * tires.fy[i] < 0  # aligning: against the slip
    assert abs(tires.fy).min() > 500.0


def test_steering_wheel_torque_of_a_04_g_turn(turning) -> None:
    """Virtual work through the steering: the rack force the drive holds is the front
    aligning moments over the rack-to-road-wheel-angle slope, so the steering-wheel
    torque is about -(M_z,fl + M_z,fr) / i_s (within 10 %: kingpin inclination, rack
    damping). Measured 7.4 N m at 0.40 g (statics 7.0); Segel (1964) found 17 ft lb/g
    (9.2 N m at 0.40 g) the drivers' optimum of an unassisted car."""
    state = turning.step(math.radians(2.75), 0.01)  # one more period of the steady turn
    ay = state.ay
    assert 3.6 < ay < 4.4
    torque = state.extra["steering_wheel_torque_n_m"]
    front_mz = turning.tires.mz[0] + turning.tires.mz[1]
    assert torque == pytest.approx(-front_mz / VehicleFile().spec.steering.ratio, rel=0.10)
    assert 4.0 < torque < 15.0
    assert state.extra["rack_force_n"] < 0  # the drive holds the rack against the tie rods


# ---------------------------------------------------------------- parser errors
GOOD = TIR.read_text()


@pytest.mark.parametrize(("change", "key", "message"), [
    (("PKY1                     = -23.615124162362974", "PKY1 = 23.6"), "PKY1",
     "must be negative"),
    (("PDY1                     = 1.00", "PDY1 = one"), "PDY1", "not a number: 'one'"),
    (("FNOMIN                   = 4000.0", ""), "FNOMIN", "missing in [VERTICAL]"),
    (("PROPERTY_FILE_FORMAT     = 'PAC2002'", "PROPERTY_FILE_FORMAT = 'MF_61'"),
     "PROPERTY_FILE_FORMAT", "must be 'PAC2002'"),
    (("LENGTH                   = 'meter'", "LENGTH = 'mm'"), "LENGTH", "must be 'meter'"),
    (("PCY1                     = 1.30", "PCY1 = 1.3\nPCY1 = 1.4"), "PCY1", "given twice"),
    (("LKY                      = 1.0", "LKY = 0"), "LKY", "scaling factor must be positive"),
    (("QDZ1                     = 0.09", "QDZ1 = inf"), "QDZ1", "must be a finite number"),
])  # fmt: skip
def test_bad_tir_is_one_line_naming_file_and_key(tmp_path: Path, change, key, message) -> None:
    old, new = change
    assert old in GOOD
    path = tmp_path / "bad.tir"
    path.write_text(GOOD.replace(old, new))
    with pytest.raises(ConfigError) as caught:
        read_tir(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: {key}: ") and message in text and "\n" not in text


def test_missing_tir_names_the_vehicle_file_key(cli, tmp_path: Path) -> None:
    vehicle = GOOD_VEHICLE.replace(f'"{REPO / "vehicle_mjcf" / "sedan_215_55R17.tir"}"',
                                   '"sedan_215_55R17.tir"')
    path = tmp_path / "vehicle.toml"
    path.write_text(vehicle)  # the .tir is named relative to the vehicle file: not here
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                 "--set", f'vehicle_file="{path}"', "--out", str(tmp_path / "out"))
    assert result.code == 2
    assert f"error: {path}: tire.tir: {tmp_path / 'sedan_215_55R17.tir'}: file not found" \
        in result.err
    assert "Traceback" not in result.err


def test_the_coefficient_order_is_the_c_tables() -> None:
    """tire.py's PAC_KEYS are the enum of tire.c that ends in LK_NPAC, in order (the build
    checks only the count)."""
    source = tire.SOURCE.read_text()
    enum = re.search(r"enum \{\s*(LK_FNOMIN.*?)LK_NPAC\s*\};", source, re.S)
    assert enum is not None
    names = [n.strip().removeprefix("LK_") for n in enum[1].split(",") if n.strip()]
    assert tuple(names) == tire.PAC_KEYS
