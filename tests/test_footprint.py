"""The vehicle's plan-view footprint against the subsystem files' numbers and a synthetic
model."""

import math

import mujoco
import pytest

from lkbench.vehicle.footprint import load_footprint, vehicle_footprint
from lkbench.vehicle.mjcf import build_model, lumped_inertia
from lkbench.vehicle.params import DEFAULT_VEHICLE_FILE, Perturbation
from lkbench.vehicle.vehicle_file import VehicleFile


def test_sedan_footprint_is_the_body_box_or_the_wheel_outer_faces():
    """From the subsystem files: the chassis box, the wheel centres of the left hardpoints
    and their mirror images, the .tir's radius and the wheels' drawn width."""
    vehicle = VehicleFile(DEFAULT_VEHICLE_FILE)
    data = vehicle.subsystems
    (bx, by, _), (hx, hy, _) = data.chassis.box.centre_m, data.chassis.box.half_size_m
    radius = vehicle.tir.unloaded_radius
    axles = (data.front_suspension, data.rear_suspension)
    wheels = [(a.hardpoints.wheel_centre[0], side * a.hardpoints.wheel_centre[1],
               a.wheel.width_m / 2.0) for a in axles for side in (1, -1)]
    left = max(by + hy, *(y + half for _, y, half in wheels))
    right = min(by - hy, *(y - half for _, y, half in wheels))
    front = max(bx + hx, *(x + radius for x, _, _ in wheels))
    rear = min(bx - hx, *(x - radius for x, _, _ in wheels))
    fp = load_footprint()
    assert fp.width == pytest.approx(left - right, abs=1e-9)
    assert fp.width == pytest.approx(1.78, abs=1e-9)  # the wheels stick out past the body
    assert fp.length == pytest.approx(front - rear, abs=1e-9)
    # every edge relative to the CG of the compiled model
    cg = lumped_inertia(build_model(VehicleFile(DEFAULT_VEHICLE_FILE))).cg
    assert (fp.front, fp.rear) == pytest.approx((front - cg[0], rear - cg[0]), abs=1e-9)
    assert (fp.left, fp.right) == pytest.approx((left - cg[1], right - cg[1]), abs=1e-9)


def test_an_added_mass_moves_the_cg_not_the_outline():
    nominal = load_footprint()
    heavy = load_footprint(DEFAULT_VEHICLE_FILE, Perturbation(300.0, (-1.0, 0.0, 0.0)))
    assert heavy.length == pytest.approx(nominal.length)
    assert heavy.width == pytest.approx(nominal.width)
    assert heavy.front > nominal.front  # the CG moved rearwards


SYNTHETIC = """
<mujoco>
  <worldbody>
    <geom type="plane" size="50 50 0.1"/>
    <body name="chassis">
      <freejoint/>
      <inertial pos="0.5 0 0.5" mass="1000" diaginertia="1 1 1"/>
      <geom type="box" pos="0.2 0 0.7" euler="0 0 30" size="2 0.8 0.3"/>
      {wheels}
    </body>
  </worldbody>
</mujoco>
"""
WHEEL = """<body name="{name}" pos="{x} {y} 0.3">
        <inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>
        <geom type="cylinder" size="0.3 0.1" zaxis="0 1 0"/></body>"""


def test_footprint_of_a_yawed_box_and_wheels_matches_the_closed_form():
    places = {"wheel_fl": (1.3, 1.7), "wheel_fr": (1.3, -1.7),
              "wheel_rl": (-1.3, 1.7), "wheel_rr": (-1.3, -1.7)}
    wheels = "".join(WHEEL.format(name=n, x=x, y=y) for n, (x, y) in places.items())
    model = mujoco.MjModel.from_xml_string(SYNTHETIC.format(wheels=wheels))
    fp = vehicle_footprint(model)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    half_x = 2 * c + 0.8 * s  # the yawed box's plan-view half extents
    cg_x = 1000 * 0.5 / 1040  # the wheels' masses sit symmetrically about x = 0
    assert fp.front == pytest.approx(0.2 + half_x - cg_x, abs=1e-9)
    assert fp.rear == pytest.approx(0.2 - half_x - cg_x, abs=1e-9)
    assert 2 * s + 0.8 * c < 1.7 + 0.1  # so the wheel faces set the width
    assert (fp.left, fp.right) == pytest.approx((1.8, -1.8), abs=1e-9)
