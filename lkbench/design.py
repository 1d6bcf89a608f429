"""Design report and Fig. 6 of the H∞ controllers (``lkbench design CONTROLLER``).

The report is a JSON-ready dict: γ_opt and γ used (units of the weighted closed loop
from the curvature ρ [1/m] to the performance outputs), the independently computed
closed-loop H∞ norm, controller order, closed-loop stability and poles [rad/s], solver
status and times [s], and the steady-state response to a constant curvature on the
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

from lkbench.config import Scenario
from lkbench.control import hinf, plants
from lkbench.registry import ControllerContext
from lkbench.sim import controller_context

_OUTPUTS = {"psi_e": 0, "y_cg": 1, "Y_e": 2, "beta_e": 3}
"""Rows of ``plants.lane_model``'s outputs."""


def scenario_context(scenario: Scenario, name: str) -> ControllerContext:
    """The design inputs of controller ``name`` in ``scenario`` (as the closed loop uses them)."""
    return controller_context(scenario, name)


def design_report(name: str, context: ControllerContext) -> dict[str, Any]:
    """Design ``name`` (an H∞ controller) for ``context`` and describe the result."""
    spec = hinf.design_spec(name, context)
    result = hinf.design(spec)
    closed = _lane_closed_loop(context, result.controller, _measured(spec))
    steady_y_cg, steady_psi_e = np.real(ct.dcgain(closed)).ravel()
    return {
        "controller": name,
        "speed_m_s": context.speed,
        "preview_distance_m": context.preview_distance,
        "backoff": spec.backoff,
        "offset_point": spec.offset_point if name == hinf.PROPOSED else None,
        "gamma_opt": result.gamma_opt,
        "gamma": result.gamma,
        "closed_loop_hinf_norm": result.closed_loop_hinf_norm,
        "controller_order": int(result.controller.nstates),
        "closed_loop_stable": result.closed_loop_stable,
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in result.closed_loop_poles],
        "solve_time_s": float(sum(result.timings.values())),
        "timings_s": dict(result.timings),
        "solver_status": dict(result.solver_status),
        "steady_y_cg_per_curvature_m2": float(steady_y_cg),
        "steady_psi_e_per_curvature_m": float(steady_psi_e),
    }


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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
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
