"""γ_opt and the central H∞ controller from the two H∞ Riccati equations.

For a generalized plant with D11 = 0, D22 = 0, D12 of full column rank and D21 of full
row rank (the lane plants with a measurement-noise channel, ``plants.with_measurement_noise``),
‖F_l(P, K)‖∞ < γ is achievable if and only if the Riccati equations

    X:  A'X + XA − (XB + C1'D1·) R_x⁻¹ (B'X + D1·'C1) + C1'C1 = 0,
        B = [B1 B2], D1· = [D11 D12], R_x = D1·'D1· − diag(γ²I, 0)
    Y:  the same for the dual plant (A', C', B1'), with D·1 = [D11; D21]

have stabilising solutions X ≥ 0, Y ≥ 0 with ρ(XY) < γ² (Glover & Doyle, "State-space
formulae for all stabilizing controllers that satisfy an H∞-norm bound and relations to
risk sensitivity", Systems & Control Letters 11, 1988; Zhou, Doyle & Glover, *Robust and
Optimal Control*, 1996, ch. 17). At such a γ the **central controller**

    A_K = A + γ⁻²B1B1'X + B2F + ZL(C2 + γ⁻²D21B1'X),  B_K = −ZL,  C_K = F,  D_K = 0,
    F = −(D12'C1 + B2'X),  L = −(B1D21' + YC2'),  Z = (I − γ⁻²YX)⁻¹

(after normalising D12'D12 = I, D21D21' = I) is the unique controller of the set that
minimises the closed loop's H∞ entropy at γ (Mustafa & Glover, *Minimum Entropy H∞
Control*, 1990). Every quantity is a unique, smooth function of the plant and γ, unlike a
point chosen by an SDP solver on a flat face of the LMI optimum (docs/control.md).

Numerics: each test is posed at level 1 (z scaled by 1/γ), with u and y normalised and the
states balanced by Osborne's real factors for that level; γ_opt is found by bisection on
achievability to a relative width of ``GAMMA_RTOL``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import control as ct
import numpy as np
import scipy.linalg as sla

from lkbench.control.blocks import Partition, SynthesisError, balanced, partition
from lkbench.control.plants import GeneralizedPlant

GAMMA_RTOL = 1e-10
"""Relative width [-] of the final bisection bracket of γ_opt."""
DEFINITENESS_TOL = 1e-7
"""X ≥ 0 and Y ≥ 0 are accepted down to −tol · max|entry| (a stable mode that w does not
excite gives Y an exact zero eigenvalue, which round-off puts on either side)."""


@dataclass(frozen=True)
class _Level:
    """The plant at level γ: z scaled by 1/γ, D12'D12 = I, D21D21' = I, states balanced.

    ``u_scale``, ``y_scale``: u = u_scale ũ and ỹ = y_scale y map the normalised signals
    to the plant's own.
    """

    part: Partition
    u_scale: np.ndarray
    y_scale: np.ndarray


def _at_level(part: Partition, gamma: float) -> _Level:
    c1, d12 = part.c1 / gamma, part.d12 / gamma
    u_scale = _inverse_sqrt(d12.T @ d12)
    y_scale = _inverse_sqrt(part.d21 @ part.d21.T)
    level = replace(
        part,
        c1=c1,
        d11=part.d11 / gamma,
        d12=d12 @ u_scale,
        b2=part.b2 @ u_scale,
        c2=y_scale @ part.c2,
        d21=y_scale @ part.d21,
    )
    return _Level(balanced(level), u_scale, y_scale)


def _inverse_sqrt(gram: np.ndarray) -> np.ndarray:
    values, vectors = np.linalg.eigh(gram)
    return (vectors / np.sqrt(values)) @ vectors.T


def _riccati_pair(part: Partition) -> tuple[np.ndarray, np.ndarray] | None:
    """Stabilising X, Y of the level-1 problem, or None if either does not exist."""
    nw, nz = part.b1.shape[1], part.c1.shape[0]
    b_all = np.hstack([part.b1, part.b2])
    d_row = np.hstack([part.d11, part.d12])
    r_x = d_row.T @ d_row
    r_x[:nw, :nw] -= np.eye(nw)
    c_all = np.vstack([part.c1, part.c2])
    d_col = np.vstack([part.d11, part.d21])
    r_y = d_col @ d_col.T
    r_y[:nz, :nz] -= np.eye(nz)
    try:
        x = sla.solve_continuous_are(part.a, b_all, part.c1.T @ part.c1, r_x, s=part.c1.T @ d_row)
        y = sla.solve_continuous_are(
            part.a.T, c_all.T, part.b1 @ part.b1.T, r_y, s=part.b1 @ d_col.T
        )
    except (np.linalg.LinAlgError, ValueError):
        return None
    return _symmetric(x), _symmetric(y)


def _achieves(level: _Level) -> tuple[np.ndarray, np.ndarray] | None:
    """(X, Y) if level 1 is achievable for the scaled plant, else None."""
    pair = _riccati_pair(level.part)
    if pair is None:
        return None
    x, y = pair
    for mat in (x, y):
        if np.linalg.eigvalsh(mat)[0] < -DEFINITENESS_TOL * max(np.abs(mat).max(), 1e-300):
            return None
    if np.max(np.abs(np.linalg.eigvals(x @ y))) >= 1.0:
        return None
    return x, y


def check_regular(plant: GeneralizedPlant) -> Partition:
    """The plant's blocks, if the Riccati route applies to it (else ``SynthesisError``)."""
    part = partition(plant)
    _, _, nu, _, ny = part.sizes
    if np.any(part.d11) or np.any(part.d22):
        raise SynthesisError("dimensions", "the Riccati route needs D11 = 0 and D22 = 0")
    if np.linalg.matrix_rank(part.d12) < nu or np.linalg.matrix_rank(part.d21) < ny:
        raise SynthesisError(
            "dimensions",
            "D12 must have full column rank and D21 full row rank (a singular plant needs a "
            "measurement-noise channel: plants.with_measurement_noise)",
        )
    return part


