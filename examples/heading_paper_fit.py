"""Fit the ``heading_paper_fit`` reference law to the paper's heading column, and measure it.

    python -m examples.heading_paper_fit [--plant single_track]

The law is delta = k beta_e / (1 + s/omega) (``lkbench/control/heading_fit.py``). It is
fitted on two numbers of the paper's heading-angle column, one parameter each:

1. k to the nominal circle offset |y_e mean| 0.2332 m (Tables 3-4): the lag has unit DC
   gain, so the steady offset depends on k alone. The paper prints offsets without a
   sign, and the offset passes through zero as k grows (a low gain needs a large steady
   beta_e and runs outside the curve, a high one runs inside towards the -2.23 m of
   pure beta_e regulation), so |y_e mean| = 0.2332 m has a root on each side; the fit
   takes the inside one (y_e mean = -0.2332 m), the one whose offset shrinks as added
   mass (more understeer) pushes the car outward, as the paper's mass rows do;
2. omega, with that k, to the delta STD under +-1 deg yaw noise, 0.0574 deg (Table 4),
   the mean over the noise seeds of ``scenarios/sweeps/paper_noise.toml``.

Both are roots of a monotone function found by Brent's method on ``circle_300`` (its
L = 37 m). The shipped defaults are the fit rounded to two significant digits. Then every
heading cell of Tables 1-4 is measured with the defaults, beside the paper's.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Any

import pandas as pd
from scipy.optimize import brentq

import lkbench
from lkbench.control.heading_fit import NAME, HeadingPaperFitOptions
from lkbench.study.leaderboard import markdown
from lkbench.study.report import paper_tables

CIRCLE = "circle_300"
CIRCLE_PREVIEW_M = 37.0
"""circle_300's preview distance [m]; the lane change is also run at it (the fit's L)."""
SEEDS = (0, 1, 2)
"""The noise seeds of ``scenarios/sweeps/paper_noise.toml``."""
GAIN_BRACKET = (0.15, 1.0)
LAG_BRACKET_RAD_S = (5.0, 100.0)
NOISE = (("position", "noise.position_m", (0.01, 0.02), "m"),
         ("yaw", "noise.yaw_deg", (1.0, 2.0), "deg"))


def paper_heading() -> dict[str, pd.DataFrame]:
    """The paper's heading-angle rows of Tables 1-4."""
    return {name: table[table["controller"] == "heading_hinf"].drop(columns="controller")
            for name, table in paper_tables().items()}


def metrics(scenario: str, gain: float, lag: float, plant: str,
            overrides: dict[str, Any] | None = None, seed: int | None = None) -> dict[str, Any]:
    """Metrics of one run of the law with gain ``gain`` [rad/rad] and lag ``lag`` [rad/s]."""
    options = {f"controllers.{NAME}.gain": gain, f"controllers.{NAME}.lag_rad_s": lag}
    return lkbench.run(scenario, controller=NAME, plant=plant, seed=seed,
                       overrides={**options, **(overrides or {})}).metrics


def noise_mean(gain: float, lag: float, plant: str, key: str, level: float) -> dict[str, float]:
    """δ STD [deg] and y_e mean [m] on the circle, mean over ``SEEDS``."""
    runs = [metrics(CIRCLE, gain, lag, plant, {key: level}, seed) for seed in SEEDS]
    return {m: sum(r[m] for r in runs) / len(runs) for m in ("delta_std_deg", "y_e_mean_m")}


@dataclass(frozen=True)
class Fit:
    """The fitted gain k [rad/rad] and lag omega [rad/s], and the two targets."""

    gain: float
    lag_rad_s: float
    offset_target_m: float
    std_target_deg: float


