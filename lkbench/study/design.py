"""Design report and Fig. 6 of the H∞ controllers (``lkbench design CONTROLLER``).

The report is a JSON-ready dict: the design problem (measurement-noise amplitudes, the
proposed design's offset emphasis), γ_opt and γ used with the back-off (units of the
weighted closed loop from the curvature ρ [1/m] and the measurement noise to the
performance outputs), a frequency-wise lower bound on the paper's γ_opt (ρ alone) and the
frequency where it peaks, the independently computed closed-loop H∞ norm (SLICOT AB13DD)
of the design plant and of the paper's plant (ρ to the paper's weighted outputs), the peak
of a frequency sweep of the design loop with its frequency, controller order, poles
[rad/s], stability and gain |K(jω)| (the largest singular value: the proposed controller
has two inputs), the modes residualised above the Nyquist frequency and removed below the
slow floor, closed-loop stability and poles [rad/s], the slowest mode of the vehicle's
loop (lane model and controller, without the weights), the sampled-data loop at the
control rate, CPU times [s], and the steady-state response to a constant curvature on the
linear lane model (y_cg and ψ_e per unit curvature, [m^2] and [m]).

Fig. 6 is the magnitude of the closed-loop responses from ρ to the look-down offset
y_cg and to the look-ahead yaw error ψ_e on the linear lane model
(``plants.lane_model``), for both H∞ controllers and the linearised cubic-curve law
δ = 2 l (3 Y_e − L ψ_e) / L².
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import control as ct
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lkbench.control import hinf, lmi, plants
from lkbench.outputs import atomic_file
from lkbench.registry import ControllerContext, check_option_tables
from lkbench.scenario.config import Scenario
from lkbench.sim.loop import controller_context

_OUTPUTS = {"psi_e": 0, "y_cg": 1, "Y_e": 2, "beta_e": 3}
"""Rows of ``plants.lane_model``'s outputs."""
GAIN_FREQUENCIES = (0.1, 1.0, 10.0, 100.0)
"""ω [rad/s] at which the report gives |K(jω)|."""
SWEEP = np.logspace(-5, 4, 2701)
"""Frequency grid [rad/s] of the sweep that cross-checks the closed-loop H∞ norm."""


def scenario_context(scenario: Scenario, name: str) -> ControllerContext:
    """The design inputs of controller ``name`` in ``scenario`` (as the closed loop uses them)."""
    check_option_tables(scenario)
    return controller_context(scenario, name)


def design_report(name: str, context: ControllerContext) -> dict[str, Any]:
    """Design ``name`` (an H∞ controller) for ``context`` and describe the result."""
    spec = hinf.design_spec(name, context)
    result = hinf.design(spec)
    closed = _lane_closed_loop(context, result.controller, _measured(spec))
    steady_y_cg, steady_psi_e = np.real(ct.dcgain(closed)).ravel()
    peak, peak_frequency = sweep_peak(spec.plant(), result.controller)
    paper = spec.paper_plant()
    bound = lmi.frequencywise_lower_bound(paper, SWEEP)
    paper_loop = paper.system.lft(result.controller, nu=paper.ncon, ny=paper.nmeas)
    vehicle_loop = np.linalg.eigvals(closed.A)
    return {
        "controller": name,
        "speed_m_s": context.speed,
        "preview_distance_m": context.preview_distance,
        "control_dt_s": context.control_dt,
        "offset_point": spec.offset_point if name == hinf.PROPOSED else None,
        "offset_emphasis": spec.offset_emphasis if name == hinf.PROPOSED else None,
        "noise_amplitudes": spec.noise_amplitudes(),
        "backoff": result.backoff,
        "backoff_requested": spec.backoff,
        "gamma_opt": result.gamma_opt,
        "gamma": result.gamma,
        "paper_gamma_lower_bound": float(bound.max()),
        "paper_gamma_lower_bound_frequency_rad_s": float(SWEEP[int(np.argmax(bound))]),
        "closed_loop_hinf_norm": result.closed_loop_hinf_norm,
        "paper_closed_loop_hinf_norm": float(ct.norm(paper_loop, p="inf")),
        "closed_loop_sweep_peak": peak,
        "closed_loop_peak_frequency_rad_s": peak_frequency,
        "controller_order": int(result.controller.nstates),
        "controller_strictly_proper": result.strictly_proper,
        "allow_unstable_controller": spec.allow_unstable_controller,
        "controller_stable": result.controller_stable,
        "controller_poles": _pairs(result.controller_poles),
        "residualised_modes": _pairs(result.residualised_modes),
        "removed_slow_modes": _pairs(result.removed_slow_modes),
        "controller_gain": {
            "omega_rad_s": list(GAIN_FREQUENCIES),
            "sigma_max": controller_gains(result.controller, GAIN_FREQUENCIES),
            "note": "largest singular value of K(jω) (the proposed K has two inputs)",
        },
        "closed_loop_stable": result.closed_loop_stable,
        "closed_loop_poles": _pairs(result.closed_loop_poles),
        "vehicle_loop_slowest_mode_rad_s": float(np.min(np.abs(vehicle_loop))),
        "sampled_loop_stable": result.sampled_loop_stable,
        "sampled_loop_spectral_radius": result.sampled_loop_radius,
        "solve_time_s": float(sum(result.timings.values())),
        "timings_s": dict(result.timings),
        "steady_y_cg_per_curvature_m2": float(steady_y_cg),
        "steady_psi_e_per_curvature_m": float(steady_psi_e),
    }


