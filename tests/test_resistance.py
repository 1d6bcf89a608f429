"""Issue 15, item 3: road load, brakes and suspension stops of the multi-body car.

The rolling-resistance moment and the drag force of the native callback against hand
values; the coast-down and a saturated brake against the closed-form v(t) of
m_eff dv/dt = -(a + c v + b v^2) with the parameters taken from the vehicle file and the
compiled model; the brake split and a locked wheel; the stops against the wheel rate
measured below them and against the same runs without stops; bad values of the new
tables as one-line errors.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from lkbench.interfaces import Pose
from lkbench.vehicle import resistance, tire
from lkbench.vehicle.mjcf import WHEELS, build_model, lumped_inertia
from lkbench.vehicle.multibody import BRAKES, TRAVEL_KEYS, MultibodyOptions, MultibodyPlant
from lkbench.vehicle.params import GRAVITY, Perturbation
from lkbench.vehicle.vehicle_file import VehicleFile
from tests.test_bad_inputs import GOOD_VEHICLE, assert_clean_failure
from tests.test_physical_validity import vehicle_file

F_R, DRAG = 0.012, 0.5 * 1.225 * 0.30 * 2.2
"""The shipped vehicle file's f_r and rho C_d A / 2 [kg/m], by hand."""
TIRE = tire.TireParams(60000.0, 100000.0, 0.9, 0.33, 200000.0, 400.0, rolling_resistance=F_R)


def velocity(v0: float, t: np.ndarray, a: float, b: float, c: float, m_eff: float) -> np.ndarray:
    """v(t) [m/s] of m_eff dv/dt = -(a + c v + b v^2), v(0) = v0, while v > 0 (4ab > c^2)."""
    root = math.sqrt(4.0 * a * b - c * c)
    return (-c + root * np.tan(np.arctan((2.0 * b * v0 + c) / root)
                               - root * t / (2.0 * m_eff))) / (2.0 * b)


def road_load_model(plant: MultibodyPlant) -> tuple[float, float, float]:
    """(m_eff [kg], a [N], c [N s/m]) of the plant's model for ``velocity``: mass plus the
    wheels' spin inertia over the squared loaded radius, f_r m g, and the spin joints'
    damping over the squared radius."""
    m = plant.model
    radius = float(plant.tires.loaded_radius.mean())
    spin = sum(m.body_inertia[m.body(w).id][1] for w in WHEELS)
    damping = sum(m.dof_damping[m.jnt_dofadr[m.joint(f"{w}_spin").id]] for w in WHEELS)
    mass = lumped_inertia(m).mass
    return (mass + spin / radius**2, F_R * mass * float(np.linalg.norm(m.opt.gravity)),
            damping / radius**2)


# --- the native force elements by hand ---------------------------------------------------

@pytest.mark.parametrize("rolling_speed", [20.0, 0.1, -0.1])
def test_rolling_resistance_is_a_moment_against_the_spin(rolling_speed: float) -> None:
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.worldbody.add_body(name="wheel", mass=20.0, inertia=[0.6, 1.0, 0.6]).add_freejoint()
    tire.add_tires(spec, 1)
    model = spec.compile()
    tire.configure(model, ["wheel"], [TIRE], tire.TireLaw.LINEAR, min_speed=1.0)
    tire.install()
    data = mujoco.MjData(model)
    height = 0.31
    data.qpos[:3] = [0.0, 0.0, height]
    data.qvel[:6] = [rolling_speed, 0.0, 0.0, 0.0, rolling_speed / height, 0.0]  # no slip
    mujoco.mj_forward(model, data)
    fz = 200000.0 * (0.33 - height)
    # below ~1 m/s of rolling speed the sign fades in: tanh(v / 0.2 m/s)
    roll = -F_R * fz * height * math.tanh(rolling_speed / 0.2)
    np.testing.assert_allclose(data.qfrc_passive, [0.0, 0.0, fz, 0.0, roll, 0.0],
                               rtol=1e-9, atol=1e-9)


def test_drag_is_quadratic_in_airspeed_at_the_centre_of_pressure() -> None:
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.worldbody.add_body(name="car", mass=1500.0, inertia=[500, 2000, 2000]).add_freejoint()
    centre = np.array([-0.4, 0.1, 0.5])
    resistance.add_drag(spec, "car", centre)
    model = spec.compile()
    resistance.configure(model, DRAG)
    tire.install()
    data = mujoco.MjData(model)
    linear, angular = np.array([20.0, -1.0, 0.2]), np.array([0.0, 0.0, 0.3])
    data.qvel[:] = [*linear, *angular]
    mujoco.mj_forward(model, data)
    airspeed = linear + np.cross(angular, centre)
    force = -DRAG * np.linalg.norm(airspeed) * airspeed
    np.testing.assert_allclose(data.qfrc_passive, [*force, *np.cross(centre, force)], rtol=1e-9)


# --- coast-down and brakes against the closed form ---------------------------------------

