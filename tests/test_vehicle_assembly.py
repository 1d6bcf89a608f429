"""The vehicle generated from its subsystem files (lkbench/vehicle/assembly.py, mirror.py).

The right side is checked against the mirror image of the left in the compiled model --
positions, inertia tensors and joint axes in world axes, and motions: a joint moved on the
left and its twin moved as ``Mirror.sign`` says put every right body at the mirror image
of its left twin -- and the data of the subsystem files against the model they give.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
import tomli_w

from lkbench.validation import read_toml
from lkbench.vehicle import assembly
from lkbench.vehicle.mirror import SIDE_TOKENS, twin_name
from lkbench.vehicle.mjcf import build_model, lumped_inertia
from lkbench.vehicle.vehicle_file import VEHICLE_DIR, VehicleFile
from tests.test_bad_inputs import GOOD_MJCF, GOOD_MJCF_VEHICLE, assert_clean_failure

S = np.diag([1.0, -1.0, 1.0])
"""The reflection y -> -y."""


LEFT_TOKENS = set(SIDE_TOKENS)
RIGHT_TOKENS = set(SIDE_TOKENS.values())


def _side(name: str | None) -> str:
    parts = set((name or "").split("_"))
    return "left" if parts & LEFT_TOKENS else "right" if parts & RIGHT_TOKENS else ""


def _pairs(model: mujoco.MjModel, kind: mujoco.mjtObj, count: int) -> list[tuple[int, int]]:
    """(left id, its twin's id) of every element of ``kind`` named for the left side."""
    names = [mujoco.mj_id2name(model, kind, i) for i in range(count)]
    pairs = [(i, mujoco.mj_name2id(model, kind, twin_name(n)))
             for i, n in enumerate(names) if _side(n) == "left"]
    assert all(j >= 0 for _, j in pairs)
    assert len(pairs) == sum(_side(n) == "right" for n in names)  # one to one
    return pairs


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_model(VehicleFile())


def _kinematics(model: mujoco.MjModel, qpos: np.ndarray | None = None) -> mujoco.MjData:
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_tendon(model, data)
    return data


def test_every_left_element_has_a_twin(model) -> None:
    counts = {kind: len(_pairs(model, kind, count)) for kind, count in (
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody), (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
        (mujoco.mjtObj.mjOBJ_SITE, model.nsite), (mujoco.mjtObj.mjOBJ_TENDON, model.ntendon),
        (mujoco.mjtObj.mjOBJ_EQUALITY, model.neq), (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
    )}  # fmt: skip
    # bodies: lower/upper arm, knuckle, 2 wheels, 2 links; joints: 4 bushings x 6, ball,
    # 2 spins; sites: 23 of the vehicle + 4 of the stops; tendons: tie rod, 2 springs,
    # 2 shocks + 2 stops; equalities: ball joint, tie rod, 2 links; drive, 2 brakes
    assert list(counts.values()) == [7, 27, 27, 7, 4, 3]


def test_the_right_side_is_the_mirror_image_in_the_design_position(model) -> None:
    data = _kinematics(model)
    for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody):
        assert data.xpos[i][1] > 0  # the left side is left
        np.testing.assert_allclose(data.xpos[j], S @ data.xpos[i], atol=1e-15)
        np.testing.assert_allclose(data.xipos[j], S @ data.xipos[i], atol=1e-15)
        assert model.body_mass[j] == model.body_mass[i]

        def tensor(b: int) -> np.ndarray:
            rot = data.ximat[b].reshape(3, 3)
            return rot @ np.diag(model.body_inertia[b]) @ rot.T

        np.testing.assert_allclose(tensor(j), S @ tensor(i) @ S, atol=1e-14)
    for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite):
        assert data.site_xpos[i][1] > 0
        np.testing.assert_allclose(data.site_xpos[j], S @ data.site_xpos[i], atol=1e-15)
    for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_TENDON, model.ntendon):
        assert data.ten_length[j] == pytest.approx(data.ten_length[i], abs=1e-15)
        for field in ("tendon_stiffness", "tendon_damping", "tendon_lengthspring"):
            np.testing.assert_array_equal(getattr(model, field)[j], getattr(model, field)[i])
    for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_EQUALITY, model.neq):
        for field in ("eq_type", "eq_solref", "eq_solimp", "eq_data"):
            np.testing.assert_array_equal(getattr(model, field)[j], getattr(model, field)[i])


def _joint_pairs(model: mujoco.MjModel) -> list[tuple[int, int, float]]:
    """(left, twin, sign) of every hinge and slide: sign +1 if the twin's coordinate is the
    left one's in the mirror image of its motion (from the world axes: a slide's motion
    reflects as a vector, a hinge's as a pseudovector)."""
    data = _kinematics(model)
    out = []
    for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt):
        kind = mujoco.mjtJoint(model.jnt_type[i])
        if kind in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            along = float(data.xaxis[j] @ (S @ data.xaxis[i]))
            assert abs(abs(along) - 1.0) < 1e-12  # +- the mirror image of the left axis
            out.append((i, j, along if kind == mujoco.mjtJoint.mjJNT_SLIDE else -along))
    return out