def controller_gains(controller: ct.StateSpace, omegas: tuple[float, ...]) -> list[float]:
    """Largest singular value of K(jω) at each ω [rad/s]."""
    return [
        float(np.linalg.svd(np.atleast_2d(controller(1j * w)), compute_uv=False)[0])
        for w in omegas
    ]


def sweep_peak(plant: plants.GeneralizedPlant, controller: ct.StateSpace) -> tuple[float, float]:
    """Peak over ``SWEEP`` of the largest singular value of F_l(P, K)(jω), and its ω [rad/s]."""
    closed = plant.system.lft(controller, nu=plant.ncon, ny=plant.nmeas)
    response = np.asarray(closed(1j * SWEEP)).reshape(closed.noutputs, closed.ninputs, -1)
    sigma = np.linalg.svd(np.moveaxis(response, -1, 0), compute_uv=False)[:, 0]
    k = int(np.argmax(sigma))
    return float(sigma[k]), float(SWEEP[k])


def _pairs(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def cubic_linearised(context: ControllerContext) -> ct.StateSpace:
    """Linearised cubic-curve law on [ψ_e, Y_e]: δ = 2l(3Y_e − Lψ_e)/L² (from Eq. 18)."""
    l_wb, length = context.vehicle.wheelbase, context.preview_distance
    return ct.ss([], [], [], [[-2 * l_wb / length, 6 * l_wb / length**2]])


def curvature_responses(context: ControllerContext) -> dict[str, ct.StateSpace]:
    """Closed loops ρ -> [y_cg, ψ_e] of the two H∞ designs and the linearised cubic law."""
    loops = {}
    for name in (hinf.PROPOSED, hinf.HEADING):
        spec = hinf.design_spec(name, context)
        loops[name] = _lane_closed_loop(context, hinf.design(spec).controller, _measured(spec))
    loops["cubic (linearised)"] = _lane_closed_loop(
        context, cubic_linearised(context), ["psi_e", "Y_e"]
    )
    return loops


def write_bode_figure(context: ControllerContext, path: Path) -> Path:
    """Fig. 6: |ρ -> y_cg| and |ρ -> ψ_e| of the three closed loops; PNG at ``path``."""
    omega = np.logspace(-3, 2, 400)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for label, loop in curvature_responses(context).items():
        response = loop(1j * omega)
        axes[0].loglog(omega, np.abs(response[0, 0]), label=label)
        axes[1].loglog(omega, np.abs(response[1, 0]), label=label)
    axes[0].set_ylabel("|y_cg / ρ| [m²]")
    axes[1].set_ylabel("|ψ_e / ρ| [m]")
    axes[1].set_xlabel("ω [rad/s]")
    axes[0].set_title(
        f"Closed loop from lane curvature, u = {context.speed:g} m/s, "
        f"L = {context.preview_distance:g} m"
    )
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    with atomic_file(path) as staging:
        fig.savefig(staging, dpi=120)
    plt.close(fig)
    return path


def _measured(spec: hinf.DesignSpec) -> list[str]:
    if spec.controller == hinf.HEADING:
        return ["beta_e"]
    return ["psi_e", "Y_e" if spec.offset_point == "preview" else "y_cg"]


def _lane_closed_loop(
    context: ControllerContext, controller: ct.StateSpace, measured: list[str]
) -> ct.StateSpace:
    """ρ -> [y_cg, ψ_e] on ``plants.lane_model`` with δ = K (measured signals)."""
    model = plants.lane_model(context.vehicle, context.speed, context.preview_distance)
    shown = [_OUTPUTS["y_cg"], _OUTPUTS["psi_e"]]
    rows = shown + [_OUTPUTS[name] for name in measured]
    open_loop = ct.ss(model.A, model.B, model.C[rows], model.D[rows])
    return open_loop.lft(controller, nu=1, ny=len(measured))