def test_coast_down_follows_the_closed_form() -> None:
    """From 22 m/s with no drive: rolling resistance, drag and the wheel bearings' damping
    (a, b, c) decelerate m_eff = m + sum J / r^2. Within 0.1 % over 60 s (2 % asked)."""
    plant = MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions(coast_from_s=0.0))
    state = plant.reset(Pose(0.0, 0.0, 0.0), 22.0)
    m_eff, a, c = road_load_model(plant)
    time, speed = [0.0], [state.vx]
    for _ in range(6000):
        state = plant.step(0.0, 0.01)
        assert state.extra["drive_torque_n_m"] == state.extra["brake_torque_n_m"] == 0.0
        time.append(state.time)
        speed.append(state.vx)
    expected = velocity(22.0, np.array(time), a, DRAG, c, m_eff)
    error = np.abs(np.array(speed) / expected - 1.0)
    assert error.max() < 1e-3  # 0.05 % measured
    assert 10.0 < speed[-1] < 10.3  # without road load (main before issue 15): 20.4 m/s


def test_saturated_brakes_follow_the_closed_form_and_the_split(tmp_path: Path) -> None:
    """A 10 m/s step down of the speed reference holds the brakes at 2000 N m (below wheel
    lock) for 2 s: the brake force T / r adds to a; 70 % of it acts on the front wheels."""
    vehicle = VehicleFile(vehicle_file(tmp_path, max_brake_torque_n_m=2000.0))
    plant = MultibodyPlant(vehicle, Perturbation(), MultibodyOptions())
    plant.reset(Pose(0.0, 0.0, 0.0), 25.0)
    m_eff, a, c = road_load_model(plant)
    brakes = [plant.model.actuator(b).id for b in BRAKES]
    plant.speed_reference = 15.0
    time, speed = [], []
    for _ in range(200):
        state = plant.step(0.0, 0.01)
        assert state.extra["brake_torque_n_m"] == pytest.approx(2000.0)
        assert state.extra["drive_torque_n_m"] == 0.0
        torques = plant.data.actuator_force[brakes]
        assert torques[:2].sum() / torques.sum() == pytest.approx(0.70, abs=0.005)
        time.append(state.time)
        speed.append(state.vx)
    radius = float(plant.tires.loaded_radius.mean())
    # from 0.5 s on: past the pitch transient of the first tenths of a second
    time_, speed_ = np.array(time[49:]), np.array(speed[49:])
    expected = velocity(speed_[0], time_ - time_[0], a + 2000.0 / radius, DRAG, c, m_eff)
    assert np.abs(speed_ / expected - 1.0).max() < 0.005  # 0.18 % measured
    for _ in range(300):  # the reference is reached without wind-up
        state = plant.step(0.0, 0.01)
    assert state.vx == pytest.approx(15.0, abs=0.05)


def test_a_hard_stop_locks_the_front_wheels_but_never_spins_them_backwards() -> None:
    """6000 N m with 70 % front locks the front wheels (2100 N m each > mu F_z r): the car
    decelerates at the locked tires' sliding friction, no wheel turns backwards, the speed
    is reached. The PAC2002 tire slides at kappa = -1 with -F_x/F_z of 0.74-0.80 over the
    loads of the stop (2-6 kN, the .tir's closed form), below its peak mu_x of ~1.1."""
    plant = MultibodyPlant(VehicleFile(), Perturbation(), MultibodyOptions())
    plant.reset(Pose(0.0, 0.0, 0.0), 25.0)
    m = plant.model
    spin = [m.jnt_dofadr[m.joint(f"{w}_spin").id] for w in WHEELS]
    plant.speed_reference = 10.0
    speed, slowest = [25.0], np.inf
    for _ in range(500):
        speed.append(plant.step(0.0, 0.01).vx)
        slowest = min(slowest, plant.data.qvel[spin].min())
    # mean over 0.5-1.5 s: the chassis point's fore-aft vibration of the first tenths of a
    # second (up to 14 m/s^2 over one step) averages out; 7.55 m/s^2 measured (9.06 with
    # the simple Magic Formula, which does not fall off past its peak)
    deceleration = (speed[50] - speed[150]) / 1.0
    tir = VehicleFile().tir
    sliding = [-tire.pac2002(tir.vector(), tir.unloaded_radius, fz, -1.0, 0.0)[0] / fz
               for fz in (2000.0, 6000.0)]
    # the locked tires slide: their sliding friction over the stop's loads times g, plus at
    # most the road load (0.3 m/s^2)
    assert min(sliding) * GRAVITY < deceleration < max(sliding) * GRAVITY + 0.3
    assert 0.0 < slowest < 2.0  # locked fronts, held (not reversed) by their brakes
    assert speed[-1] == pytest.approx(10.0, abs=0.05)


# --- the bump and rebound stops -----------------------------------------------------------

