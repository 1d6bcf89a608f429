"""Worker processes that end with the sweep that started them.

A sweep's local pool starts its workers with :func:`die_with_parent` as initializer, so
that a sweep killed outright (SIGKILL, the out-of-memory killer) leaves no worker behind:
on Linux the kernel sends the worker SIGKILL when its parent ends
(``prctl(PR_SET_PDEATHSIG)``); elsewhere a daemon thread polls the parent's process id
every ``POLL_S`` seconds. The pool's resource tracker ends by itself once the sweep and
its workers are gone (its pipe closes).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
"""From <linux/prctl.h>."""
POLL_S = 0.5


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
