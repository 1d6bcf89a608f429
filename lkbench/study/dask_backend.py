"""Running sweep runs on a ``dask.distributed`` cluster (``lkbench sweep --scheduler``).

Each run is sent as plain data (a ``SweepRun``: scenario dict, controller, seed) and the
worker builds plant and controller itself, MuJoCo model included. Records stream back
as runs finish and are written by the submitting process alone, exactly as with the
local pool. A run whose worker dies is rescheduled by Dask (up to the scheduler's
``allowed-failures``); past that it is recorded as failed.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from lkbench.errors import LkbenchError
from lkbench.study.sweep import execute_run, failed_record
from lkbench.study.sweep_spec import SweepRun

CONNECT_TIMEOUT_S = 5.0


class DaskSubmitter:
    """Connects to a scheduler on construction; calling it maps runs to their records."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise LkbenchError(
                "--scheduler needs the dask extra: pip install 'lkbench[dask]'") from None
        if "://" not in address:
            raise LkbenchError(f"--scheduler {address!r}: expected an address like "
                               "tcp://HOST:PORT")
        self.address = address
        try:
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise LkbenchError(f"--scheduler {address}: cannot reach the scheduler "
                               f"({reason})") from None

    def __call__(self, runs: list[SweepRun], workers: int) -> Iterator[dict[str, Any]]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        futures = self._client.map(execute_run, runs, key=[f"lkbench-{r.run_id}" for r in runs],
                                   pure=False)
        by_key = {future.key: run for future, run in zip(futures, runs, strict=True)}
        with self._client.as_current():
            for future in as_completed(futures):
                try:
                    yield future.result()
                except KilledWorker as exc:
                    yield failed_record(by_key[future.key],
                                        f"dask workers died running it ({exc})")

    def close(self) -> None:
        self._client.close()
