"""The H∞ designs depend continuously on their inputs.

With the SDP reconstruction, a relative change of 7e-9 in the front cornering stiffness C_f
switched the controller to another of the many at that level: |K(jω)| moved by up to 170 %
and the lane change's a_y max from 3.71 to 5.71 m/s² (docs/control.md). The central
controller of the Riccati route is a smooth function of the plant: here C_f, W_ye and the
speed are perturbed by 7e-9 ... 1e-4 (relative); the controller's gain over a frequency
grid and the lane change's metrics must move by at most a few times the perturbation plus
the round-off floor (measured: at most 4e-8 on |K|).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import lkbench.sim.loop as loop
from lkbench.control import hinf, weights
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup
from lkbench.sim.runner import run_one
from lkbench.study.design import controller_gains

OMEGAS = tuple(np.logspace(-2, 2, 9))
"""Frequencies [rad/s] at which |K(jω)| is compared (largest singular value)."""
METRICS = ("delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s", "a_y_max_m_s2")
GAIN_FLOOR = 1e-6
"""Relative change of |K(jω)| that round-off alone can cause (γ_opt's bisection stops at a
relative width of 1e-10; measured ≤ 4e-8 for 1e-9 and another BLAS kernel)."""
METRIC_FLOOR = 1e-6
"""Relative change of a lane-change metric that round-off alone can cause."""
LIPSCHITZ = 10.0
"""Allowed amplification of the relative perturbation."""


pytestmark = pytest.mark.usefixtures("fresh_designs")


def perturb(monkeypatch: pytest.MonkeyPatch, parameter: str, rel: float) -> list[str]:
    """Perturb one design input by ``rel``; return scenario overrides (speed)."""
    if parameter == "C_f":
        nominal = loop.load_vehicle_params

        def vehicle(path=None):
            params = nominal(path)
            stiffness = params.cornering_stiffness_front * (1.0 + rel)
            return dataclasses.replace(params, cornering_stiffness_front=stiffness)

        monkeypatch.setattr(loop, "load_vehicle_params", vehicle)
    elif parameter == "W_ye":
        nominal_weight = weights.paper_offset_weight
        monkeypatch.setattr(weights, "paper_offset_weight", lambda: (1.0 + rel) * nominal_weight())
    elif parameter == "speed":
        speed = load_scenario("lane_change").spec.speed_m_s
        return [f"speed_m_s={speed * (1.0 + rel)!r}"]
    return []


def gains(overrides: list[str]) -> np.ndarray:
    scenario = load_scenario("lane_change", overrides)
    spec = hinf.design_spec(hinf.PROPOSED, loop.controller_context(scenario, hinf.PROPOSED))
    return np.array(controller_gains(hinf.design(spec).controller, OMEGAS))


def metrics(overrides: list[str]) -> np.ndarray:
    result = run_one(load_scenario("lane_change", overrides),
                     RunSetup("single_track", hinf.PROPOSED, 0))
    return np.array([float(result.metrics[name]) for name in METRICS])


@pytest.fixture(scope="module")
def nominal_gains() -> np.ndarray:
    hinf.clear_design_caches()
    return gains([])


@pytest.fixture(scope="module")
def nominal_metrics() -> np.ndarray:
    """The unperturbed lane change's metrics, run once for the three perturbations."""
    hinf.clear_design_caches()
    return metrics([])


@pytest.mark.parametrize("rel", [1e-8, 1e-6, 1e-4])
@pytest.mark.parametrize("parameter", ["C_f", "W_ye", "speed"])
def test_controller_gain_is_continuous_in_the_design_inputs(
    monkeypatch, nominal_gains, parameter, rel
):
    moved = gains(perturb(monkeypatch, parameter, rel))
    change = np.abs(moved / nominal_gains - 1.0)
    assert np.max(change) <= LIPSCHITZ * rel + GAIN_FLOOR, dict(zip(OMEGAS, change, strict=True))


@pytest.mark.parametrize("rel", [7e-9, 1e-6, 1e-4])
def test_lane_change_metrics_are_continuous_in_the_front_cornering_stiffness(
    monkeypatch, nominal_metrics, rel
):
    """The reported case: C_f = 52000 (1 + 7e-9) moved a_y max by 50 % (single-track)."""
    moved = metrics(perturb(monkeypatch, "C_f", rel))
    change = np.abs(moved / nominal_metrics - 1.0)
    assert np.max(change) <= LIPSCHITZ * rel + METRIC_FLOOR, dict(zip(METRICS, change, strict=True))


def test_controller_gain_is_continuous_across_a_power_of_two_balancing_step(monkeypatch):
    """LAPACK's balancing factor of the W_ye weight state jumps from 1 to 8 between
    W_ye x 1.04 and x 1.045; the SDP construction's coordinates did (a_y max jumped 5 %),
    the designs' must not."""
    nominal_weight = weights.paper_offset_weight
    responses = []
    for factor in (1.04, 1.045):
        monkeypatch.setattr(weights, "paper_offset_weight", lambda f=factor: f * nominal_weight())
        hinf.clear_design_caches()
        responses.append(gains([]))
    change = np.abs(responses[1] / responses[0] - 1.0)
    bound = LIPSCHITZ * 0.005 / 1.04 + GAIN_FLOOR
    assert np.max(change) <= bound, dict(zip(OMEGAS, change, strict=True))
