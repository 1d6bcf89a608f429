"""Errors that the CLI reports as one line: exit code 2 for bad input, 1 for a run or a
write that cannot finish."""

from __future__ import annotations


class LkbenchError(Exception):
    """A user-facing error: bad input, failed design, unknown name.

    The message is a single line that names the source (file, key, argument); the CLI
    exits with ``exit_code``.
    """

    exit_code = 2


class RunFailed(LkbenchError):
    """A run that started but could not finish: divergence, non-finite state, instability.

    Not bad input, so the CLI exits with 1; sweeps record it as a failed run.
    """

    exit_code = 1


class WriteFailed(LkbenchError):
    """An output that could not be written for the system's reasons: a full disk, a file
    size limit, an I/O error. Not bad input, so the CLI exits with 1; nothing partial is
    left behind (``lkbench.outputs``)."""

    exit_code = 1


class ConfigError(LkbenchError):
    """A configuration file or override that fails validation."""

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source = source
        self.key = key
        self.message = message
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {message}")
