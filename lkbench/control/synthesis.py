"""H∞ synthesis of the lane controllers: γ_opt, the central controller, its sampled form, verified.

``synthesize(plant, options, sample_time)``:

1. γ_opt of ``plant`` (which must have a measurement-noise channel) by bisection on the
   Riccati test (``riccati.gamma_optimal``);
2. the central controller at γ = γ_opt (1 + backoff) (``riccati.central_controller``): the
   unique minimum-entropy member of the controllers that meet γ;
3. its modes faster than the Nyquist frequency π/T residualised (singular perturbation: a
   controller sampled at T cannot realise them, and Tustin would fold them onto z ≈ −1),
   and, with ``slow_mode_floor``, its modes slower than the floor removed (modal
   truncation of modes that cannot act within a run; stated per design in docs/control.md);
4. the result in balanced form (unique up to the signs of its states);
5. verification, afresh: controller stable (unless ``allow_unstable_controller``), closed
   loop stable, its H∞ norm by python-control (SLICOT AB13DD) ≤ γ (1 + tolerance), the
   sampled-data loop (plant ZOH, controller Tustin at T) stable.

If a check fails at the first back-off, the next of ``backoffs`` is tried (a documented
fallback: a larger γ leaves more room for a stable, slower controller); the result names
the back-off used. Otherwise ``SynthesisError`` names the failed check and the options.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import control as ct
import numpy as np
import scipy.linalg as sla

from lkbench.control import riccati
from lkbench.control.blocks import SynthesisError, check_stabilisable
from lkbench.control.plants import GeneralizedPlant


@dataclass(frozen=True)
class SynthesisOptions:
    """Settings of ``synthesize``.

    ``backoffs`` [-]: the back-offs tried in turn, γ = γ_opt (1 + backoff); the first is the
    design's own, the rest the fallback. ``slow_mode_floor`` [rad/s]: controller modes with
    |s| below it are removed (None: kept). ``allow_unstable_controller``: accept a
    controller with poles in the right half-plane (reported as unstable).
    ``tolerance`` [-]: the verified closed-loop norm must be <= γ (1 + tolerance).
    """

    backoffs: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0)
    slow_mode_floor: float | None = None
    allow_unstable_controller: bool = False
    tolerance: float = 1e-6


@dataclass(frozen=True)
class SynthesisResult:
    """A verified H∞ controller and how it was obtained.

    ``controller`` is continuous-time, u = K y. ``gamma_opt`` is the optimal level,
    ``gamma`` the level the controller was built for (``backoff`` the one used),
    ``closed_loop_hinf_norm`` the independently computed norm of the closed loop,
    ``closed_loop_poles`` and ``controller_poles`` [rad/s] the eigenvalues of the closed
    loop and of the controller. ``residualised_modes`` / ``removed_slow_modes`` [rad/s]:
    the central controller's modes above the Nyquist frequency and below the slow floor.
    ``sample_time`` [s] is the sample time of the sampled-data check and
    ``sampled_loop_radius`` [-] the spectral radius of that loop. ``timings`` [s] map
    each stage to its CPU time.
    """

    controller: ct.StateSpace
    gamma_opt: float
    gamma: float
    backoff: float
    closed_loop_hinf_norm: float
    closed_loop_poles: np.ndarray
    controller_poles: np.ndarray
    residualised_modes: np.ndarray
    removed_slow_modes: np.ndarray
    sample_time: float | None = None
    sampled_loop_radius: float | None = None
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


def synthesize(
    plant: GeneralizedPlant,
    options: SynthesisOptions | None = None,
    sample_time: float | None = None,
    gamma_lower: float | None = None,
) -> SynthesisResult:
    """γ_opt, the central controller at each back-off in turn, the first that verifies.

    ``gamma_lower``: a known lower bound on γ_opt (speeds up the bracket).
    """
    opts = options or SynthesisOptions()
    check_stabilisable(riccati.check_regular(plant))
    start = time.process_time()
    gamma_opt = riccati.gamma_optimal(plant, gamma_lower)
    timings = {"gamma_opt": time.process_time() - start}
    failures: list[SynthesisError] = []
    nyquist = np.pi / sample_time if sample_time else None
    for backoff in opts.backoffs:
        gamma = gamma_opt * (1.0 + backoff)
        start = time.process_time()
        try:
            central = riccati.central_controller(plant, gamma)
            controller, fast, slow = reduced(central, nyquist, opts.slow_mode_floor)
            timings["controller"] = time.process_time() - start
            start = time.process_time()
            checked = verify(plant, controller, gamma, opts, sample_time)
        except SynthesisError as exc:
            failures.append(exc)
            continue
        except (np.linalg.LinAlgError, ValueError) as exc:  # a Schur, Sylvester or norm solve
            failures.append(SynthesisError("numerics", f"at back-off {backoff:g}: {exc}"))
            continue
        timings["verification"] = time.process_time() - start
        return SynthesisResult(
            controller=controller,
            gamma_opt=gamma_opt,
            gamma=gamma,
            backoff=backoff,
            closed_loop_hinf_norm=checked.norm,
            closed_loop_poles=checked.closed_loop_poles,
            controller_poles=checked.controller_poles,
            residualised_modes=fast,
            removed_slow_modes=slow,
            sample_time=sample_time,
            sampled_loop_radius=checked.sampled_loop_radius,
            timings=timings,
        )
    tried = ", ".join(f"{b:g}" for b in opts.backoffs)
    last = failures[-1]
    raise SynthesisError(
        last.check,
        f"{last.detail} (back-offs tried: {tried}; options: backoff, allow_unstable_controller)",
    )


def reduced(
    controller: ct.StateSpace, nyquist: float | None, slow_floor: float | None
) -> tuple[ct.StateSpace, np.ndarray, np.ndarray]:
    """(K without its modes above ``nyquist`` and below ``slow_floor`` [rad/s], in balanced
    form; the residualised fast modes; the removed slow modes).

    The modes are separated by an ordered real Schur form and a Sylvester equation (block
    diagonalisation); the modes reported are the eigenvalues of the blocks split off. Fast
    modes are residualised: their DC contribution −C_f A_f⁻¹ B_f joins D. Slow modes are
    truncated (their small residues act on a time scale of ~1000 s); the verification that
    follows checks the bound without them.
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (controller.A, controller.B,
                                                       controller.C, controller.D))
    fast_limit = np.inf if nyquist is None else nyquist
    slow_limit = 0.0 if slow_floor is None else slow_floor
    a, b, c, (a_f, b_f, c_f) = _split(a, b, c, lambda p: abs(p) <= fast_limit)
    if a_f.size:
        d = d - c_f @ np.linalg.solve(a_f, b_f)
    a, b, c, (a_s, _, _) = _split(a, b, c, lambda p: abs(p) >= slow_limit)
    fast, slow = (np.sort_complex(np.linalg.eigvals(m)) if m.size else np.array([])
                  for m in (a_f, a_s))
    return balanced_realization(ct.ss(a, b, c, d)), fast, slow


