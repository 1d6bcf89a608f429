"""Calls into user code (plugin controllers and plants): whatever goes wrong inside is one
line.

User code can raise anything, ``SystemExit`` and ``KeyboardInterrupt`` included.
:func:`guarded` turns each into one :class:`LkbenchError` of the class the caller names
(``RunFailed`` inside a run, so that a sweep records that run as failed and goes on),
with a one-line reason that names the call. An ``LkbenchError`` raised by the user code
itself (e.g. a ``ConfigError`` from validating its options) passes unchanged.

A ``KeyboardInterrupt`` is the user's Ctrl-C when a SIGINT reached this process while
the call ran: a process-wide SIGINT handler, installed on first use in the main thread,
counts the signals and then does what the handler before it did. Such an interrupt is
re-raised, and so is every ``KeyboardInterrupt`` while another handler has replaced the
counting one (then it cannot be told apart: a Ctrl-C is never swallowed). Any other
``KeyboardInterrupt`` was raised by the user code and is its failure. (In other threads
no signal handler runs, and a process that ignores SIGINT -- a shell's background job --
gets no Ctrl-C: there every ``KeyboardInterrupt`` is the user code's.)
"""

from __future__ import annotations

import os
import signal
import threading
from types import FrameType, TracebackType
from typing import Any

from lkbench.errors import LkbenchError

MAX_REASON = 300
"""Characters of an exception's message kept in the one-line reason."""


class _Interrupts:
    """Counts the SIGINTs delivered to this process (see the module docstring)."""

    def __init__(self) -> None:
        self.count = 0
        self.installed = False
        self._previous: Any = None
        self._handler = self._handle  # one bound method, so that ``is`` recognises it

    def install(self) -> None:
        """Put the counting handler in front of the current one (main thread only; not
        over SIG_IGN, where no signal can raise anything)."""
        if threading.current_thread() is not threading.main_thread():
            return
        current = signal.getsignal(signal.SIGINT)
        if current is signal.SIG_IGN or current is None:
            return
        if current is not self._handler:
            self._previous = current
            signal.signal(signal.SIGINT, self._handler)
        self.installed = True

    def counting(self) -> bool:
        """Whether the counting handler is (still) the one Python calls for SIGINT."""
        return signal.getsignal(signal.SIGINT) is self._handler

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.count += 1
        previous = self._previous
        if callable(previous):
            previous(signum, frame)
        else:  # SIG_DFL: terminate as the default action would
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGINT)


_INTERRUPTS = _Interrupts()


def describe(exc: BaseException) -> str:
    """``Type: message`` of an exception on one line, the message cut at ``MAX_REASON``."""
    message = " ".join(str(exc).split())
    if len(message) > MAX_REASON:
        message = message[:MAX_REASON] + "..."
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


class guarded:
    """``with guarded("controller 'x': update()", RunFailed, at=t): ...``

    Any exception raised in the block becomes ``error(f"{what} at t={at} s raised Type:
    message")`` (without the time if ``at`` is None); an ``LkbenchError`` and the
    ``KeyboardInterrupt`` of a real SIGINT pass unchanged. Cheap on the way in (it runs
    twice per control period): the message is made only on failure.
    """

    __slots__ = ("_count", "at", "error", "what")

    def __init__(
        self, what: str, error: type[LkbenchError] = LkbenchError, at: float | None = None
    ) -> None:
        self.what = what
        self.error = error
        self.at = at
        self._count = 0

    def __enter__(self) -> guarded:
        if not _INTERRUPTS.installed:
            _INTERRUPTS.install()
        self._count = _INTERRUPTS.count
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if exc is None or isinstance(exc, LkbenchError):
            return
        if isinstance(exc, KeyboardInterrupt) and _real_interrupt(self._count):
            return  # the user pressed Ctrl-C while the call ran: it goes on
        raise self.error(f"{where(self.what, self.at)} raised {describe(exc)}") from None


def where(what: str, at: float | None) -> str:
    """``what`` with the run time ``at`` [s], if given."""
    return what if at is None else f"{what} at t={at:.3f} s"


def _real_interrupt(count: int) -> bool:
    """A KeyboardInterrupt is the user's when a SIGINT arrived since ``count`` was read, or
    when that cannot be told (another handler replaced the counting one): never swallow a
    Ctrl-C. In other threads than the main one no signal handler runs, and while SIGINT is
    ignored (a shell starts its background jobs so) no Ctrl-C can raise anything."""
    if threading.current_thread() is not threading.main_thread():
        return False
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        return False
    return _INTERRUPTS.count != count or not _INTERRUPTS.counting()