def test_the_stops_add_their_rate_to_the_wheel_rate() -> None:
    """Settled travel under added mass: the front wheel rate k_w measured below the bump
    stop (500 -> 1000 kg) predicts the travel of the next 500 kg on the stop
    (2000 -> 2500 kg) as dF / (k_w + k_stop), dF = 500 kg g b / l / 2 (front wheel)."""
    vehicle = VehicleFile()

    def front_travel(mass: float) -> float:
        plant = MultibodyPlant(vehicle, Perturbation(added_mass=mass), MultibodyOptions())
        return plant.reset(Pose(0.0, 0.0, 0.0), 20.0).extra["travel_fl_m"]

    lumped = lumped_inertia(build_model(vehicle))
    load = 500.0 * 9.81 * lumped.b / (lumped.a + lumped.b) / 2.0
    free = front_travel(1000.0) - front_travel(500.0)
    wheel_rate = load / free
    heavy, heavier = front_travel(2000.0), front_travel(2500.0)
    assert 0.12 < heavy < heavier < 0.15  # on the stop at 120 mm, short of its 30 mm crush
    assert heavier - heavy == pytest.approx(load / (wheel_rate + 2.0e5), rel=0.05)


def _hard_turn(vehicle: VehicleFile) -> tuple[float, float]:
    """Highest and lowest wheel travel [m] of a 4 s turn at 22 m/s, 8° road-wheel angle,
    with 800 kg 0.5 m above the CG (a roof load)."""
    perturbation = Perturbation(added_mass=800.0, added_mass_position=(0.0, 0.0, 0.5))
    plant = MultibodyPlant(vehicle, perturbation, MultibodyOptions(max_sideslip_deg=90.0))
    plant.reset(Pose(0.0, 0.0, 0.0), 22.0)
    travel = []
    for k in range(400):
        state = plant.step(math.radians(8.0) * min(1.0, max(0.0, (0.01 * k - 0.5) / 0.2)), 0.01)
        travel.append([state.extra[key] for key in TRAVEL_KEYS])
    return float(np.max(travel)), float(np.min(travel))


def test_the_stops_hold_the_wheels_in_a_hard_turn(tmp_path: Path) -> None:
    """Without stops (their travel set out of reach) the outer front wheel goes 199 mm up
    (234 mm with the simple Magic Formula), past the crushed stop (150 mm); with them it
    stays on its bump stop, within its 30 mm crush."""
    free = VehicleFile(vehicle_file(tmp_path, bump_travel_m=5.0, rebound_travel_m=5.0))
    assert _hard_turn(free)[0] > 0.18
    highest, lowest = _hard_turn(VehicleFile())
    assert 0.12 < highest < 0.15 and lowest > -0.10


# --- bad values of the new tables ----------------------------------------------------------

@pytest.mark.parametrize(("old", "new", "message"), [
    ("front_share = 0.70", "front_share = 1.5", "brake.front_share: Input should be less"),
    ("drag_coefficient = 0.30", "drag_coefficient = -0.3",
     "resistance.drag_coefficient: Input should be greater than or equal to 0"),
    ("air_density_kg_m3 = 1.225", "air_density_kg_m3 = nan",
     "resistance.air_density_kg_m3: must be a finite number"),
    ("frontal_area_m2 = 2.2", "frontal_area_m2 = 2.2\ncentre_of_pressure_m = [0.0, 0.5]",
     "resistance.centre_of_pressure_m"),
    ("stop_crush_m = 0.03", "stop_crush_m = 0", "suspension.stop_crush_m: Input should be"),
    ("frontal_area_m2 = 2.2", "frontal_area_m2 = 2.2\nlift_coefficient = 0.1",
     "resistance.lift_coefficient: unknown key"),
])
def test_bad_values_of_the_new_tables_are_one_line(cli, tmp_path, old, new, message):
    assert old in GOOD_VEHICLE
    path = tmp_path / "vehicle.toml"
    path.write_text(GOOD_VEHICLE.replace(old, new))
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "multibody",
                             "--set", f'vehicle_file="{path}"', "--out", str(out)),
                         f"{path.name}: {message}", out)


def test_a_vehicle_file_without_the_brake_table_is_one_line(cli, tmp_path):
    path = tmp_path / "old.toml"
    table = "[brake]\nmax_brake_torque_n_m = 6000.0\nfront_share = 0.70\n"
    assert table in GOOD_VEHICLE
    path.write_text(GOOD_VEHICLE.replace(table, ""))
    out = tmp_path / "out"
    assert_clean_failure(cli("run", "lane_change", "-c", "cubic", "--plant", "single_track",
                             "--set", f'vehicle_file="{path}"', "--out", str(out)),
                         "old.toml: brake: required key is missing", out)


def test_the_centre_of_pressure_is_where_the_vehicle_file_puts_it(tmp_path):
    """``centre_of_pressure_m = [x, y, z]`` (a TOML array) places the drag's site there."""
    path = tmp_path / "vehicle.toml"
    path.write_text(GOOD_VEHICLE.replace("frontal_area_m2 = 2.2", "frontal_area_m2 = 2.2\n"
                                         "centre_of_pressure_m = [-1.0, 0.0, 0.5]"))
    model = build_model(VehicleFile(path))
    site = model.site(resistance.SITE_NAME)
    assert model.site_bodyid[site.id] == model.body("chassis").id
    assert list(model.site_pos[site.id]) == [-1.0, 0.0, 0.5]
