"""Shared fixtures: run the CLI in-process and capture its exit code and output."""

from __future__ import annotations

import signal
import sys
from dataclasses import dataclass

import pytest

from lkbench.cli import main

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    # A shell starts its background jobs with SIGINT ignored, and processes inherit that.
    # The Ctrl-C tests send real SIGINTs, to this process and to the commands it starts:
    # they test the interactive default, which Python installs when SIGINT is not ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)


@dataclass
class CliResult:
    code: int
    out: str
    err: str


@pytest.fixture
def cli(monkeypatch, capsys):
    """Call ``cli("run", "lane_change", ...)`` like the console script."""

    def invoke(*args: str) -> CliResult:
        monkeypatch.setattr(sys, "argv", ["lkbench", *args])
        try:
            main()
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return invoke


@pytest.fixture
def fresh_designs():
    """Empty the H-infinity design caches before and after a test: they are keyed by the
    design's inputs (DesignSpec), which do not hold the weights a test may patch."""
    from lkbench.control import hinf

    hinf.clear_design_caches()
    yield
    hinf.clear_design_caches()

