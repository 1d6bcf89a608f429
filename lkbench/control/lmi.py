"""LMI-based H∞ output-feedback synthesis (paper Eqs. 12-14, Gahinet & Apkarian 1994).

For a generalized plant P (``GeneralizedPlant``: inputs [w, u], outputs [z, y]) the
optimal level γ_opt is the least γ for which symmetric R, S exist with

    N_R' [[A R + R A', R C1', B1], [C1 R, -γI, D11], [B1', D11', -γI]] N_R < 0,
    N_S' [[A' S + S A, S B1, C1'], [B1' S, -γI, D11'], [C1, D11, -γI]] N_S < 0,
    [[R, I], [I, S]] >= 0,

N_R = diag(null[B2', D12'], I), N_S = diag(null[C2, D21], I) (Eq. 13 of the paper prints
B1'R where B1'S is meant). No rank condition on D12 or D21 is needed, so the singular
case D21 = 0 of the lane-keeping plants is handled.

The controller (full order, u = K y, positive feedback as in ``StateSpace.lft``) is
built for γ = γ_opt (1 + backoff) with the Scherer–Gahinet–Chilali change of variables
(Scherer, Gahinet & Chilali 1997), in which the bounded-real LMI of the closed loop is
affine in X, Y and the transformed controller matrices Â, B̂, Ĉ, D̂. Among the
controllers at that level it picks a strictly proper one (D_K = 0) whose closed-loop
poles lie within the Nyquist disk |s| <= π/T of the sample time T (Chilali & Gahinet
1996), with least w trace(X + Y) + ‖B̂‖ + ‖Ĉ‖ − κ t under bounds on ‖Â‖, ‖B̂‖, ‖Ĉ‖ and
the margin [[Y, I], [I, X]] >= t I, t <= t_max (a well-conditioned I − XY). Every
controller is verified before it is returned: controller stable (unless allowed
otherwise), closed loop stable, its H∞ norm computed independently by python-control
(SLICOT AB13DD) at most γ (1 + tolerance), and the sampled-data loop (plant ZOH,
controller Tustin at T) stable. Otherwise ``SynthesisError`` names the failed check.

Numerics: states are rescaled by a diagonal similarity (matrix balancing: LAPACK's
powers of 2 for γ_opt, Osborne's real factors for the controller) and the
performance outputs z by factors c = 1, 0.1, 0.01, ...; the γ-minimisation is solved
at each and the least γ is γ_opt (a solve at a bad scale fails or stalls high), checked
against a frequency-wise lower bound. The controller is built at the output scales
c = level / γ_opt for fixed levels (a choice continuous in the plant, not the ladder's
ranking, which flips with round-off), for each candidate (objective weight w, level) in
turn until one passes verification. See ``docs/control.md``.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from lkbench.control.plants import GeneralizedPlant
from lkbench.errors import LkbenchError


class SynthesisError(LkbenchError):
    """An H∞ design failed; ``check`` names the step or check that failed."""

    def __init__(self, check: str, message: str) -> None:
        self.check = check
        super().__init__(f"H-infinity synthesis failed ({check}): {message}")


@dataclass(frozen=True)
class SynthesisOptions:
    """Settings of ``synthesize``.

    ``backoff`` [-]: the controller is built at γ = γ_opt (1 + backoff).
    ``solver``: cvxpy solver name. ``scale_decades``: number of output scales tried
    (1, 0.1, ...) for γ_opt. ``reconstruction_levels`` [-]: the scaled levels c γ_opt at
    which the controller construction is tried, in order (output scale c = level / γ_opt).
    ``margin`` [-]: strictness of the LMIs, relative to the scaled γ.
    ``coupling_margin`` [-]: the margin t of [[Y, I], [I, X]] >= t I (scaled problem) that
    the construction aims for: t is maximised up to this value with weight
    ``margin_weight`` [-] in the objective, and must be at least
    ``least_coupling_margin`` [-]. A margin keeps I − XY, which the controller is
    recovered through, well conditioned (see ``_controller_matrices``).
    ``reconstruction_accuracy`` [-]: Clarabel's gap and feasibility tolerances in the
    construction (its default 1e-8 leaves the controller's low-frequency gain to ~2 %).
    ``gain_bound`` [-]: bound on the spectral norms of the transformed controller
    matrices Â, B̂, Ĉ (, D̂) in the scaled problem.
    ``strictly_proper``: try D_K = 0 first (a proper controller only if that fails).
    ``nyquist_disk``: with a sample time T, confine every closed-loop pole to the disk
    |s| <= π/T (the Nyquist frequency), which a controller sampled at T can realise.
    ``trace_weights``: the reconstruction objectives tried in turn, w trace(X + Y) +
    ‖B̂‖ + ‖Ĉ‖ for each w (see ``_controller_matrices``).
    ``allow_unstable_controller``: accept a controller with poles in the right half-plane
    (it is still reported as unstable).
    ``minimal_tolerance`` [-]: states of a stable controller whose Hankel singular value
    is below this fraction of the largest are removed (balanced truncation; they change
    K by at most 2 Σ of the removed values, and the reduced K is what is verified).
    ``tolerance`` [-]: verified closed-loop norm must be <= γ (1 + tolerance).
    """

    backoff: float = 0.05
    solver: str = "CLARABEL"
    scale_decades: int = 9
    reconstruction_levels: tuple[float, ...] = (1e3, 1e4, 1e2, 10.0, 1.0, 0.1, 0.01)
    margin: float = 1e-9
    coupling_margin: float = 0.03
    least_coupling_margin: float = 1e-3
    margin_weight: float = 1e3
    gain_bound: float = 1e3
    strictly_proper: bool = True
    nyquist_disk: bool = True
    trace_weights: tuple[float, ...] = (1.0, 0.1, 0.0)
    allow_unstable_controller: bool = False
    minimal_tolerance: float = 1e-4
    tolerance: float = 1e-3
    reconstruction_accuracy: float = 1e-10


@dataclass(frozen=True)
class SynthesisResult:
    """A verified H∞ controller and how it was obtained.

    ``controller`` is continuous-time, u = K y. ``gamma_opt`` is the LMI optimum,
    ``gamma`` the level the controller was built for, ``closed_loop_hinf_norm`` the
    independently computed norm of the closed loop, ``closed_loop_poles`` and
    ``controller_poles`` [rad/s] the eigenvalues of the closed loop and of the
    controller. ``sample_time`` [s] is the sample time of the sampled-data check (None:
    not checked) and ``sampled_loop_radius`` [-] the spectral radius of that loop
    (plant discretised ZOH, controller Tustin). ``output_scale`` and ``trace_weight``
    name the reconstruction candidate that passed. ``solver_status`` maps each SDP stage to
    cvxpy's status; ``timings`` [s] map each stage to its wall time.
    """

    controller: ct.StateSpace
    gamma_opt: float
    gamma: float
    closed_loop_hinf_norm: float
    closed_loop_poles: np.ndarray
    controller_poles: np.ndarray
    output_scale: float
    trace_weight: float
    sample_time: float | None = None
    sampled_loop_radius: float | None = None
    solver_status: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def closed_loop_stable(self) -> bool:
        return bool(np.all(self.closed_loop_poles.real < 0.0))

    @property
    def controller_stable(self) -> bool:
        return bool(np.all(self.controller_poles.real < 0.0))

    @property
    def strictly_proper(self) -> bool:
        return not np.any(np.asarray(self.controller.D))

    @property
    def sampled_loop_stable(self) -> bool | None:
        if self.sampled_loop_radius is None:
            return None
        return self.sampled_loop_radius < 1.0


@dataclass(frozen=True)
class _Verification:
    norm: float
    closed_loop_poles: np.ndarray
    controller_poles: np.ndarray
    sampled_loop_radius: float | None


@dataclass(frozen=True)
class _Partition:
    """State-space blocks of a generalized plant."""

    a: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    d11: np.ndarray
    d12: np.ndarray
    d21: np.ndarray
    d22: np.ndarray

    @property
    def sizes(self) -> tuple[int, int, int, int, int]:
        """(n, nw, nu, nz, ny)."""
        return (
            self.a.shape[0],
            self.b1.shape[1],
            self.b2.shape[1],
            self.c1.shape[0],
            self.c2.shape[0],
        )


def synthesize(
    plant: GeneralizedPlant,
    options: SynthesisOptions | None = None,
    sample_time: float | None = None,
) -> SynthesisResult:
    """Minimise γ over Eqs. (12)-(14), build a controller at γ_opt (1 + backoff), verify it.

    Candidates, in order: strictly proper first (``options.strictly_proper``), then each
    reconstruction objective (``options.trace_weights``), then each output scale
    c = level / γ_opt of ``options.reconstruction_levels``. The first controller that passes every
    check (``_verify``; with ``sample_time`` [s] also the Nyquist disk and the
    sampled-data loop) is returned, else the failure that got furthest.
    """
    opts = options or SynthesisOptions()
    part = _partition(plant)
    _check_stabilisable(part)
    balanced = _balance(part, continuous=True)
    start = time.perf_counter()
    ladder = _gamma_ladder(_balance(part), opts)
    gamma_opt = _gamma_opt(ladder, gamma_lower_bound(plant))
    timings = {"gamma_opt": time.perf_counter() - start}
    gamma = gamma_opt * (1.0 + opts.backoff)
    failures: list[SynthesisError] = []
    radius = np.pi / sample_time if sample_time and opts.nyquist_disk else None
    scales = [level / gamma_opt for level in opts.reconstruction_levels]
    candidates = [
        (strictly_proper, weight, scale)
        for strictly_proper in (True, False)[0 if opts.strictly_proper else 1 :]
        for weight in opts.trace_weights
        for scale in scales
    ]
    for strictly_proper, weight, scale in candidates:
        status = {"gamma_opt": ladder[0].status}
        start = time.perf_counter()
        try:
            omega = _controller_matrices(
                _scale_outputs(balanced, scale),
                gamma * scale,
                opts,
                strictly_proper,
                radius,
                weight,
                status,
            )
            controller = _minimal(_controller(part, part.a.shape[0], omega), opts)
            timings["reconstruction"] = time.perf_counter() - start
            start = time.perf_counter()
            checked = _verify(plant, controller, gamma, opts, sample_time)
        except SynthesisError as exc:
            failures.append(exc)
            continue
        timings["verification"] = time.perf_counter() - start
        return SynthesisResult(
            controller=controller,
            gamma_opt=gamma_opt,
            gamma=gamma,
            closed_loop_hinf_norm=checked.norm,
            closed_loop_poles=checked.closed_loop_poles,
            controller_poles=checked.controller_poles,
            output_scale=scale,
            trace_weight=weight,
            sample_time=sample_time,
            sampled_loop_radius=checked.sampled_loop_radius,
            solver_status=status,
            timings=timings,
        )
    raise _most_telling(failures)


def _most_telling(failures: list[SynthesisError]) -> SynthesisError:
    """The failure that got furthest (a failed check over an unsolved LMI), first of those."""
    order = ["solver", "infeasible", "reconstruction"]
    return max(failures, key=lambda exc: order.index(exc.check) if exc.check in order else 3)


def gamma_optimal(plant: GeneralizedPlant, options: SynthesisOptions | None = None) -> float:
    """γ_opt of Eqs. (12)-(14) alone (no controller), in the plant's own units."""
    opts = options or SynthesisOptions()
    return _gamma_opt(_gamma_ladder(_balance(_partition(plant)), opts), gamma_lower_bound(plant))


def _partition(plant: GeneralizedPlant) -> _Partition:
    sys, ny, nu = plant.system, plant.nmeas, plant.ncon
    if not sys.isctime():
        raise SynthesisError("dimensions", "the generalized plant must be continuous-time")
    nw, nz = sys.ninputs - nu, sys.noutputs - ny
    if min(ny, nu) < 1 or min(nw, nz) < 1 or sys.nstates < 1:
        raise SynthesisError(
            "dimensions",
            f"plant with {sys.nstates} states, {sys.ninputs} inputs, {sys.noutputs} outputs "
            f"cannot have {nu} controls and {ny} measurements plus >= 1 disturbance and "
            "performance output",
        )
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    return _Partition(
        a=a,
        b1=b[:, :nw],
        b2=b[:, nw:],
        c1=c[:nz],
        c2=c[nz:],
        d11=d[:nz, :nw],
        d12=d[:nz, nw:],
        d21=d[nz:, :nw],
        d22=d[nz:, nw:],
    )


def _check_stabilisable(part: _Partition) -> None:
    """PBH tests: (A, B2) stabilisable and (C2, A) detectable, else no controller exists."""
    n = part.a.shape[0]
    for lam in np.linalg.eigvals(part.a):
        if lam.real < -1e-9:
            continue
        shifted = part.a - lam * np.eye(n)
        if np.linalg.matrix_rank(np.hstack([shifted, part.b2]), tol=1e-9) < n:
            raise SynthesisError(
                "unstabilisable", f"mode at s = {lam:.4g} is not controllable from u"
            )
        if np.linalg.matrix_rank(np.vstack([shifted, part.c2]), tol=1e-9) < n:
            raise SynthesisError("undetectable", f"mode at s = {lam:.4g} is not observable from y")


BALANCE_SWEEPS = 100
"""Sweeps of the Osborne iteration in ``_balance`` (the lane plants converge within 40)."""


def _balance(part: _Partition, continuous: bool = False) -> _Partition:
    """Diagonal state similarity x = T x_b that balances the rows/columns of [[A, B], [C, 0]].

    ``continuous`` False: LAPACK's balancing (``scipy.linalg.matrix_balance``), whose
    factors are powers of 2. γ is invariant to T, and the γ-ladder is solved in these
    coordinates (with the real factors below Clarabel stalled 12 % high on the heading
    plant). ``continuous`` True: Osborne's iteration with real factors (2-norms of the
    off-diagonal parts), a continuous function of the plant. The controller
    construction's objective is posed in the balanced coordinates, so it needs these: with
    the powers of 2 a factor jumped from 1 to 8 when W_ye grew by 4.5 % and the lane
    change's a_y max jumped by 5 %.
    """
    n = part.a.shape[0]
    b_all = np.hstack([part.b1, part.b2])
    c_all = np.vstack([part.c1, part.c2])
    square = np.zeros((n + 1, n + 1))
    square[:n, :n] = np.abs(part.a)
    square[:n, n] = np.abs(b_all).max(axis=1)
    square[n, :n] = np.abs(c_all).max(axis=0)
    d = _osborne(square) if continuous else _lapack_balancing(square)
    t = d[:n] / d[n]
    return replace(
        part,
        a=part.a * t[None, :] / t[:, None],
        b1=part.b1 / t[:, None],
        b2=part.b2 / t[:, None],
        c1=part.c1 * t[None, :],
        c2=part.c2 * t[None, :],
    )


def _lapack_balancing(square: np.ndarray) -> np.ndarray:
    _, (scaling, _) = sla.matrix_balance(square, permute=False, separate=True)
    return np.asarray(scaling, dtype=float)


def _osborne(square: np.ndarray) -> np.ndarray:
    """d such that diag(d)^-1 M diag(d) has equal off-diagonal row and column 2-norms."""
    off = square.copy()
    np.fill_diagonal(off, 0.0)
    d = np.ones(off.shape[0])
    for _ in range(BALANCE_SWEEPS):
        for i in range(off.shape[0]):
            row = np.linalg.norm(off[i] * d)
            column = np.linalg.norm(off[:, i] / d)
            if row > 0.0 and column > 0.0:
                d[i] = np.sqrt(row / column)
    return d


def _scale_outputs(part: _Partition, scale: float) -> _Partition:
    return replace(part, c1=scale * part.c1, d11=scale * part.d11, d12=scale * part.d12)


@dataclass(frozen=True)
class _GammaSolve:
    scale: float
    gamma: float
    """γ of the unscaled plant."""
    status: str


def _gamma_ladder(part: _Partition, opts: SynthesisOptions) -> list[_GammaSolve]:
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


def _solve_gamma(part: _Partition, opts: SynthesisOptions) -> tuple[float | None, str]:
    gamma = cp.Variable()
    *_, constraints = _rs_constraints(part, gamma, opts.margin)
    problem = cp.Problem(cp.Minimize(gamma), constraints)
    status = _solve(problem, opts.solver)
    if status not in ("optimal", "optimal_inaccurate") or gamma.value is None:
        return None, status
    return float(gamma.value), status


def _rs_constraints(
    part: _Partition, gamma: cp.Expression | float, margin: float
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


def _controller_matrices(
    part: _Partition,
    gamma: float,
    opts: SynthesisOptions,
    strictly_proper: bool,
    radius: float | None,
    trace_weight: float,
    status: dict[str, str],
) -> np.ndarray:
    """Ω = [[A_K, B_K], [C_K, D_K]] of a full-order controller at level γ (D22 = 0).

    Scherer–Gahinet–Chilali change of variables: with the closed-loop Lyapunov matrix
    P = [[X, N], [N', *]], P^-1 = [[Y, M], [M', *]] (N M' = I − X Y), the bounded-real
    LMI of the closed loop is affine in X, Y and Â = N A_K M' + N B_K C2 Y + X B2 C_K M'
    + X (A + B2 D_K C2) Y, B̂ = N B_K + X B2 D_K, Ĉ = C_K M' + D_K C2 Y, D̂ = D_K.
    With ``radius`` every closed-loop pole also lies in the disk |s| <= radius
    (Chilali–Gahinet region LMI with the same Lyapunov matrix). Among the solutions
    (D̂ = 0 when ``strictly_proper``) it takes the one of least
    ``trace_weight`` trace(X + Y) + ‖B̂‖ + ‖Ĉ‖ (+ ‖D̂‖) − margin_weight t, with ‖Â‖, ‖B̂‖,
    ‖Ĉ‖, ‖D̂‖ <= gain_bound (spectral norms), [[Y, I], [I, X]] >= t I and
    least_coupling_margin <= t <= coupling_margin, and inverts the change of variables.

    The margin matters: trace(X + Y) pulls X towards Y^-1, i.e. I − XY towards
    singularity, and the inversion divides by its singular values. At t = 1e-3 they
    spanned 8e3 ... 2e-3 for the proposed design, and at a fixed γ and output scale the
    solver's round-off came out as changes of |K(jω)| by 6-16 % between designs whose
    C_f differed by 7e-9 ... 1e-6 (relative).
    """
    n, nw, nu, nz, ny = part.sizes
    a, b1, b2, c1, c2 = part.a, part.b1, part.b2, part.c1, part.c2
    d11, d12, d21 = part.d11, part.d12, part.d21
    x_mat = cp.Variable((n, n), symmetric=True)
    y_mat = cp.Variable((n, n), symmetric=True)
    a_hat = cp.Variable((n, n))
    b_hat = cp.Variable((n, ny))
    c_hat = cp.Variable((nu, n))
    d_hat = np.zeros((nu, ny)) if strictly_proper else cp.Variable((nu, ny))
    a_d = a + b2 @ d_hat @ c2
    lmi = cp.bmat(
        [
            [a @ y_mat + b2 @ c_hat, a_d, b1 + b2 @ d_hat @ d21, np.zeros((n, nz))],
            [a_hat, x_mat @ a + b_hat @ c2, x_mat @ b1 + b_hat @ d21, np.zeros((n, nz))],
            [np.zeros((nw, n)), np.zeros((nw, n)), -gamma / 2 * np.eye(nw), np.zeros((nw, nz))],
            [c1 @ y_mat + d12 @ c_hat, c1 + d12 @ d_hat @ c2, d11 + d12 @ d_hat @ d21,
             -gamma / 2 * np.eye(nz)],
        ]
    )  # fmt: skip
    identity = np.eye(n)
    coupling_margin = cp.Variable()
    coupling = cp.bmat([[y_mat, identity], [identity, x_mat]])
    gains = [cp.sigma_max(b_hat), cp.sigma_max(c_hat)]
    if not strictly_proper:
        gains.append(cp.sigma_max(d_hat))
    constraints = [
        lmi + lmi.T << -opts.margin * gamma * np.eye(2 * n + nw + nz),
        _sym(coupling) >> coupling_margin * np.eye(2 * n),
        coupling_margin >= opts.least_coupling_margin,
        coupling_margin <= opts.coupling_margin,
        cp.sigma_max(a_hat) <= opts.gain_bound,
        *[gain <= opts.gain_bound for gain in gains],
    ]
    if radius is not None:
        # Π2' A_cl Π1, the closed-loop matrix in the transformed variables
        a_cl = cp.bmat([[a @ y_mat + b2 @ c_hat, a_d], [a_hat, x_mat @ a + b_hat @ c2]])
        disk = cp.bmat([[-radius * coupling, a_cl], [a_cl.T, -radius * coupling]])
        constraints.append(_sym(disk) << 0)
    objective = cp.Minimize(
        trace_weight * cp.trace(x_mat + y_mat) + sum(gains) - opts.margin_weight * coupling_margin
    )
    accuracy = opts.reconstruction_accuracy if opts.solver == "CLARABEL" else None
    solve_status = _solve(cp.Problem(objective, constraints), opts.solver, accuracy)
    status["controller"] = solve_status
    if x_mat.value is None or y_mat.value is None:
        raise SynthesisError(
            "infeasible",
            f"no {'strictly proper ' if strictly_proper else ''}controller at "
            f"γ = γ_opt(1 + {opts.backoff}) (status {solve_status})",
        )
    x_val, y_val = _symmetric(x_mat.value), _symmetric(y_mat.value)
    d_k = d_hat if isinstance(d_hat, np.ndarray) else np.asarray(d_hat.value)
    # N M' = I − X Y, split evenly by the SVD so that neither factor is ill-conditioned
    u_svd, sigma, vt_svd = np.linalg.svd(identity - x_val @ y_val)
    n_mat, m_mat = u_svd * np.sqrt(sigma), vt_svd.T * np.sqrt(sigma)
    c_k = np.linalg.solve(m_mat, (c_hat.value - d_k @ c2 @ y_val).T).T
    b_k = np.linalg.solve(n_mat, b_hat.value - x_val @ b2 @ d_k)
    rest = (
        a_hat.value
        - n_mat @ b_k @ c2 @ y_val
        - x_val @ b2 @ c_k @ m_mat.T
        - x_val @ (a + b2 @ d_k @ c2) @ y_val
    )
    a_k = np.linalg.solve(m_mat, np.linalg.solve(n_mat, rest).T).T
    return np.block([[a_k, b_k], [c_k, d_k]])


def _controller(part: _Partition, order: int, omega: np.ndarray) -> ct.StateSpace:
    """K from Ω; with D22 != 0 the loop u = K0 (y - D22 u) is closed around K0."""
    n = order
    k0 = ct.ss(omega[:n, :n], omega[:n, n:], omega[n:, :n], omega[n:, n:])
    if np.any(part.d22):
        return ct.feedback(k0, ct.ss([], [], [], part.d22), sign=-1)
    return k0


def _minimal(controller: ct.StateSpace, opts: SynthesisOptions) -> ct.StateSpace:
    """``controller`` in balanced form, without its (numerically) uncontrollable or
    unobservable states.

    An unstable controller is returned as it is (balancing needs a stable one).
    """
    if controller.nstates == 0 or np.any(np.linalg.eigvals(controller.A).real >= 0.0):
        return controller
    hsv = ct.hsvd(controller)
    keep = int(np.sum(hsv >= opts.minimal_tolerance * hsv[0]))
    return ct.balred(controller, keep, method="truncate")


def _verify(
    plant: GeneralizedPlant,
    controller: ct.StateSpace,
    gamma: float,
    opts: SynthesisOptions,
    sample_time: float | None,
) -> _Verification:
    """Every check, computed afresh from the plant and the controller.

    Controller stable (unless ``allow_unstable_controller``), closed loop stable,
    ||F_l(P, K)||_inf <= γ (1 + tolerance) by python-control (SLICOT AB13DD), and with
    ``sample_time`` the sampled-data loop: P's control-to-measurement part discretised
    with a zero-order hold, K with the Tustin rule, closed (u = K y), spectral radius < 1.
    """
    controller_poles = np.linalg.eigvals(controller.A) if controller.nstates else np.array([])
    if not opts.allow_unstable_controller and np.any(controller_poles.real >= 0.0):
        worst = controller_poles[np.argmax(controller_poles.real)]
        raise SynthesisError("controller stability", f"controller pole at s = {worst:.4g}")
    closed = plant.system.lft(controller, nu=plant.ncon, ny=plant.nmeas)
    poles = np.linalg.eigvals(closed.A)
    if not np.all(poles.real < 0.0):
        worst = poles[np.argmax(poles.real)]
        raise SynthesisError("closed-loop stability", f"closed-loop pole at s = {worst:.4g}")
    norm = float(ct.norm(closed, p="inf"))
    if not norm <= gamma * (1.0 + opts.tolerance):
        raise SynthesisError(
            "closed-loop norm",
            f"||T_zw||_inf = {norm:.6g} exceeds γ = {gamma:.6g} (1 + {opts.tolerance:g})",
        )
    radius = None if sample_time is None else sampled_loop_radius(plant, controller, sample_time)
    if radius is not None and not radius < 1.0:
        raise SynthesisError(
            "sampled-data stability",
            f"the loop sampled at {sample_time:g} s has spectral radius {radius:.6g} >= 1",
        )
    return _Verification(norm, poles, controller_poles, radius)


def sampled_loop_radius(
    plant: GeneralizedPlant, controller: ct.StateSpace, sample_time: float
) -> float:
    """Spectral radius of u = K_d y around P_22 at ``sample_time`` [s] (ZOH plant, Tustin K).

    The closed loop includes P's weight states (unobservable from y), whose discrete
    poles exp(p T) lie inside the unit circle for stable weights.
    """
    sys, nu, ny = plant.system, plant.ncon, plant.nmeas
    p22 = ct.ss(sys.A, sys.B[:, -nu:], sys.C[-ny:], sys.D[-ny:, -nu:])
    loop = ct.feedback(
        ct.c2d(p22, sample_time, "zoh"), ct.c2d(controller, sample_time, "tustin"), sign=1
    )
    return float(np.max(np.abs(np.linalg.eigvals(loop.A))))


def _solve(problem: cp.Problem, solver: str, accuracy: float | None = None) -> str:
    """Solve and return the status; "inaccurate" statuses are judged by the caller, so
    cvxpy's warning about them would only clutter the one-line error output.

    ``accuracy`` (Clarabel only): its gap and feasibility tolerances (default 1e-8).
    """
    settings = {}
    if accuracy is not None:
        settings = {"tol_gap_abs": accuracy, "tol_gap_rel": accuracy, "tol_feas": accuracy}
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=solver, **settings)
    except cp.error.SolverError as exc:
        return f"solver error: {exc}"
    except ValueError as exc:
        raise SynthesisError("solver", str(exc)) from None
    return str(problem.status)


def _sym(expr: cp.Expression) -> cp.Expression:
    return (expr + expr.T) / 2


def _symmetric(mat: np.ndarray) -> np.ndarray:
    return (mat + mat.T) / 2
