"""Running jobs on a ``dask.distributed`` cluster (``--scheduler``).

The jobs are the same as those of the local pool (``lkbench.study.workers.Job``: a sweep
run sent as plain data, a ``SweepRun`` with its scenario dict, controller and seed; a
manoeuvre; a figure), each given its estimated cost as Dask priority, so the costliest
start first; the worker builds plant and controller itself, MuJoCo model included.
Values stream back as jobs finish; records are written by the submitting process alone,
exactly as with the local pool. A job whose worker dies is rescheduled by Dask (up to
the scheduler's ``allowed-failures``); past that its value is ``Died`` (a run is
recorded as failed).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from lkbench.errors import LkbenchError
from lkbench.study.sweep import submitter
from lkbench.study.sweep_spec import SweepRun
from lkbench.study.workers import Died, Job

PRIORITY_PER_S = 1000
"""Dask priorities are integers: the estimated cost in milliseconds."""
CONNECT_TIMEOUT_S = 5.0


class DaskSubmitter:
    """Connects to a scheduler on construction; a ``Runner`` of jobs, and calling it maps
    runs to their records."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise LkbenchError(
                "--scheduler needs the dask extra: pip install 'lkbench[dask]'") from None
        if "://" not in address:
            raise LkbenchError(f"--scheduler {address!r}: expected an address like "
                               "tcp://HOST:PORT")
        self.address = address
        self._jobs: dict[Any, Job] = {}  # by Dask key
        try:
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise LkbenchError(f"--scheduler {address}: cannot reach the scheduler "
                               f"({reason})") from None
        self._finished = as_completed(loop=self._client.loop)

    def submit(self, job: Job) -> None:
        """Queue ``job`` on the cluster (``lkbench.study.workers.Runner``)."""
        future = self._client.submit(job.fn, *job.args, key=f"lkbench-{job.key}", pure=False,
                                     priority=round(job.cost * PRIORITY_PER_S))
        self._jobs[future.key] = job
        self._finished.add(future)

    def results(self) -> Iterator[tuple[Job, Any]]:
        """(job, value) as jobs finish, until none is left (jobs submitted meanwhile
        included)."""
        from distributed.scheduler import KilledWorker

        with self._client.as_current():
            for future in self._finished:
                job = self._jobs.pop(future.key)
                try:
                    value = future.result()
                except KilledWorker as exc:
                    value = Died(f"dask workers died running it ({exc})")
                yield job, value

    def __call__(self, runs: list[SweepRun], workers: int) -> Iterator[dict[str, Any]]:
        """Records of ``runs`` as they finish (a ``lkbench.study.sweep.Submitter``)."""
        return submitter(self)(runs, workers)

    def close(self) -> None:
        self._client.close()
