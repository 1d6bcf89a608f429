"""The paper's qualitative claims, checked against regenerated tables.

Each claim is a function of the tables that returns whether it holds and the numbers
that decide it. ``docs/results.md`` lists them as reproduced or not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

PROPOSED, HEADING, CUBIC = "proposed_hinf", "heading_hinf", "cubic"


@dataclass(frozen=True)
class ClaimResult:
    key: str
    text: str
    holds: bool
    evidence: str


Tables = dict[str, pd.DataFrame]


def _by_controller(table: pd.DataFrame, metric: str) -> dict[str, float]:
    """metric by controller; a failed (diverged) run, NaN in the tables, counts as +inf."""
    values = table[metric].astype(float).fillna(np.inf)
    return dict(zip(table["controller"], values, strict=True))


def _shown(value: float) -> str:
    return "diverged" if np.isinf(value) else f"{value:.4g}"


def _extreme(
    tables: Tables,
    table: str,
    metrics: tuple[str, ...],
    who: str,
    largest: bool,
    absolute: bool = False,
) -> tuple[bool, str]:
    """Whether ``who`` has the largest (smallest) value of every metric in ``metrics``."""
    holds, evidence = True, []
    for metric in metrics:
        values = _by_controller(tables[table], metric)
        if absolute:
            values = {c: abs(v) for c, v in values.items()}
        pick = (max if largest else min)(values, key=lambda c: values[c])
        holds &= pick == who and np.isfinite(values[who])
        shown = ", ".join(f"{c} {_shown(v)}" for c, v in values.items())
        evidence.append(f"{'|' * absolute}{metric}{'|' * absolute}: {shown}")
    return holds, "; ".join(evidence)


def _trend(
    tables: Tables,
    table: str,
    group: str,
    name: str,
    controller: str,
    metric: str,
    increasing: bool,
) -> tuple[bool, str]:
    """Monotone trend of ``metric`` over the levels of one perturbation, in table order."""
    rows = tables[table]
    rows = rows[(rows[group] == name) & (rows["controller"] == controller)]
    values = rows[metric].astype(float).to_numpy()
    steps = np.diff(values)
    holds = bool(np.all(steps > 0) if increasing else np.all(steps < 0)) and values.size > 1
    shown = " → ".join(f"{v:.4g}" for v in values)
    return holds, f"{controller} {metric}: {shown}"


def _proposed_smallest_offset_everywhere(tables: Tables) -> tuple[bool, str]:
    worst = []
    holds = True
    for name, group in (("table3", "perturbation"), ("table4", "noise")):
        table = tables[name]
        for (g, level), rows in table.groupby([group, "level"], sort=False):
            values = _by_controller(rows, "y_e_mean_m")
            abs_values = {c: abs(v) for c, v in values.items()}
            if min(abs_values, key=abs_values.get) != PROPOSED:
                holds = False
                worst.append(f"{g} {level}")
    return holds, "all rows" if holds else "not at: " + ", ".join(worst)


def _noise_leaves_offset(tables: Tables) -> tuple[bool, str]:
    table = tables["table4"]
    spread = table.groupby(["noise", "controller"])["y_e_mean_m"].agg(lambda v: v.max() - v.min())
    holds = bool((spread < 0.01).all())
    return holds, "max change of y_e mean with noise: " + ", ".join(
        f"{n}/{c} {v:.4f} m" for (n, c), v in spread.items()
    )


def _yaw_noise_raises_steering(tables: Tables) -> tuple[bool, str]:
    rows = tables["table4"]
    rows = rows[rows["noise"] == "yaw"]
    parts, holds = [], True
    for controller, group in rows.groupby("controller", sort=False):
        values = group["delta_std_deg"].astype(float).to_numpy()
        holds &= bool(np.all(np.diff(values) > 0))
        parts.append(f"{controller}: " + " → ".join(f"{v:.4g}" for v in values))
    return holds, "δ STD over yaw-noise levels " + "; ".join(parts)


CLAIMS: list[tuple[str, str, Callable[[Tables], tuple[bool, str]]]] = [
    (
        "lane_change_settles_fastest",
        "Lane change: the proposed controller settles fastest (Table 1, t_s).",
        lambda t: _extreme(t, "table1", ("t_s_s",), PROPOSED, largest=False),
    ),
    (
        "lane_change_smallest_overshoot",
        "Lane change: the proposed controller has the smallest overshoot (Table 1, y_e max).",
        lambda t: _extreme(t, "table1", ("y_e_max_m",), PROPOSED, largest=False),
    ),
    (
        "lane_change_steers_most",
        "Lane change: the proposed controller steers most (Table 1, δ max) ...",
        lambda t: _extreme(t, "table1", ("delta_max_deg",), PROPOSED, largest=True),
    ),
    (
        "lane_change_largest_yaw_rate_and_ay",
        "... and has the largest yaw rate and lateral acceleration (Table 1, γ max, a_y max).",
        lambda t: _extreme(
            t, "table1", ("yaw_rate_max_deg_s", "a_y_max_m_s2"), PROPOSED, largest=True
        ),
    ),
    (
        "circle_smallest_offset",
        "Circular lane: the proposed controller has the smallest lateral offset "
        "(Table 2, |y_e mean|) — the paper's central claim.",
        lambda t: _extreme(t, "table2", ("y_e_mean_m",), PROPOSED, largest=False, absolute=True),
    ),
    (
        "smallest_offset_everywhere",
        "The proposed controller keeps the smallest |y_e mean| under every mass, "
        "cornering-stiffness and noise level (Tables 3-4).",
        _proposed_smallest_offset_everywhere,
    ),
    (
        "mass_cubic_steers_more",
        "More mass: the cubic-curve controller steers more (δ STD ↑) ...",
        lambda t: _trend(t, "table3", "perturbation", "mass", CUBIC, "delta_std_deg", True),
    ),
    (
        "mass_cubic_offset_grows",
        "... and its lateral offset grows (y_e mean ↑).",
        lambda t: _trend(t, "table3", "perturbation", "mass", CUBIC, "y_e_mean_m", True),
    ),
    (
        "mass_heading_offset_shrinks",
        "More mass: the heading-angle H∞ controller's lateral offset shrinks (y_e mean ↓).",
        lambda t: _trend(t, "table3", "perturbation", "mass", HEADING, "y_e_mean_m", False),
    ),
    (
        "mass_proposed_offset_shrinks",
        "More mass: the proposed controller's lateral offset shrinks (y_e mean ↓).",
        lambda t: _trend(t, "table3", "perturbation", "mass", PROPOSED, "y_e_mean_m", False),
    ),
    (
        "stiffness_cubic_steers_less",
        "Stiffer tires: the cubic-curve controller steers less (δ STD ↓).",
        lambda t: _trend(
            t, "table3", "perturbation", "cornering_stiffness", CUBIC, "delta_std_deg", False
        ),
    ),
    (
        "stiffness_heading_offset_grows",
        "Stiffer tires: the heading-angle controller's lateral offset grows (y_e mean ↑).",
        lambda t: _trend(
            t, "table3", "perturbation", "cornering_stiffness", HEADING, "y_e_mean_m", True
        ),
    ),
    (
        "stiffness_proposed_offset_grows",
        "Stiffer tires: the proposed controller's lateral offset grows (y_e mean ↑).",
        lambda t: _trend(
            t, "table3", "perturbation", "cornering_stiffness", PROPOSED, "y_e_mean_m", True
        ),
    ),
    (
        "stiffness_cubic_offset_shrinks",
        "Stiffer tires: the cubic-curve controller's lateral offset shrinks (y_e mean ↓; "
        "Table 3, against the paper's text which says offsets increase).",
        lambda t: _trend(
            t, "table3", "perturbation", "cornering_stiffness", CUBIC, "y_e_mean_m", False
        ),
    ),
    (
        "noise_leaves_offset",
        "Sensor noise hardly moves the lateral offset of any controller (< 0.01 m; Table 4).",
        _noise_leaves_offset,
    ),
    (
        "yaw_noise_raises_steering",
        "Yaw noise raises the steering activity of every controller (δ STD ↑; Table 4).",
        _yaw_noise_raises_steering,
    ),
]


HEADING_DIVERGED = (
    "heading_hinf diverges on the multi-body plant, on the lane change and on the circle "
    "(on the single-track plant on the lane change), so its rows are empty. The paper's "
    "heading-angle problem has no measurement-noise channel (D21 = 0) and W_βe asks for "
    "disturbance rejection up to 100 rad/s, so nothing bounds the controller's gain at "
    "high frequency (the verified design's gain and D_K are in docs/control.md). A step "
    "of the reference or the curve entry then drives the steering into its angle and rate "
    "limits, the loop opens and the controller's near-integrator winds up. The paper's "
    "heading controller steered gently (0.65° in its Table 1): a different reconstruction "
    "of an equally optimal γ, which the paper does not describe."
)

CLAIM_NOTES: dict[str, str] = {
    "lane_change_steers_most": (
        "The lane change is a 3.5 m step of the reference, and the kinematic cubic law "
        "answers it harder than the proposed controller does; the paper's cubic steered 1.2°, "
        "which needs a much longer preview distance than the 20 m used here (the paper gives "
        "none). A diverged heading run counts as unbounded steering."
    ),
    "lane_change_largest_yaw_rate_and_ay": (
        "Same cause: the cubic-curve run is the more aggressive one here. A diverged heading "
        "run counts as unbounded."
    ),
    "mass_cubic_steers_more": (
        "Without sensor noise the multi-body car corners perfectly steadily: the cubic law's "
        "δ STD is numerical noise (of order 1e-6 deg) without a trend. The paper's 0.015° "
        "cannot be a steady-state value of a noise-free loop; its model or window must have "
        "kept some oscillation."
    ),
    "mass_heading_offset_shrinks": HEADING_DIVERGED,
    "stiffness_heading_offset_grows": HEADING_DIVERGED,
    "mass_proposed_offset_shrinks": (
        "The signed offset moves outward with mass: mass added at the CG adds understeer, "
        "which pushes the car out, and the proposed controller corrects the CG offset only "
        "through a slow mode (docs/control.md) that does not settle within the steady window. "
        "Its nominal offset lies just inside the lane, where the paper's lay outside; the two "
        "designs settle on opposite sides, so the same push reads as opposite trends."
    ),
    "stiffness_proposed_offset_grows": (
        "Stiffer tires reduce understeer and pull the car to the inside; from nominal upwards "
        "the magnitude of the offset grows as in the paper, but inward, so the signed "
        "(outward-positive) trend is reversed: same cause as for mass."
    ),
    "noise_leaves_offset": (
        "It holds for the cubic and the proposed controllers (see the numbers); the heading "
        "controller diverged, so the claim cannot be checked for it."
    ),
    "yaw_noise_raises_steering": (
        "It holds for the cubic and the proposed controllers; the heading controller "
        "diverged, so the claim cannot be checked for it."
    ),
}
"""Why a claim is not reproduced, by claim key: the analysis of the measured results."""


def evaluate_claims(tables: Tables) -> list[ClaimResult]:
    results = []
    for key, text, check in CLAIMS:
        try:
            holds, evidence = check(tables)
        except (KeyError, ValueError) as exc:
            holds, evidence = False, f"cannot be evaluated: {exc}"
        results.append(ClaimResult(key, text, bool(holds), evidence))
    return results
