"""lkbench: a benchmark for lateral (lane-keeping) control of cars on a multi-body model.

The Python API (numpydoc in :mod:`lkbench.api`, a guide in ``docs/python-api.md``)::

    import lkbench
    result = lkbench.run("lane_change", controller="cubic", plant="single_track")
    result.metrics        # metric -> value, unit in the name
    result.timeseries     # pandas DataFrame, one row per control period
    result.plot()         # matplotlib Figure

Names are imported on first use, so ``import lkbench`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from lkbench._version import __version__
from lkbench.headless import prefer_egl

prefer_egl()  # before any lkbench module imports mujoco

if TYPE_CHECKING:
    from lkbench.api import RunResult, SweepResult, design, load_scenario, run, sweep
    from lkbench.registry import register_controller, register_plant

_API = {
    "RunResult": "lkbench.api",
    "SweepResult": "lkbench.api",
    "design": "lkbench.api",
    "load_scenario": "lkbench.api",
    "run": "lkbench.api",
    "sweep": "lkbench.api",
    "register_controller": "lkbench.registry",
    "register_plant": "lkbench.registry",
}

__all__ = [
    "RunResult",
    "SweepResult",
    "__version__",
    "design",
    "load_scenario",
    "register_controller",
    "register_plant",
    "run",
    "sweep",
]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'lkbench' has no attribute {name!r}")
