"""The H∞ optimum γ_opt by the LMIs of the paper (Eqs. 12-14, Gahinet & Apkarian 1994).

For a generalized plant P (``GeneralizedPlant``: inputs [w, u], outputs [z, y]) the
optimal level γ_opt is the least γ for which symmetric R, S exist with

    N_R' [[A R + R A', R C1', B1], [C1 R, -γI, D11], [B1', D11', -γI]] N_R < 0,
    N_S' [[A' S + S A, S B1, C1'], [B1' S, -γI, D11'], [C1, D11, -γI]] N_S < 0,
    [[R, I], [I, S]] >= 0,

N_R = diag(null[B2', D12'], I), N_S = diag(null[C2, D21], I) (Eq. 13 of the paper prints
B1'R where B1'S is meant). No rank condition on D12 or D21 is needed, so the singular
case D21 = 0 of the paper's plants is handled.

The designs themselves are built by ``lkbench.control.synthesis`` (the Riccati route, on
the plant with a measurement-noise channel): an SDP solution is one point of a flat face
of the optimum and moved with the BLAS kernel (docs/control.md). This module is the
independent second method: the LMI γ_opt of the same plant cross-checks the Riccati one
(tests/test_hinf_lmi.py), and the paper's singular problem can be solved as printed.

Numerics: states are rescaled by LAPACK's balancing (powers of 2) and the performance
outputs z by factors c = 1, 0.1, 0.01, ...; the γ-minimisation is solved at each and the
least γ is γ_opt (a solve at a bad scale fails or stalls high), checked against a
frequency-wise lower bound.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from lkbench.control.blocks import Partition, SynthesisError, coupling_square, partition

__all__ = ["LmiOptions", "SynthesisError", "frequencywise_lower_bound", "gamma_lower_bound",
           "gamma_optimal"]
from lkbench.control.plants import GeneralizedPlant


@dataclass(frozen=True)
class LmiOptions:
    """Settings of ``gamma_optimal``.

    ``solver``: cvxpy solver name. ``scale_decades``: number of output scales tried
    (1, 0.1, ...). ``margin`` [-]: strictness of the LMIs, relative to the scaled γ.
    """

    solver: str = "CLARABEL"
    scale_decades: int = 9
    margin: float = 1e-9


def gamma_optimal(plant: GeneralizedPlant, options: LmiOptions | None = None) -> float:
    """γ_opt of Eqs. (12)-(14), in the plant's own units."""
    opts = options or LmiOptions()
    ladder = _gamma_ladder(_power_of_two_balanced(partition(plant)), opts)
    return _gamma_opt(ladder, gamma_lower_bound(plant))


def _power_of_two_balanced(part: Partition) -> Partition:
    """``part`` balanced by LAPACK's powers of 2 (γ does not depend on the coordinates;
    with real factors Clarabel stalled 12 % high on the heading plant)."""
    _, (scaling, _) = sla.matrix_balance(coupling_square(part), permute=False, separate=True)
    d = np.asarray(scaling, dtype=float)
    return part.with_state_scaling(d[:-1] / d[-1])


def _scale_outputs(part: Partition, scale: float) -> Partition:
    return replace(part, c1=scale * part.c1, d11=scale * part.d11, d12=scale * part.d12)


@dataclass(frozen=True)
class _GammaSolve:
    scale: float
    gamma: float
    """γ of the unscaled plant."""
    status: str


def _gamma_ladder(part: Partition, opts: LmiOptions) -> list[_GammaSolve]:
    """Minimise γ with the performance outputs scaled by c = 1, 1e-1, ..., 10^-(k-1).

    Each solve returns a (numerically) feasible point, so its γ is an upper bound on
    γ_opt up to solver tolerance; a badly scaled solve fails or stalls at a larger γ.
    Solves reported "optimal_inaccurate" can undershoot, so they rank after every
    "optimal" one. The solves are returned in that order (``_gamma_opt`` picks γ_opt).
    """
    solves = []
    for k in range(opts.scale_decades):
        scale = 10.0**-k
        gamma, status = _solve_gamma(_scale_outputs(part, scale), opts)
        if gamma is not None and gamma > 0.0:
            solves.append(_GammaSolve(scale, gamma / scale, status))
    if not solves:
        raise SynthesisError(
            "solver",
            f"{opts.solver} found no γ at any output scale 1 ... "
            f"1e-{opts.scale_decades - 1} (last status {status}); the LMIs may be "
            "infeasible or too badly scaled",
        )
    return sorted(solves, key=lambda solve: (solve.status != "optimal", solve.gamma))


def _gamma_opt(ladder: list[_GammaSolve], floor: float | None) -> float:
    """γ_opt from the ranked ladder and a lower bound ``floor`` (None: unknown).

    The first (best "optimal") solve, unless inaccurate solves lie within
    [floor, floor (1 + 1e-3)]: bracketed by a proven lower bound, the least of them is
    taken. This happens when the optimum is pinned at one frequency (the bound is then
    tight) and Clarabel reports the well-scaled solves inaccurate, while an "optimal"
    one at a bad scale stalls high (the proposed design at 5 m/s: 1.85e6 against the
    bound 1.0722e6).
    """
    if floor is not None:
        bracketed = [s.gamma for s in ladder if floor * (1 - 1e-6) <= s.gamma <= floor * (1 + 1e-3)]
        if bracketed and min(bracketed) < ladder[0].gamma:
            return min(bracketed)
    return ladder[0].gamma


