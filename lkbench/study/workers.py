"""Jobs and the processes that run them: one pool of warm workers for a whole command.

A :class:`Job` is a call ``fn(*args)`` with an estimated cost and the cached things it
builds (``warm``: a plant build, a controller design). A runner takes jobs with
``submit`` and yields ``(job, value)`` pairs from ``results`` as they finish; more jobs
may be submitted while it does. Runners start the costliest job first, and each worker
prefers, among the jobs of about that cost, one whose builds it already holds (its
process caches them), so a plant is built about once per worker and configuration.

:class:`WorkerPool` keeps ``workers`` spawned processes for its whole life, across
sweeps and phases; :class:`InProcess` runs the jobs in this process (``workers`` = 1).
A job that raises raises from ``results``. A worker process that dies (SIGKILL, a crash
in C code) takes only its own job with it: that job is retried on a fresh worker, up to
``MAX_ATTEMPTS`` times in all, then its value is :class:`Died`.

Workers end with the command that started them (:func:`die_with_parent`): on Linux the
kernel sends a worker SIGKILL when its parent ends (``prctl(PR_SET_PDEATHSIG)``);
elsewhere a daemon thread polls the parent's process id every ``POLL_S`` seconds.
A worker does nothing on SIGINT (a Ctrl-C interrupts the command, which then stops its
workers; the handler is a function, not SIG_IGN, so that ``lkbench.user_code`` still
tells a plugin's own ``KeyboardInterrupt`` from a Ctrl-C) and turns SIGTERM into
``SystemExit``, so that a file it was writing is removed, not left half written.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import pickle
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from multiprocessing import get_context
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from types import FrameType, TracebackType
from typing import Any, Protocol

PR_SET_PDEATHSIG = 1
"""From <linux/prctl.h>."""
POLL_S = 0.5
MAX_ATTEMPTS = 3
"""A job whose worker process dies is tried this many times in all."""
COST_TIER = 0.8
"""Jobs within this fraction of the costliest pending one count as equally long: among
them a worker takes one whose builds it holds."""
STOP_S = 5.0
"""How long a stopped worker is given to end before it is killed [s]."""


@dataclass(frozen=True)
class Job:
    """``fn(*args)`` to run in a worker; ``fn`` is a module-level function (pickled by
    name) and ``key`` names the job uniquely among those of one runner."""

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()
    cost: float = 1.0
    """Estimated CPU time [s]; only the order of the estimates matters."""
    warm: tuple[str, ...] = ()
    """What the job builds that its process keeps (names of cached builds)."""


@dataclass(frozen=True)
class Died:
    """The value of a job that its worker processes could not complete: they died."""

    reason: str


class Runner(Protocol):
    """Runs jobs: ``submit`` queues one, ``results`` yields (job, value) as they finish
    until none is left (jobs submitted meanwhile included)."""

    def submit(self, job: Job) -> None: ...

    def results(self) -> Iterator[tuple[Job, Any]]: ...


def take_next(pending: list[Job], warm: set[str], warm_elsewhere: set[str]) -> Job:
    """Remove and return the job to start next on a worker holding ``warm``: among the
    pending jobs of about the largest cost (``COST_TIER``), the one with most builds in
    ``warm`` and fewest held by other workers; then the costlier, then the first queued."""
    tier = COST_TIER * max(job.cost for job in pending)
    best = max((job for job in pending if job.cost >= tier),
               key=lambda job: (sum(k in warm for k in job.warm),
                                -sum(k in warm_elsewhere for k in job.warm), job.cost))
    pending.remove(best)
    return best


class InProcess:
    """Runs the jobs one after the other in this process, costliest first."""

    def __init__(self) -> None:
        self._pending: list[Job] = []
        self._warm: set[str] = set()

    def submit(self, job: Job) -> None:
        self._pending.append(job)

    def results(self) -> Iterator[tuple[Job, Any]]:
        while self._pending:
            job = take_next(self._pending, self._warm, set())
            value = job.fn(*job.args)
            self._warm.update(job.warm)
            yield job, value

    def close(self) -> None:
        self._pending.clear()

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection
    job: Job | None = None
    warm: set[str] = field(default_factory=set)


class WorkerPool:
    """``workers`` spawned worker processes, started at once and kept until ``close``
    (see the module docstring); a context manager."""

    def __init__(self, workers: int) -> None:
        self._context = get_context("spawn")
        self._pending: list[Job] = []
        self._attempts: Counter[str] = Counter()
        self._workers: list[_Worker] = []
        for _ in range(workers):
            self._workers.append(self._start())

    def _start(self) -> _Worker:
        ours, theirs = self._context.Pipe()
        process = self._context.Process(target=serve, args=(theirs, os.getpid()),
                                        daemon=True, name="lkbench-worker")
        process.start()
        theirs.close()
        return _Worker(process, ours)

    def submit(self, job: Job) -> None:
        self._pending.append(job)

    def results(self) -> Iterator[tuple[Job, Any]]:
        finished: list[tuple[Job, Any]] = []
        while True:
            for worker in self._workers:  # first keep every worker busy, then hand out
                if worker.job is None and self._pending:
                    self._dispatch(worker)
            yield from finished
            finished.clear()
            busy = [w for w in self._workers if w.job is not None]
            if not busy:
                if self._pending:  # submitted while the last results were handed out
                    continue
                return
            wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
            for worker in busy:
                outcome = self._collect(worker)
                if outcome is not None:
                    finished.append(outcome)

    def _dispatch(self, worker: _Worker) -> None:
        elsewhere = {k for w in self._workers if w is not worker for k in w.warm}
        worker.job = take_next(self._pending, worker.warm, elsewhere)
        # a worker that died while idle is found dead by ``_collect``, as if running the job
        with contextlib.suppress(BrokenPipeError, ConnectionResetError):
            worker.conn.send((worker.job.fn, worker.job.args))

    def _collect(self, worker: _Worker) -> tuple[Job, Any] | None:
        """The finished job of ``worker`` and its value; None if it is still running, or
        died and its job is retried."""
        job = worker.job
        assert job is not None
        if not worker.conn.poll():
            if worker.process.is_alive():
                return None
            return self._died(worker, job)
        try:
            status, value = worker.conn.recv()
        except (EOFError, OSError):  # the connection closed: it died
            return self._died(worker, job)
        worker.job = None
        worker.warm.update(job.warm)
        if status == "raised":
            raise _rebuilt(value)
        return job, value

    def _died(self, worker: _Worker, job: Job) -> tuple[Job, Any] | None:
        self._replace(worker)
        worker.job = None
        self._attempts[job.key] += 1
        if self._attempts[job.key] < MAX_ATTEMPTS:
            self._pending.insert(0, job)
            return None
        return job, Died(f"worker process died {MAX_ATTEMPTS} times running it")

    def _replace(self, worker: _Worker) -> None:
        if worker.process.is_alive():  # its connection broke: it is of no use any more
            worker.process.kill()
        worker.process.join()
        worker.conn.close()
        fresh = self._start()
        worker.process, worker.conn, worker.warm = fresh.process, fresh.conn, set()

    def close(self) -> None:
        """Stop every worker: an idle one ends by itself, a busy one is terminated (its
        job is not wanted any more)."""
        self._pending.clear()
        for worker in self._workers:
            if worker.job is None:
                with contextlib.suppress(OSError):
                    worker.conn.send(None)
            else:
                worker.process.terminate()
        deadline = time.monotonic() + STOP_S
        for worker in self._workers:
            worker.process.join(timeout=max(0.0, deadline - time.monotonic()))
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()
            worker.conn.close()
        self._workers.clear()

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def local_runner(workers: int) -> InProcess | WorkerPool:
    """A pool of ``workers`` processes, or this process alone for ``workers`` <= 1."""
    return InProcess() if workers <= 1 else WorkerPool(workers)


def serve(conn: Connection, parent_pid: int) -> None:
    """A worker's life: run each ``(fn, args)`` received, send back ``("done", value)``
    or ``("raised", exception)``; end on ``None`` or when the parent's end closes."""
    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, _leave_to_parent)
    signal.signal(signal.SIGTERM, _exit_on_terminate)
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        fn, args = message
        try:
            reply: tuple[str, Any] = ("done", fn(*args))
        except Exception as exc:
            reply = ("raised", _portable(exc))
        try:
            conn.send(reply)
        except (BrokenPipeError, ConnectionResetError):
            return