def fit(plant: str = "single_track") -> Fit:
    """k on the nominal circle offset, then omega on the ±1 deg yaw-noise δ STD."""
    paper = paper_heading()
    offset = float(paper["table2"]["y_e_mean_m"].iloc[0])
    yaw = paper["table4"][(paper["table4"]["noise"] == "yaw")
                          & (paper["table4"]["level"] == "±1 deg")]
    std = float(yaw["delta_std_deg"].iloc[0])
    lag_default = HeadingPaperFitOptions().lag_rad_s
    gain = brentq(lambda k: metrics(CIRCLE, k, lag_default, plant)["y_e_mean_m"] + offset,
                  *GAIN_BRACKET, xtol=1e-4)
    lag = brentq(lambda w: noise_mean(gain, w, plant, "noise.yaw_deg", 1.0)["delta_std_deg"]
                 - std, *LAG_BRACKET_RAD_S, xtol=1e-2)
    return Fit(gain, lag, offset, std)


def perturbation(kind: str, level: str) -> dict[str, float]:
    """The override of a Table 3 row: "+100 kg" of added mass at the CG, "-20 %" of
    cornering stiffness, "nominal"."""
    value = 0.0 if level == "nominal" else float(level.split()[0])
    if kind == "mass":
        return {"perturbation.added_mass_kg": value}
    return {"perturbation.cornering_stiffness_scale": 1.0 + value / 100.0}


def rounded(value: float, digits: int = 2) -> float:
    """``value`` to ``digits`` significant digits."""
    return round(value, digits - 1 - math.floor(math.log10(abs(value))))


def measure(plant: str = "single_track", gain: float | None = None,
            lag: float | None = None) -> pd.DataFrame:
    """Every heading cell of Tables 1-4: columns table, row, metric, fit (this law), paper.

    Table 1 at the circle's L = 37 m and at the lane change's own L; Tables 3-4 as the
    paper's sweeps (Table 4 the mean over ``SEEDS``).
    """
    defaults = HeadingPaperFitOptions()
    gain = defaults.gain if gain is None else gain
    lag = defaults.lag_rad_s if lag is None else lag
    paper = paper_heading()
    rows: list[dict[str, Any]] = []

    def add(table: str, row: str, measured: dict[str, Any], theirs: pd.Series) -> None:
        rows.extend({"table": table, "row": row, "metric": m, "fit": float(measured[m]),
                     "paper": float(theirs[m])} for m in theirs.index
                    if m not in ("perturbation", "noise", "level"))

    table1 = paper["table1"].iloc[0]
    add("table1", f"L = {CIRCLE_PREVIEW_M:g} m",
        metrics("lane_change", gain, lag, plant,
                {"control.preview_distance_m": CIRCLE_PREVIEW_M}), table1)
    lane_preview = lkbench.load_scenario("lane_change").spec.control.preview_distance_m
    add("table1", f"L = {lane_preview:g} m", metrics("lane_change", gain, lag, plant), table1)
    add("table2", "nominal", metrics(CIRCLE, gain, lag, plant), paper["table2"].iloc[0])
    table3 = paper["table3"].set_index(["perturbation", "level"])
    for (kind, level), theirs in table3.iterrows():
        add("table3", f"{kind} {level}",
            metrics(CIRCLE, gain, lag, plant, perturbation(kind, level)), theirs)
    table4 = paper["table4"].set_index(["noise", "level"])
    for kind, key, levels, unit in NOISE:
        for level in levels:
            theirs = table4.loc[(kind, f"±{level:g} {unit}")]
            add("table4", f"{kind} ±{level:g} {unit}",
                noise_mean(gain, lag, plant, key, level), theirs)
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="single_track")
    parser.add_argument("--no-fit", action="store_true", help="only measure the defaults")
    args = parser.parse_args()
    if not args.no_fit:
        result = fit(args.plant)
        print(f"k = {result.gain:.4f} rad/rad (|y_e mean| {result.offset_target_m} m), "
              f"omega = {result.lag_rad_s:.2f} rad/s (±1 deg yaw δ STD "
              f"{result.std_target_deg} deg); rounded: k = {rounded(result.gain):g}, "
              f"omega = {rounded(result.lag_rad_s):g} rad/s")
    print(markdown(measure(args.plant)))


if __name__ == "__main__":
    main()
