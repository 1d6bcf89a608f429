"""The recorded motion of a multi-body run, for replaying it (``lkbench render``).

A run directory of a plant that exposes ``qpos`` holds ``trajectory.npz`` (compressed):
``time_s`` (N,) [s], the times of the rows of ``timeseries.csv`` (the control rate),
and ``qpos`` (N, nq), MuJoCo's generalized positions of the run's model at those times,
stored as float32 (resolution about 10 µm at 200 m from the origin: enough to draw the
car, half the size of float64). With the model rebuilt from ``config.toml`` they place
every body of the car.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lkbench.errors import LkbenchError

TRAJECTORY_FILE = "trajectory.npz"


@dataclass(frozen=True)
class Trajectory:
    """``time_s`` (N,) [s] and ``qpos`` (N, nq) of one run."""

    time_s: np.ndarray
    qpos: np.ndarray

    def save(self, path: Path) -> None:
        np.savez_compressed(path, time_s=self.time_s, qpos=self.qpos.astype(np.float32))

    @classmethod
    def load(cls, path: Path) -> Trajectory:
        """Read ``path``; a missing, unreadable or malformed file is a one-line error."""
        if not path.is_file():
            raise LkbenchError(f"{path}: file not found")
        try:
            with np.load(path, allow_pickle=False) as archive:
                time_s, qpos = archive["time_s"], archive["qpos"]
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise LkbenchError(f"{path}: not a trajectory file ({reason})") from None
        if time_s.ndim != 1 or qpos.ndim != 2 or len(time_s) != len(qpos) or not len(time_s):
            raise LkbenchError(f"{path}: expected time_s (N,) and qpos (N, nq) with N > 0, "
                               f"got {time_s.shape} and {qpos.shape}")
        if not (np.isfinite(time_s).all() and np.isfinite(qpos).all()):
            raise LkbenchError(f"{path}: non-finite values")
        if len(time_s) > 1 and not (np.diff(time_s) > 0).all():
            raise LkbenchError(f"{path}: time_s must increase from row to row")
        return cls(time_s, qpos)


class TrajectoryRecorder:
    """A ``simulate`` observer that keeps the ``qpos`` of a plant that has one.

    A plant opts in with a ``qpos`` attribute (the generalized positions of its MuJoCo
    model); for any other plant nothing is recorded.
    """

    def __init__(self) -> None:
        self._times: list[float] = []
        self._qpos: list[np.ndarray] = []

    def __call__(self, time: float, plant: object) -> None:
        qpos = getattr(plant, "qpos", None)
        if qpos is not None:
            self._times.append(time)
            self._qpos.append(np.array(qpos, dtype=float))

    def trajectory(self) -> Trajectory | None:
        """What was recorded; None for a plant without ``qpos``."""
        if not self._times:
            return None
        return Trajectory(np.array(self._times), np.stack(self._qpos))