def _leave_to_parent(signum: int, frame: FrameType | None) -> None:
    """A Ctrl-C reaches the whole process group: the parent acts on it, stopping us."""


def _exit_on_terminate(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


def _portable(exc: Exception) -> tuple[type[Exception], tuple[Any, ...], dict[str, Any]] | str:
    """An exception as (class, args, attributes), which unpickle even where the class's
    ``__init__`` takes other arguments than ``args``; its text if that does not pickle."""
    state = (type(exc), exc.args, dict(vars(exc)))
    try:
        pickle.loads(pickle.dumps(state))
    except Exception:
        return f"{type(exc).__name__}: {exc}"
    return state


def _rebuilt(value: tuple[type[Exception], tuple[Any, ...], dict[str, Any]] | str
             ) -> Exception:
    if isinstance(value, str):
        return RuntimeError(value)
    kind, args, attributes = value
    exc = kind.__new__(kind)
    exc.args = args
    vars(exc).update(attributes)
    return exc


def die_with_parent(parent_pid: int) -> None:
    """Make this process end when the process ``parent_pid`` (its parent) ends."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent_pid:  # the parent ended before prctl took effect
                os._exit(1)
            return
    threading.Thread(target=_watch, args=(parent_pid,), daemon=True,
                     name="lkbench-parent-watch").start()


def _watch(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(POLL_S)
    os._exit(1)
