"""The baselines' own preview: a preview time, turned into a distance by the speed.

The paper's preview distance L (``control.preview_distance_m``) is calibrated for its
cubic-curve controller; a baseline that read its look-ahead signals there would act on a
lane change L/u seconds (2.5 s at L = 54 m, 22 m/s) before the car reaches it. Each
baseline therefore reads ahead over its own preview time T_p [s] instead, so that its
anticipation is the same in seconds at every speed: L_b = u T_p (docs/controllers.md).
"""

from __future__ import annotations


def preview_distance(speed: float, preview_time: float) -> float:
    """Preview distance [m] covered in ``preview_time`` [s] at ``speed`` [m/s]."""
    return speed * preview_time
