"""An example controller plugin: proportional-derivative steering on the preview offset.

Run it without installing anything (from the repository root; lkbench imports plugins
from the Python path, never from the current directory on its own):

    PYTHONPATH=. lkbench run lane_change --controller examples.preview_pd:PreviewPD

or register it for good in your package's ``pyproject.toml``:

    [project.entry-points."lkbench.controllers"]
    preview_pd = "examples.preview_pd:PreviewPD"

A plugin is any callable that takes an ``lkbench.registry.ControllerContext`` and returns
an object with ``reset()`` and ``update(measurement, dt) -> road-wheel angle [rad]``.
Options come from the scenario's ``[controllers."examples.preview_pd:PreviewPD"]`` table.
"""

from __future__ import annotations

from lkbench.interfaces import Measurement
from lkbench.registry import ControllerContext
from lkbench.validation import StrictModel, validate


class PreviewPDOptions(StrictModel):
    """Gains: road-wheel angle per metre of preview offset, per m/s of its rate."""

    kp_rad_m: float = 0.03
    kd_rad_s_m: float = 0.012


class PreviewPD:
    """delta = kp * Y_e + kd * dY_e/dt, with Y_e the look-ahead lateral offset."""

    def __init__(self, context: ControllerContext) -> None:
        options = validate(PreviewPDOptions, context.options, context.source,
                           'controllers."examples.preview_pd:PreviewPD"')
        self.kp = options.kp_rad_m
        self.kd = options.kd_rad_s_m
        self._last: float | None = None

    def reset(self) -> None:
        self._last = None

    def update(self, measurement: Measurement, dt: float) -> float:
        offset = measurement.preview_offset
        rate = 0.0 if self._last is None else (offset - self._last) / dt
        self._last = offset
        return self.kp * offset + self.kd * rate
