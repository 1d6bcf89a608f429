"""Characteristics of a step response (ISO 7401 terms), from sampled signals.

Times are measured from the reference instant ``t0`` at which the input (the
steering-wheel angle) reaches 50 % of its final value, as in ISO 7401:

- response time: ``t0`` to the first instant the response reaches 90 % of its
  steady-state value;
- peak response time: ``t0`` to the instant of the response's extreme value;
- overshoot: (peak - steady) / steady [-];
- rise time: first 10 % to first 90 % crossing of the steady-state value.

The steady-state value is the mean over a final window given by the caller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def first_crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time [s] at which ``y`` reaches ``level``; NaN if it never does.

    "Reaches" means y >= level for a level >= 0 and y <= level for a negative one; the
    instant is interpolated linearly between the samples around the crossing.
    """
    sign = 1.0 if level >= 0 else -1.0
    hits = np.flatnonzero(sign * y >= sign * level)
    if hits.size == 0:
        return math.nan
    k = int(hits[0])
    if k == 0:
        return float(t[0])
    return float(np.interp(sign * level, [sign * y[k - 1], sign * y[k]], [t[k - 1], t[k]]))


@dataclass(frozen=True)
class StepCharacteristics:
    """Step-response characteristics of one output signal (see the module docstring)."""

    steady: float
    response_time: float
    peak_response_time: float
    peak: float
    overshoot: float
    rise_time: float


def step_characteristics(
    t: np.ndarray, response: np.ndarray, t0: float, steady_from: float
) -> StepCharacteristics:
    """Characteristics of ``response`` [any unit] sampled at ``t`` [s].

    ``t0`` [s]: the 50 % input instant; ``steady_from`` [s]: start of the window whose
    mean is the steady-state value. The peak is searched from ``t0`` on.
    """
    steady = float(np.mean(response[t >= steady_from]))
    sign = 1.0 if steady >= 0 else -1.0
    after = t >= t0
    k_peak = int(np.flatnonzero(after)[np.argmax(sign * response[after])])
    peak = float(response[k_peak])
    t10 = first_crossing(t, response, 0.1 * steady)
    t90 = first_crossing(t, response, 0.9 * steady)
    return StepCharacteristics(
        steady=steady,
        response_time=t90 - t0,
        peak_response_time=float(t[k_peak]) - t0,
        peak=peak,
        overshoot=(peak - steady) / steady if steady != 0 else math.nan,
        rise_time=t90 - t10,
    )