BOUND_GRID = np.logspace(-6, 4, 1001)
"""Frequencies [rad/s] of ``gamma_lower_bound``."""


def gamma_lower_bound(plant: GeneralizedPlant) -> float | None:
    """max over ``BOUND_GRID`` of ``frequencywise_lower_bound`` (None if it does not apply).

    Near ω = 0 the integrators of the lane models make P11 and P12 huge and nearly
    parallel, so the residual can come out spuriously high there (cancellation): the
    value can only overstate the bound, which withholds a bracket in ``_gamma_opt``
    but never grants a wrong one.
    """
    if plant.system.ninputs - plant.ncon != 1 or plant.ncon != 1:
        return None
    return float(np.max(frequencywise_lower_bound(plant, BOUND_GRID)))


def frequencywise_lower_bound(plant: GeneralizedPlant, omegas: np.ndarray) -> np.ndarray:
    """min over K(jω) of |F_l(P, K)(jω)| at each ω [rad/s]: a lower bound on γ_opt.

    At one frequency F_l(P, K) = P11 + P12 q P21 with q = K (I − P22 K)^-1 free, so the
    least gain (stability and causality ignored) is the part of P11 that P12 cannot
    reach: for one disturbance and one control, the residual of P11 projected off P12.
    """
    sys = plant.system
    nz = sys.noutputs - plant.nmeas
    if sys.ninputs - plant.ncon != 1 or plant.ncon != 1:
        raise ValueError("the closed form needs one disturbance and one control input")
    response = np.asarray(sys(1j * omegas)).reshape(sys.noutputs, sys.ninputs, -1)
    p11, p12 = response[:nz, 0, :], response[:nz, 1, :]
    reach = np.sum(np.conj(p12) * p11, axis=0) / np.sum(np.abs(p12) ** 2, axis=0)
    return np.linalg.norm(p11 - p12 * reach, axis=0)


def _solve_gamma(part: Partition, opts: LmiOptions) -> tuple[float | None, str]:
    gamma = cp.Variable()
    *_, constraints = _rs_constraints(part, gamma, opts.margin)
    problem = cp.Problem(cp.Minimize(gamma), constraints)
    status = _solve(problem, opts.solver)
    if status not in ("optimal", "optimal_inaccurate") or gamma.value is None:
        return None, status
    return float(gamma.value), status


def _rs_constraints(
    part: Partition, gamma: cp.Expression | float, margin: float
) -> tuple[cp.Variable, cp.Variable, list[cp.Constraint]]:
    """Eqs. (12)-(14) in R, S (and γ if it is a variable)."""
    n, nw, _, nz, _ = part.sizes
    r_mat = cp.Variable((n, n), symmetric=True)
    s_mat = cp.Variable((n, n), symmetric=True)
    a, b1, c1, d11 = part.a, part.b1, part.c1, part.d11
    n_r = sla.block_diag(sla.null_space(np.hstack([part.b2.T, part.d12.T])), np.eye(nw))
    n_s = sla.block_diag(sla.null_space(np.hstack([part.c2, part.d21])), np.eye(nz))
    lmi_r = cp.bmat(
        [
            [a @ r_mat + r_mat @ a.T, r_mat @ c1.T, b1],
            [c1 @ r_mat, -gamma * np.eye(nz), d11],
            [b1.T, d11.T, -gamma * np.eye(nw)],
        ]
    )
    lmi_s = cp.bmat(
        [
            [a.T @ s_mat + s_mat @ a, s_mat @ b1, c1.T],
            [b1.T @ s_mat, -gamma * np.eye(nw), d11.T],
            [c1, d11, -gamma * np.eye(nz)],
        ]
    )
    coupling = cp.bmat([[r_mat, np.eye(n)], [np.eye(n), s_mat]])
    constraints = [
        _sym(n_r.T @ lmi_r @ n_r) << -margin * np.eye(n_r.shape[1]),
        _sym(n_s.T @ lmi_s @ n_s) << -margin * np.eye(n_s.shape[1]),
        _sym(coupling) >> 0,
    ]
    return r_mat, s_mat, constraints


def _solve(problem: cp.Problem, solver: str) -> str:
    """Solve and return the status; "inaccurate" statuses are judged by the caller, so
    cvxpy's warning about them would only clutter the one-line error output."""
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=solver)
    except cp.error.SolverError as exc:
        return f"solver error: {exc}"
    except ValueError as exc:
        raise SynthesisError("solver", str(exc)) from None
    return str(problem.status)


def _sym(expr: cp.Expression) -> cp.Expression:
    return (expr + expr.T) / 2
