"""The Python API in a few lines: run, compare, override, plot, register your own controller.

Run it from any directory (the scenarios and vehicle ship with the package):

    python examples/python_api.py [OUT_DIR]

It writes OUT_DIR/python_api_comparison.png (default: the current directory).
"""

from __future__ import annotations

import sys
from pathlib import Path

import lkbench
from lkbench.interfaces import Measurement
from lkbench.registry import ControllerContext


class PreviewP:
    """Proportional steering on the preview offset: δ = k Y_e (k in rad per metre)."""

    def __init__(self, context: ControllerContext) -> None:
        self.gain = 2.0 * context.vehicle.wheelbase / context.preview_distance**2

    def reset(self) -> None:
        """No internal state."""

    def update(self, measurement: Measurement, dt: float) -> float:
        return self.gain * measurement.preview_offset


def main(out_dir: Path) -> dict[str, dict[str, float]]:
    """Three controllers on the lane change (single-track plant); returns their metrics."""
    lkbench.register_controller("preview_p")(PreviewP)
    metrics = {}
    for name in ("cubic", "lqr", "preview_p"):
        result = lkbench.run("lane_change", controller=name, plant="single_track")
        metrics[name] = result.metrics
        print(f"{name:10s} " + "  ".join(f"{k} {v:.3g}" for k, v in result.metrics.items()))
    noisy = lkbench.run("circle_300", controller="cubic", plant="single_track",
                        overrides={"noise.yaw_deg": 1.0}, seed=3)
    print(f"circle_300 with ±1 deg yaw noise: δ STD {noisy.metrics['delta_std_deg']:.3f} deg")
    out_dir.mkdir(parents=True, exist_ok=True)
    figure = noisy.plot()
    figure.savefig(out_dir / "python_api_comparison.png", dpi=80)
    return metrics


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd())
