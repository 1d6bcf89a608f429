"""State-space blocks of a generalized plant and the diagonal similarity that balances them.

Shared by the two routes to H∞ synthesis (``lmi``: Eqs. 12-14 of the paper; ``riccati``:
the central controller). Nothing here solves anything.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from lkbench.control.plants import GeneralizedPlant
from lkbench.errors import LkbenchError


class SynthesisError(LkbenchError):
    """An H∞ design failed; ``check`` names the step or check that failed."""

    def __init__(self, check: str, message: str) -> None:
        self.check = check
        self.detail = message
        super().__init__(f"H-infinity synthesis failed ({check}): {message}")


@dataclass(frozen=True)
class Partition:
    """State-space blocks of a generalized plant: ẋ = A x + B1 w + B2 u,
    z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u."""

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

    def with_state_scaling(self, t: np.ndarray) -> Partition:
        """The blocks in the coordinates x = diag(t) x_new (γ and K's transfer do not change)."""
        return replace(
            self,
            a=self.a * t[None, :] / t[:, None],
            b1=self.b1 / t[:, None],
            b2=self.b2 / t[:, None],
            c1=self.c1 * t[None, :],
            c2=self.c2 * t[None, :],
        )


def partition(plant: GeneralizedPlant) -> Partition:
    """The blocks of ``plant``; ``SynthesisError("dimensions")`` if it cannot be one."""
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
    return Partition(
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


def check_stabilisable(part: Partition) -> None:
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
"""Sweeps of the Osborne iteration in ``osborne`` (the lane plants converge within 40)."""


def coupling_square(part: Partition) -> np.ndarray:
    """[[|A|, max|B|], [max|C|, 0]]: the magnitudes that a state scaling balances."""
    n = part.a.shape[0]
    square = np.zeros((n + 1, n + 1))
    square[:n, :n] = np.abs(part.a)
    square[:n, n] = np.abs(np.hstack([part.b1, part.b2])).max(axis=1)
    square[n, :n] = np.abs(np.vstack([part.c1, part.c2])).max(axis=0)
    return square


def osborne(square: np.ndarray) -> np.ndarray:
    """d such that diag(d)^-1 M diag(d) has equal off-diagonal row and column 2-norms.

    Real factors (Osborne's iteration), so d is a continuous function of M.
    """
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


def balanced(part: Partition) -> Partition:
    """``part`` in the coordinates that balance ``coupling_square`` (Osborne, real factors)."""
    d = osborne(coupling_square(part))
    return part.with_state_scaling(d[:-1] / d[-1])
