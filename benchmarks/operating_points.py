"""Both H∞ designs over a grid of operating points (a script, not a test):

    python benchmarks/operating_points.py [--markdown FILE]

For every speed u [m/s] × preview distance L [m] of ``SPEEDS`` × ``PREVIEWS`` (100 Hz,
the default vehicle and options), each design is made from a cold cache and reported:
the back-off it needed (0.05 is the design's own; more is the fallback of
``lkbench.control.hinf.FALLBACK_BACKOFFS``), whether the controller and the sampled-data
loop are stable, the verified norm over γ, the slowest mode of the vehicle's loop [rad/s]
and the CPU time [s]. A failed design is listed with its check. Prints a Markdown table
(docs/control.md carries it) and the count of failures.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lkbench.control import hinf
from lkbench.control.context import ControllerContext
from lkbench.errors import LkbenchError
from lkbench.study.design import design_report
from lkbench.vehicle.params import load_vehicle_params

SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0)
PREVIEWS = (10.0, 20.0, 37.0, 54.0, 65.0, 80.0)
CONTROL_DT = 0.01


def cell(name: str, speed: float, preview: float) -> tuple[str, bool]:
    """One design's summary and whether it passed every check."""
    hinf.clear_design_caches()
    context = ControllerContext(load_vehicle_params(), speed, preview, CONTROL_DT)
    start = time.process_time()
    try:
        report = design_report(name, context)
    except LkbenchError as exc:
        return f"FAIL {str(exc)[:60]}", False
    seconds = time.process_time() - start
    ok = bool(report["controller_stable"] and report["closed_loop_stable"]
              and report["sampled_loop_stable"]
              and report["closed_loop_hinf_norm"] <= report["gamma"])
    text = (f"{report['backoff']:g} / {report['closed_loop_hinf_norm'] / report['gamma']:.3f} / "
            f"{report['vehicle_loop_slowest_mode_rad_s']:.2f} / {seconds:.1f}")
    return text if ok else f"FAIL {text}", ok


def grid_table() -> tuple[str, int, int]:
    """(Markdown table, cells, failures)."""
    lines, cells, failures = [], 0, 0
    for name in (hinf.HEADING, hinf.PROPOSED):
        lines += [f"**{name}** (back-off / norm ÷ γ / slowest vehicle-loop mode [rad/s] / "
                  "CPU [s])", "",
                  "| u [m/s] | " + " | ".join(f"L = {p:g} m" for p in PREVIEWS) + " |",
                  "|---" * (len(PREVIEWS) + 1) + "|"]
        for speed in SPEEDS:
            row = []
            for preview in PREVIEWS:
                text, ok = cell(name, speed, preview)
                cells, failures = cells + 1, failures + (not ok)
                row.append(text)
            lines.append(f"| {speed:g} | " + " | ".join(row) + " |")
            print(lines[-1], flush=True)
        lines.append("")
    return "\n".join(lines), cells, failures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", type=Path, help="also write the table to this file")
    args = parser.parse_args()
    np.seterr(all="ignore")
    table, cells, failures = grid_table()
    summary = f"{cells} designs, {failures} failed"
    print(summary)
    if args.markdown:
        args.markdown.write_text(table + "\n" + summary + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
