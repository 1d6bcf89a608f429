"""Cross-checks of γ_opt: the paper's LMIs (Eqs. 12-14), SLICOT's Riccati γ-iteration and
the central-controller route of the designs (``riccati``)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from slycot import sb10ad
from slycot.exceptions import SlycotError

from lkbench.control import lmi, plants, riccati
from lkbench.control.blocks import balanced, partition
from lkbench.control.plants import GeneralizedPlant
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
    part = balanced(partition(plant))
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
    regularised = plants.with_measurement_noise(lane_plant, [eps] * lane_plant.nmeas)
    gamma_lmi = lmi.gamma_optimal(regularised)
    gamma_ric = riccati_gamma(regularised, gamma_lmi)
    assert gamma_lmi == pytest.approx(gamma_ric, rel=1e-2)
    # the bisection of the designs: a third method, at least as low as both (SB10AD and
    # Clarabel stop high) and within their accuracy
    gamma_bisection = riccati.gamma_optimal(regularised)
    assert gamma_bisection <= min(gamma_lmi, gamma_ric) * (1 + 1e-6)
    assert gamma_bisection == pytest.approx(gamma_ric, rel=1e-2)


def test_singular_lmi_gamma_is_the_regularised_limit(lane_plant):
    """D21 = 0: the LMI optimum is the ε -> 0 limit of the regularised Riccati optimum."""
    gamma_lmi = lmi.gamma_optimal(lane_plant)
    regularised = plants.with_measurement_noise(lane_plant, [1e-4] * lane_plant.nmeas)
    assert gamma_lmi == pytest.approx(riccati_gamma(regularised, gamma_lmi), rel=1e-2)


def test_frequencywise_bound_is_below_gamma_opt_and_shows_where_it_is_pinned(lane_plant):
    """The proposed optimum is pinned at DC (steady cornering forces ψ_e), the heading one
    is not: its bound peaks near 1 rad/s and is small at DC."""
    omegas = np.logspace(-5, 3, 801)
    bound = lmi.frequencywise_lower_bound(lane_plant, omegas)
    gamma_opt = lmi.gamma_optimal(lane_plant)
    assert bound.max() <= gamma_opt * (1 + 1e-6)
    if lane_plant.nmeas == 2:  # proposed
        assert bound[0] == pytest.approx(gamma_opt, rel=1e-3)
    else:
        assert 0.5 < omegas[np.argmax(bound)] < 3.0
        assert bound[0] < 0.05 * gamma_opt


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
    """The book's γ = 1.37 by the LMIs and by SLICOT (D11 != 0: not the designs' route)."""
    plant = skogestad_mixed_sensitivity()
    gamma_opt = lmi.gamma_optimal(plant)
    assert gamma_opt == pytest.approx(1.37, rel=5e-3)
    assert gamma_opt == pytest.approx(riccati_gamma(plant, gamma_opt), rel=5e-3)


def test_solver_failure_is_reported():
    with pytest.raises(lmi.SynthesisError, match="solver"):
        lmi.gamma_optimal(skogestad_mixed_sensitivity(), lmi.LmiOptions(solver="GLPK"))


@pytest.mark.parametrize("speed", [5.0, 22.0])
def test_proposed_gamma_opt_is_the_dc_value_of_the_forced_yaw_error(vehicle, speed):
    """Steady cornering forces ψ_e/ρ = L + b − m a u²/(2 C_r l) whatever the controller,
    so γ_opt = W_ψe(0) |ψ_e/ρ| (at 5 m/s a stalled "optimal" solve gave 1.6x that)."""
    beta_per_rho = vehicle.b - vehicle.mass * vehicle.a * speed**2 / (
        2 * vehicle.cornering_stiffness_rear * vehicle.wheelbase)
    expected = 5e4 * abs(PREVIEW + beta_per_rho)
    plant = plants.proposed_plant(vehicle, speed, PREVIEW)
    assert lmi.gamma_optimal(plant) == pytest.approx(expected, rel=1e-3)
    # the design plant (noise channel, W_ye emphasised) is pinned at the same value
    noisy = plants.with_measurement_noise(
        plants.proposed_plant(vehicle, speed, PREVIEW, offset_emphasis=34.0), [0.0175, 0.01])
    assert riccati.gamma_optimal(noisy) == pytest.approx(expected, rel=1e-6)