def test_twin_joints_keep_their_local_axis_and_bushing(model) -> None:
    """As the hand-written right side had: the same local axis and rates as the left."""
    pairs = _joint_pairs(model)
    assert len(pairs) == 6 * 4 + 2  # four bushings, two wheel spins
    for i, j, _ in pairs:
        np.testing.assert_array_equal(model.jnt_axis[j], model.jnt_axis[i])
        assert model.jnt_stiffness[j] == model.jnt_stiffness[i]
        assert model.dof_damping[model.jnt_dofadr[j]] == model.dof_damping[model.jnt_dofadr[i]]
    bar = model.tendon("stabilizer_front").id
    adr = model.tendon_adr[bar]
    assert list(model.wrap_prm[adr:adr + 2]) == [1.0, 1.0]  # k (q_fl + q_fr)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_mirrored_motion_puts_every_right_body_at_the_mirror_image(model, sign) -> None:
    """Every left hinge and slide moved by a small amount, every twin by its sign times it:
    the right bodies sit at the mirror image of the left ones. The stabilizer's twist (its
    fixed tendon) is zero in that symmetric motion and twice the left arm's rotation in the
    opposite one (sign = -1)."""
    qpos = model.qpos0.copy()
    rng = np.random.default_rng(0)
    for i, j, twin_sign in _joint_pairs(model):
        step = rng.uniform(-0.01, 0.01)
        qpos[model.jnt_qposadr[i]] += step
        qpos[model.jnt_qposadr[j]] += sign * twin_sign * step
    data = _kinematics(model, qpos)
    design = _kinematics(model)
    bar = model.tendon("stabilizer_front").id
    left_rx = qpos[model.jnt_qposadr[model.joint("lower_arm_fl_rx").id]]
    twist = data.ten_length[bar] - design.ten_length[bar]
    if sign > 0:
        moved = 0
        for i, j in _pairs(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody):
            np.testing.assert_allclose(data.xpos[j], S @ data.xpos[i], atol=1e-14)
            np.testing.assert_allclose(data.xmat[j].reshape(3, 3) @ np.diag(model.body_inertia[j])
                                       @ data.xmat[j].reshape(3, 3).T,
                                       S @ data.xmat[i].reshape(3, 3)
                                       @ np.diag(model.body_inertia[i])
                                       @ data.xmat[i].reshape(3, 3).T @ S, atol=1e-14)
            moved += not np.allclose(data.xpos[i], design.xpos[i], atol=1e-4)
        assert moved >= 6  # the motion is not nothing
        assert twist == pytest.approx(0.0, abs=1e-15)
    else:
        assert twist == pytest.approx(2.0 * left_rx, rel=1e-12)


def _copy(folder: Path, file: str | None = None, edit=None) -> Path:
    """The shipped vehicle files in ``folder``, subsystem ``file`` edited by ``edit`` (on its
    parsed TOML); returns the vehicle file."""
    folder.mkdir(parents=True, exist_ok=True)
    for path in VEHICLE_DIR.iterdir():
        if path.suffix in (".toml", ".tir", ".xml"):
            shutil.copy(path, folder)
    if file is not None:
        data = read_toml(folder / file)
        edit(data)
        (folder / file).write_text(tomli_w.dumps(data))
    return folder / "vehicle.toml"


def test_a_stiffer_front_bar_is_one_key(tmp_path) -> None:
    def stiffer(data: dict) -> None:
        data["stabilizer"]["stiffness_n_m_rad"] = 3000.0

    base = build_model(VehicleFile())
    variant = build_model(VehicleFile(_copy(tmp_path, "sedan_front_suspension.toml", stiffer)))
    bar = base.tendon("stabilizer_front").id
    assert (base.tendon_stiffness[bar], variant.tendon_stiffness[bar]) == (1500.0, 3000.0)
    others = np.arange(base.ntendon) != bar
    np.testing.assert_array_equal(variant.tendon_stiffness[others], base.tendon_stiffness[others])
    np.testing.assert_array_equal(variant.jnt_stiffness, base.jnt_stiffness)