def _split(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, keep: Callable[[complex], bool]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(A, B, C) of the modes ``keep`` selects, and (A, B, C) of the others, decoupled
    (a part without modes has zero states; a split that keeps everything leaves A, B, C as
    they are)."""
    n = a.shape[0]
    schur, basis, kept = sla.schur(a, output="real", sort=lambda re, im: keep(complex(re, im)))
    if kept in (0, n):
        empty = (np.zeros((0, 0)), np.zeros((0, b.shape[1])), np.zeros((c.shape[0], 0)))
        return (a, b, c, empty) if kept == n else (*empty, (a, b, c))
    b_t, c_t = basis.T @ b, c @ basis
    a11, a12, a22 = schur[:kept, :kept], schur[:kept, kept:], schur[kept:, kept:]
    coupling = sla.solve_sylvester(a11, -a22, -a12)
    b1 = b_t[:kept] - coupling @ b_t[kept:]
    c2 = c_t[:, kept:] + c_t[:, :kept] @ coupling
    return a11, b1, c_t[:, :kept], (a22, b_t[kept:], c2)


def balanced_realization(system: ct.StateSpace) -> ct.StateSpace:
    """``system`` in balanced coordinates (square-root method), unique up to state signs.

    A system with unstable poles (no Gramians) or no states is returned as it is.
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    if a.shape[0] == 0 or np.any(np.linalg.eigvals(a).real >= 0.0):
        return system
    controllability = sla.solve_continuous_lyapunov(a, -b @ b.T)
    observability = sla.solve_continuous_lyapunov(a.T, -c.T @ c)
    lc, lo = _root(controllability), _root(observability)
    u_svd, hsv, vt_svd = np.linalg.svd(lo.T @ lc)
    if hsv[-1] <= 1e-12 * hsv[0]:  # not minimal: the balancing would divide by ~0
        return system
    scale = np.diag(hsv**-0.5)
    left, right = scale @ u_svd.T @ lo.T, lc @ vt_svd.T @ scale
    return ct.ss(left @ a @ right, left @ b, c @ right, d)


def _root(gram: np.ndarray) -> np.ndarray:
    """L with L L' = ``gram`` (a Gramian: symmetric, positive semidefinite up to round-off)."""
    values, vectors = np.linalg.eigh((gram + gram.T) / 2)
    return vectors * np.sqrt(np.clip(values, 0.0, None))


@dataclass(frozen=True)
class Verification:
    """What ``verify`` computed: the norm, both pole sets and the sampled loop's radius."""

    norm: float
    closed_loop_poles: np.ndarray
    controller_poles: np.ndarray
    sampled_loop_radius: float | None


def verify(
    plant: GeneralizedPlant,
    controller: ct.StateSpace,
    gamma: float,
    opts: SynthesisOptions,
    sample_time: float | None,
) -> Verification:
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
    return Verification(norm, poles, controller_poles, radius)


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
