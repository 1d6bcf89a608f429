"""The designs' synthesis: the central H∞ controller, its reduction and its verification."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from lkbench.control import plants, riccati, synthesis
from lkbench.control.blocks import SynthesisError
from lkbench.control.plants import GeneralizedPlant
from lkbench.study import design
from lkbench.vehicle.params import load_vehicle_params

SPEED = 22.0
PREVIEW = 54.0
DT = 0.01
NOISE = {2: [np.radians(1.0), 0.01], 1: [np.radians(1.0)]}

pytestmark = pytest.mark.xdist_group("hinf_synthesis")


@pytest.fixture(scope="module", params=["proposed", "heading"])
def lane_plant(request) -> GeneralizedPlant:
    vehicle = load_vehicle_params()
    if request.param == "proposed":
        base = plants.proposed_plant(vehicle, SPEED, PREVIEW, offset_emphasis=34.0)
    else:
        base = plants.heading_plant(vehicle, SPEED, PREVIEW)
    return plants.with_measurement_noise(base, NOISE[base.nmeas])


@pytest.fixture(scope="module")
def lane_design(lane_plant) -> synthesis.SynthesisResult:
    floor = 0.05 if lane_plant.nmeas == 2 else None
    return synthesis.synthesize(lane_plant, synthesis.SynthesisOptions(slow_mode_floor=floor), DT)


def test_gamma_opt_is_the_boundary_of_achievability(lane_plant, lane_design):
    gamma_opt = lane_design.gamma_opt
    assert riccati.achievable(lane_plant, gamma_opt * (1 + 1e-8))
    assert not riccati.achievable(lane_plant, gamma_opt * (1 - 1e-6))


def test_central_controller_meets_its_level(lane_plant, lane_design):
    """Before any reduction: stable loop, norm below γ (AB13DD and a frequency sweep)."""
    central = riccati.central_controller(lane_plant, lane_design.gamma)
    closed = lane_plant.system.lft(central, nu=1, ny=lane_plant.nmeas)
    assert np.all(np.linalg.eigvals(closed.A).real < 0)
    assert ct.norm(closed, p="inf") < lane_design.gamma
    peak, _ = design.sweep_peak(lane_plant, central)
    assert peak < lane_design.gamma


def test_lane_controller_is_verified(lane_plant, lane_design):
    """The proposed design takes the first fallback: removing its near-integrators leaves
    a steady y_e that costs 1.5 % of the norm at DC, above 1.05 γ_opt."""
    result = lane_design
    assert result.closed_loop_stable and result.controller_stable
    assert result.backoff == (0.1 if lane_plant.nmeas == 2 else 0.05)
    assert result.gamma == pytest.approx(result.gamma_opt * (1 + result.backoff))
    norm = ct.norm(lane_plant.system.lft(result.controller, nu=1, ny=lane_plant.nmeas), p="inf")
    assert norm <= result.gamma
    assert result.closed_loop_hinf_norm == pytest.approx(norm, rel=1e-6)


def test_controller_modes_lie_between_the_floors(lane_plant, lane_design):
    """Nothing above the Nyquist frequency (residualised); the proposed design keeps no
    mode below 0.05 rad/s (the weights' near-integrators are removed)."""
    poles = np.linalg.eigvals(lane_design.controller.A)
    assert np.all(np.abs(poles) <= np.pi / DT)
    if lane_plant.nmeas == 2:
        assert np.all(np.abs(poles) >= 0.05)
        assert len(lane_design.removed_slow_modes) == 2
        assert np.all(np.abs(lane_design.removed_slow_modes) < 0.01)
        assert len(lane_design.residualised_modes) == 1


def test_lane_sampled_loop_is_stable(lane_plant, lane_design):
    """Recomputed here: plant ZOH at DT, controller Tustin, u = K y."""
    sys, ny = lane_plant.system, lane_plant.nmeas
    p22 = ct.c2d(ct.ss(sys.A, sys.B[:, -1:], sys.C[-ny:], sys.D[-ny:, -1:]), DT, "zoh")
    k_d = ct.c2d(lane_design.controller, DT, "tustin")
    d_k = np.atleast_2d(k_d.D)
    # u = D_k y + C_k x_k, y = C x (D22 = 0)
    a_loop = np.block([
        [p22.A + p22.B @ d_k @ p22.C, p22.B @ k_d.C],
        [k_d.B @ p22.C, k_d.A],
    ])  # fmt: skip
    radius = np.max(np.abs(np.linalg.eigvals(a_loop)))
    assert radius < 1.0
    assert lane_design.sampled_loop_radius == pytest.approx(radius, abs=1e-9)


def test_reduction_keeps_what_it_does_not_remove():
    """A block-diagonal test system: residualising the fast mode keeps the DC gain, the
    slow mode's removal drops exactly its own term, the balanced form the transfer."""
    poles, residues = [-1e4, -2.0, -0.001], [5e3, 3.0, 1e-5]
    full = ct.ss(np.diag(poles), np.ones((3, 1)), np.array([residues]), [[0.0]])
    kept, fast, slow = synthesis.reduced(full, nyquist=314.0, slow_floor=0.05)
    assert fast == pytest.approx([-1e4]) and slow == pytest.approx([-0.001])
    assert kept.nstates == 1
    expected = ct.ss([[-2.0]], [[1.0]], [[3.0]], [[5e3 / 1e4]])
    for w in (0.0, 0.3, 3.0, 30.0):
        assert complex(kept(1j * w)) == pytest.approx(complex(expected(1j * w)), rel=1e-10)


def test_balanced_realization_is_balanced_and_equivalent(lane_design):
    k = lane_design.controller
    wc = ct.gram(k, "c")
    wo = ct.gram(k, "o")
    assert np.allclose(wc, wo, rtol=1e-6, atol=1e-9 * np.abs(wc).max())
    assert np.allclose(wc, np.diag(np.diag(wc)), atol=1e-9 * np.abs(wc).max())


def test_singular_plant_is_refused_with_the_remedy(lane_plant):
    vehicle = load_vehicle_params()
    with pytest.raises(SynthesisError, match="measurement-noise channel"):
        synthesis.synthesize(plants.heading_plant(vehicle, SPEED, PREVIEW))


def test_unstabilisable_plant_is_refused():
    # mode at s = +1 that u cannot move
    plant = ct.ss(
        [[1.0, 0.0], [0.0, -1.0]],
        [[1.0, 0.0], [0.0, 1.0]],
        [[1.0, 1.0], [1.0, 1.0]],
        [[0.0, 1.0], [1.0, 0.0]],
    )
    with pytest.raises(SynthesisError, match="unstabilisable"):
        synthesis.synthesize(GeneralizedPlant(plant, nmeas=1, ncon=1))


def test_wrong_dimensions_are_refused():
    plant = plants.proposed_plant(load_vehicle_params(), SPEED, PREVIEW)
    with pytest.raises(SynthesisError, match="dimensions"):
        synthesis.synthesize(GeneralizedPlant(plant.system, nmeas=5, ncon=1))


def test_unachievable_level_is_reported(lane_plant, lane_design):
    with pytest.raises(SynthesisError, match="infeasible"):
        riccati.central_controller(lane_plant, lane_design.gamma_opt * 0.99)


def test_unverified_controller_is_refused(lane_plant, lane_design):
    plant, result, opts = lane_plant, lane_design, synthesis.SynthesisOptions()
    with pytest.raises(SynthesisError, match="closed-loop norm"):
        synthesis.verify(plant, result.controller, result.gamma / 2, opts, None)
    destabilising = ct.ss([], [], [], -10.0 * np.ones((1, plant.nmeas)))  # steers away
    with pytest.raises(SynthesisError, match="closed-loop stability"):
        synthesis.verify(plant, destabilising, result.gamma, opts, None)
    with pytest.raises(SynthesisError, match="sampled-data stability"):
        synthesis.verify(plant, result.controller, result.gamma, opts, 5.0)


def test_a_failed_design_names_the_backoffs_and_options(lane_plant):
    """A norm bound no controller meets: no back-off helps; the error says which were tried."""
    opts = synthesis.SynthesisOptions(backoffs=(0.05, 0.1), tolerance=-0.99)
    with pytest.raises(SynthesisError, match=r"back-offs tried: 0.05, 0.1; options: backoff"):
        synthesis.synthesize(lane_plant, opts)


def test_unstable_controller_is_refused_unless_allowed():
    """An unstable controller that stabilises the loop: the plant 1/(s - 1) in the
    error-feedback form of ``augw`` with K = 3 (s + 2)/(s - 0.5) (closed loop
    s^2 + 1.5 s + 6.5, stable)."""
    g = ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])
    plant = GeneralizedPlant(ct.augw(g, ct.tf(1, 1), ct.tf(1, 1)), nmeas=1, ncon=1)
    k = ct.ss(ct.tf([3.0, 6.0], [1.0, -0.5]))
    closed = plant.system.lft(k, nu=1, ny=1)
    gamma = 2 * ct.norm(closed, p="inf")
    with pytest.raises(SynthesisError, match="controller stability"):
        synthesis.verify(plant, k, gamma, synthesis.SynthesisOptions(), None)
    allowed = synthesis.verify(
        plant, k, gamma, synthesis.SynthesisOptions(allow_unstable_controller=True), None)
    assert np.max(allowed.controller_poles.real) == pytest.approx(0.5)