def test_the_subsystem_values_are_the_model_s(model) -> None:
    """Springs, dampers, bushings (the front A-arm's lumped pair), masses: the numbers of
    the subsystem files, once per side."""
    data = VehicleFile().subsystems
    assert data is not None
    front, rear = data.front_suspension, data.rear_suspension
    for corner, axle in (("fl", front), ("fr", front), ("rl", rear), ("rr", rear)):
        spring, shock = model.tendon(f"spring_{corner}").id, model.tendon(f"shock_{corner}").id
        assert model.tendon_stiffness[spring] == axle.spring.stiffness_n_m
        assert list(model.tendon_lengthspring[spring]) == [axle.spring.free_length_m] * 2
        assert model.tendon_damping[shock] == axle.damper.damping_n_s_m
        assert model.body_mass[model.body(f"wheel_{corner}").id] == axle.wheel.mass_kg
    b = front.bushing
    pair = 2 * b.stiffness_ry_n_m_rad + 2 * b.stiffness_z_n_m * (b.spacing_m / 2) ** 2
    assert model.jnt_stiffness[model.joint("upper_arm_fr_ry").id] == pytest.approx(pair)
    assert model.jnt_stiffness[model.joint("lower_link_rr_ry").id] == \
        rear.bushing.stiffness_ry_n_m_rad
    # the tire's radius is the .tir's only
    radius = VehicleFile().tir.unloaded_radius
    tires = model.geom_type == mujoco.mjtGeom.mjGEOM_CYLINDER
    assert tires.sum() == 4 and np.all(model.geom_size[tires, 0] == radius)


def test_the_scene_holds_road_and_light_the_vehicle_none(model) -> None:
    world = model.geom_bodyid == 0
    assert world.sum() == 1 and model.geom_type[world][0] == mujoco.mjtGeom.mjGEOM_PLANE
    assert model.nlight == 1 and model.light_bodyid[0] == 0
    vehicle = VehicleFile()
    assert vehicle.subsystems is not None
    empty = mujoco.MjSpec()
    assembly.add_vehicle(empty, vehicle.subsystems, vehicle.tir)
    alone = empty.compile()
    assert (alone.geom_bodyid == 0).sum() == 0 and alone.nlight == 0
    assert (alone.nbody, alone.njnt, alone.neq) == (model.nbody, model.njnt, model.neq)


def test_a_complete_mjcf_gives_the_same_car(tmp_path) -> None:
    """The generated car written as one MJCF (MjSpec.to_xml, 6 significant digits) and
    named as the vehicle file's mjcf: the same model to the digits written."""
    (tmp_path / "sedan.xml").write_text(GOOD_MJCF)
    path = tmp_path / "vehicle.toml"
    path.write_text(GOOD_MJCF_VEHICLE)
    own, generated = build_model(VehicleFile(path)), build_model(VehicleFile())
    for field in ("body_pos", "body_ipos", "body_mass", "body_inertia", "jnt_axis",
                  "jnt_stiffness", "dof_damping", "site_pos", "tendon_stiffness",
                  "tendon_damping", "wrap_prm", "eq_data", "eq_solref", "actuator_gainprm"):
        np.testing.assert_allclose(getattr(own, field), getattr(generated, field),
                                   rtol=1e-5, atol=1e-6, err_msg=field)
    assert lumped_inertia(own).mass == pytest.approx(lumped_inertia(generated).mass)


BAD_SUBSYSTEMS = [
    ("sedan_front_suspension.toml", lambda d: d["spring"].update(stifness_n_m=1.0),
     "spring.stifness_n_m: unknown key"),
    ("sedan_front_suspension.toml", lambda d: d["spring"].update(stiffness_n_m=-5.0),
     "spring.stiffness_n_m: Input should be greater than 0"),
    ("sedan_rear_suspension.toml", lambda d: d["hardpoints"].update(wheel_centre=[0.0, 1.0]),
     "hardpoints.wheel_centre"),
    ("sedan_rear_suspension.toml", lambda d: d["upper_link"].update(
        inertia_kg_m2=[0.001, 0.002, 0.027]),
     "upper_link.inertia_kg_m2: principal moments must be > 0 and each at most the sum"),
    ("sedan_steering.toml", lambda d: d.update(template="rack_and_pinon"),
     "template: Input should be 'rack_and_pinion'"),
    ("sedan_chassis.toml", lambda d: d["body"].pop("mass_kg"),
     "body.mass_kg: required key is missing"),
]


@pytest.mark.parametrize(("file", "edit", "message"), BAD_SUBSYSTEMS,
                         ids=[m.split(":")[0] for _, _, m in BAD_SUBSYSTEMS])
def test_a_bad_subsystem_key_is_one_line_naming_its_file(cli, tmp_path, file, edit, message):
    vehicle = _copy(tmp_path / "car", file, edit)
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                 "--set", f'vehicle_file="{vehicle}"', "--out", str(out))
    assert_clean_failure(result, f"{tmp_path / 'car' / file}: {message}", out)


def test_a_missing_subsystem_file_names_the_vehicle_file_key(cli, tmp_path) -> None:
    vehicle = _copy(tmp_path / "car")
    (tmp_path / "car" / "sedan_steering.toml").unlink()
    out = tmp_path / "out"
    result = cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                 "--set", f'vehicle_file="{vehicle}"', "--out", str(out))
    assert_clean_failure(result, f"{vehicle}: subsystems.steering: "
                         f"{tmp_path / 'car' / 'sedan_steering.toml'}: file not found", out)
