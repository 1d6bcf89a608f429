"""Cross-checks of the LMI H∞ synthesis against independent methods."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from slycot import sb10ad
from slycot.exceptions import SlycotError

from lkbench.control import lmi, plants
from lkbench.control.plants import GeneralizedPlant
from lkbench.study import design
from lkbench.vehicle.params import load_vehicle_params

SPEED = 22.0
PREVIEW = 10.0
DT = 0.01


# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("hinf_lmi")


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_params()


@pytest.fixture(scope="module", params=["proposed", "heading"])
def lane_plant(request, vehicle) -> GeneralizedPlant:
    if request.param == "proposed":
        return plants.proposed_plant(vehicle, SPEED, PREVIEW)
    return plants.heading_plant(vehicle, SPEED, PREVIEW)


def riccati_gamma(plant: GeneralizedPlant, gamma_hint: float) -> float:
    """Verified γ of the Riccati γ-iteration (SLICOT SB10AD, the routine behind
    python-control's ``hinfsyn``).

    ``hinfsyn`` starts SB10AD's iteration at γ = 1e100, which takes minutes on these
    stiff plants, so SB10AD is called directly, starting at a scaled γ of 10.
    Its result also depends on the scaling (X-Riccati condition ~1e-15 in bad ones,
    with a γ that its own controller does not achieve), so the plant is balanced and
    its performance outputs scaled so that the scaled γ is about 1, 0.1 or 0.01 given
    ``gamma_hint`` (scaling z multiplies γ exactly by the scale). Only runs whose γ
    equals the independently computed norm of their own closed loop (to 1e-4) count;
    the least γ of those is the reference.
    """
    part = lmi._balance(lmi._partition(plant))
    nz, ny, nu = part.c1.shape[0], plant.nmeas, plant.ncon
    b_all = np.hstack([part.b1, part.b2])
    c_all = np.vstack([part.c1, part.c2])
    verified = []
    for target in (1.0, 0.1, 0.01):
        scale = target / gamma_hint
        weights = np.diag([scale] * nz + [1.0] * ny)
        scaled = ct.ss(part.a, b_all, weights @ c_all, weights @ plant.system.D)
        n, m, p = scaled.nstates, scaled.ninputs, scaled.noutputs
        try:
            gamma, *controller = sb10ad(
                n, m, p, nu, ny, 10.0, scaled.A, scaled.B, scaled.C, scaled.D
            )[:5]
        except SlycotError:
            continue
        closed = scaled.lft(ct.ss(*controller), nu=nu, ny=ny)
        if np.all(closed.poles().real < 0) and ct.norm(closed, p="inf") == pytest.approx(
            gamma, rel=1e-4
        ):
            verified.append(gamma / scale)
    assert verified, "no scaling gave a self-consistent Riccati solution"
    return min(verified)


@pytest.mark.parametrize("eps", [1e-2, 1e-3, 1e-4])
def test_regularised_lmi_gamma_matches_riccati(lane_plant, eps):
    regularised = plants.with_measurement_noise(lane_plant, eps)
    gamma_lmi = lmi.gamma_optimal(regularised)
    gamma_ric = riccati_gamma(regularised, gamma_lmi)
    assert gamma_lmi == pytest.approx(gamma_ric, rel=1e-2)


def test_singular_lmi_gamma_is_the_regularised_limit(lane_plant):
    """D21 = 0: the LMI optimum is the ε -> 0 limit of the regularised Riccati optimum."""
    gamma_lmi = lmi.gamma_optimal(lane_plant)
    regularised = plants.with_measurement_noise(lane_plant, 1e-4)
    assert gamma_lmi == pytest.approx(riccati_gamma(regularised, gamma_lmi), rel=1e-2)


@pytest.fixture(scope="module")
def lane_design(lane_plant) -> lmi.SynthesisResult:
    return lmi.synthesize(lane_plant, sample_time=DT)


def test_lane_controller_is_verified(lane_plant, lane_design):
    result = lane_design
    assert result.closed_loop_stable
    assert result.gamma == pytest.approx(result.gamma_opt * 1.05)
    norm = ct.norm(lane_plant.system.lft(result.controller, nu=1, ny=lane_plant.nmeas), p="inf")
    assert norm <= result.gamma * (1 + 1e-3)
    assert result.closed_loop_hinf_norm == pytest.approx(norm, rel=1e-6)


def test_lane_controller_is_stable_strictly_proper_and_within_the_nyquist_disk(lane_design):
    poles = np.linalg.eigvals(lane_design.controller.A)
    assert lane_design.controller_stable and np.all(poles.real < 0)
    assert lane_design.strictly_proper and not np.any(lane_design.controller.D)
    assert np.all(np.abs(poles) <= np.pi / DT * (1 + 1e-6))


def test_lane_sampled_loop_is_stable(lane_plant, lane_design):
    """Recomputed here: plant ZOH at DT, controller Tustin, u = K y."""
    sys, ny = lane_plant.system, lane_plant.nmeas
    p22 = ct.c2d(ct.ss(sys.A, sys.B[:, -1:], sys.C[-ny:], sys.D[-ny:, -1:]), DT, "zoh")
    k_d = ct.c2d(lane_design.controller, DT, "tustin")
    a_loop = np.block([
        [p22.A + p22.B @ k_d.D @ p22.C, p22.B @ k_d.C],
        [k_d.B @ p22.C, k_d.A],
    ])  # fmt: skip
    radius = np.max(np.abs(np.linalg.eigvals(a_loop)))
    assert radius < 1.0
    assert lane_design.sampled_loop_stable
    assert lane_design.sampled_loop_radius == pytest.approx(radius, abs=1e-9)


def test_lane_norm_matches_a_frequency_sweep(lane_plant, lane_design):
    peak, _ = design.sweep_peak(lane_plant, lane_design.controller)
    assert lane_design.closed_loop_hinf_norm * (1 - 1e-3) <= peak
    assert peak <= lane_design.closed_loop_hinf_norm * (1 + 1e-6)


def test_frequencywise_bound_is_below_gamma_opt_and_shows_where_it_is_pinned(
    lane_plant, lane_design
):
    """The proposed optimum is pinned at DC (steady cornering forces ψ_e), the heading one
    is not: its bound peaks near 1 rad/s and is small at DC."""
    omegas = np.logspace(-5, 3, 801)
    bound = lmi.frequencywise_lower_bound(lane_plant, omegas)
    assert bound.max() <= lane_design.gamma_opt * (1 + 1e-6)
    if lane_plant.nmeas == 2:  # proposed
        assert bound[0] == pytest.approx(lane_design.gamma_opt, rel=1e-3)
    else:
        assert 0.5 < omegas[np.argmax(bound)] < 3.0
        assert bound[0] < 0.05 * lane_design.gamma_opt


def skogestad_mixed_sensitivity() -> GeneralizedPlant:
    """S/KS mixed-sensitivity problem of Skogestad & Postlethwaite.

    S. Skogestad, I. Postlethwaite, *Multivariable Feedback Control*, Wiley: the
    mixed-sensitivity design for the disturbance process G = 200/((10s+1)(0.05s+1)^2),
    w_P = (s/M + w_B)/(s + w_B A) with M = 1.5, w_B = 10, A = 1e-4, w_u = 1 (Example 2.11
    of the 1st ed., 1996; python-control's ``examples/robust_siso.py`` reproduces it).
    The book reports the optimal H∞ norm γ = 1.37.
    """
    s = ct.tf("s")
    g = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2
    w_p = (s / 1.5 + 10) / (s + 10 * 1e-4)
    return GeneralizedPlant(ct.augw(g, w_p, ct.tf(1, 1)), nmeas=1, ncon=1)


def test_textbook_gamma():
    """The reconstruction puts the S/KS controller's near-integrator (the weight's pole
    at -1e-3) just right of the origin; the option lets it through, reported unstable."""
    plant = skogestad_mixed_sensitivity()
    result = lmi.synthesize(plant, lmi.SynthesisOptions(allow_unstable_controller=True))
    assert result.gamma_opt == pytest.approx(1.37, rel=5e-3)
    assert result.gamma_opt == pytest.approx(riccati_gamma(plant, result.gamma_opt), rel=5e-3)
    assert result.closed_loop_stable
    assert result.closed_loop_hinf_norm <= result.gamma * (1 + 1e-3)
    poles = np.linalg.eigvals(result.controller.A)
    assert result.controller_stable == bool(np.all(poles.real < 0))


def test_unstabilisable_plant_is_refused():
    # mode at s = +1 that u cannot move
    plant = ct.ss(
        [[1.0, 0.0], [0.0, -1.0]],
        [[1.0, 0.0], [0.0, 1.0]],
        [[1.0, 1.0], [1.0, 1.0]],
        [[0.0, 1.0], [0.0, 0.0]],
    )
    with pytest.raises(lmi.SynthesisError, match="unstabilisable"):
        lmi.synthesize(GeneralizedPlant(plant, nmeas=1, ncon=1))


def test_wrong_dimensions_are_refused(vehicle):
    plant = plants.proposed_plant(vehicle, SPEED, PREVIEW)
    with pytest.raises(lmi.SynthesisError, match="dimensions"):
        lmi.synthesize(GeneralizedPlant(plant.system, nmeas=5, ncon=1))


def test_solver_failure_is_reported():
    plant = skogestad_mixed_sensitivity()
    with pytest.raises(lmi.SynthesisError, match="solver"):
        lmi.synthesize(plant, lmi.SynthesisOptions(solver="GLPK"))


def test_infeasible_gamma_is_reported():
    """Below γ_opt no controller exists."""
    part = lmi._balance(lmi._partition(skogestad_mixed_sensitivity()))
    with pytest.raises(lmi.SynthesisError, match="infeasible"):
        lmi._controller_matrices(part, 1.2, lmi.SynthesisOptions(), True, None, 1.0, {})


def test_unverified_controller_is_refused():
    plant = skogestad_mixed_sensitivity()
    opts = lmi.SynthesisOptions(allow_unstable_controller=True)
    result = lmi.synthesize(plant, opts)
    with pytest.raises(lmi.SynthesisError, match="closed-loop norm"):
        lmi._verify(plant, result.controller, result.gamma / 2, opts, None)
    destabilising = ct.ss([], [], [], [[10.0]])
    with pytest.raises(lmi.SynthesisError, match="closed-loop stability"):
        lmi._verify(plant, destabilising, result.gamma, opts, None)
    with pytest.raises(lmi.SynthesisError, match="sampled-data stability"):
        lmi._verify(plant, result.controller, result.gamma, opts, 0.5)


def test_unstable_controller_is_refused_unless_allowed():
    """An unstable controller that stabilises the loop: the plant 1/(s - 1) in the
    error-feedback form of ``augw`` with K = 3 (s + 2)/(s - 0.5) (closed loop
    s^2 + 1.5 s + 6.5, stable)."""
    g = ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])
    plant = GeneralizedPlant(ct.augw(g, ct.tf(1, 1), ct.tf(1, 1)), nmeas=1, ncon=1)
    k = ct.ss(ct.tf([3.0, 6.0], [1.0, -0.5]))
    closed = plant.system.lft(k, nu=1, ny=1)
    gamma = 2 * ct.norm(closed, p="inf")
    with pytest.raises(lmi.SynthesisError, match="controller stability"):
        lmi._verify(plant, k, gamma, lmi.SynthesisOptions(), None)
    allowed = lmi._verify(plant, k, gamma, lmi.SynthesisOptions(allow_unstable_controller=True),
                          None)
    assert np.max(allowed.controller_poles.real) == pytest.approx(0.5)


@pytest.mark.parametrize("speed", [5.0, 22.0])
def test_proposed_gamma_opt_is_the_dc_value_of_the_forced_yaw_error(vehicle, speed):
    """Steady cornering forces ψ_e/ρ = L + b − m a u²/(2 C_r l) whatever the controller,
    so γ_opt = W_ψe(0) |ψ_e/ρ| (at 5 m/s a stalled "optimal" solve gave 1.6x that)."""
    beta_per_rho = vehicle.b - vehicle.mass * vehicle.a * speed**2 / (
        2 * vehicle.cornering_stiffness_rear * vehicle.wheelbase)
    expected = 5e4 * abs(PREVIEW + beta_per_rho)
    gamma_opt = lmi.gamma_optimal(plants.proposed_plant(vehicle, speed, PREVIEW))
    assert gamma_opt == pytest.approx(expected, rel=1e-3)