def achievable(plant: GeneralizedPlant, gamma: float) -> bool:
    """Whether some stabilising K gives ‖F_l(P, K)‖∞ < ``gamma``."""
    return _achieves(_at_level(check_regular(plant), gamma)) is not None


def gamma_optimal(plant: GeneralizedPlant, lower: float | None = None) -> float:
    """γ_opt by bisection on ``achievable`` (the least achievable level, to ``GAMMA_RTOL``).

    ``lower``: a known lower bound (e.g. ``lmi.gamma_lower_bound`` of the noise-free plant);
    the bracket is widened by factors of 10 from there.
    """
    part = check_regular(plant)
    low = lower if lower and lower > 0.0 else 1.0
    while _achieves(_at_level(part, low)) is not None:
        low /= 10.0
        if low < 1e-12:
            raise SynthesisError("solver", "every level down to 1e-12 is achievable")
    high = low * 10.0
    while _achieves(_at_level(part, high)) is None:
        low, high = high, high * 10.0
        if high > 1e15:
            raise SynthesisError("infeasible", "no level up to 1e15 is achievable")
    while high / low > 1.0 + GAMMA_RTOL:
        middle = np.sqrt(low * high)
        if _achieves(_at_level(part, middle)) is None:
            low = middle
        else:
            high = middle
    return float(high)


def central_controller(plant: GeneralizedPlant, gamma: float) -> ct.StateSpace:
    """The central (minimum-entropy) controller at level ``gamma``, u = K y (positive feedback).

    Strictly proper, of the plant's order. ``SynthesisError("infeasible")`` if ``gamma`` is
    not achievable.
    """
    level = _at_level(check_regular(plant), gamma)
    pair = _achieves(level)
    if pair is None:
        raise SynthesisError("infeasible", f"level γ = {gamma:.8g} is not achievable")
    x, y = pair
    part = level.part
    n = part.a.shape[0]
    f = -(part.d12.T @ part.c1 + part.b2.T @ x)
    l_gain = -(part.b1 @ part.d21.T + y @ part.c2.T)
    z = np.linalg.inv(np.eye(n) - y @ x)
    a_k = (
        part.a
        + part.b1 @ part.b1.T @ x
        + part.b2 @ f
        + z @ l_gain @ (part.c2 + part.d21 @ part.b1.T @ x)
    )
    b_k = -z @ l_gain @ level.y_scale
    c_k = level.u_scale @ f
    return ct.ss(a_k, b_k, c_k, np.zeros((c_k.shape[0], b_k.shape[1])))


def _symmetric(mat: np.ndarray) -> np.ndarray:
    return (mat + mat.T) / 2
