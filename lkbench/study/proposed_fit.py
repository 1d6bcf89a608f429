"""The one free parameter of the proposed H∞ design, fitted to the paper's Table 1 row.

The proposed design's bound is pinned at DC (γ_opt = W_ψe(0) |ψ_e,ss/ρ|, docs/control.md),
so it leaves the controller free; the member is the central controller of the plant with
W_ye × ``offset_emphasis`` (k). As the cubic rows calibrate the preview distance, the
proposed lane-change row calibrates k: the least root-mean-square relative residual
r = model / paper − 1 over Table 1's five metrics, by golden-section search on log k over
``BRACKET`` (the lane change as the shipped scenario poses it, on ``single_track``), the
result rounded to ``DIGITS`` significant digits and evaluated there. Deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from lkbench.control.hinf import PROPOSED
from lkbench.data import paper_dir
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import RunSetup
from lkbench.sim.runner import run_one

METRICS = ("delta_max_deg", "t_s_s", "y_e_max_m", "yaw_rate_max_deg_s", "a_y_max_m_s2")
BRACKET = (1.0, 1000.0)
"""Search interval of k [-]."""
ITERATIONS = 24
"""Golden-section steps (the bracket shrinks by 0.618 each: to 1e-5 of its log width)."""
DIGITS = 2
"""Significant digits of the reported k (the fit's optimum is flat)."""


@dataclass(frozen=True)
class EmphasisFit:
    """The fitted k, its RMS relative residual and the model and paper values per metric."""

    offset_emphasis: float
    rms_residual: float
    model: dict[str, float]
    paper: dict[str, float]

    def table(self) -> pd.DataFrame:
        """One row per metric: paper, model, residual."""
        return pd.DataFrame(
            {
                "metric": list(METRICS),
                "paper": [self.paper[m] for m in METRICS],
                "model": [self.model[m] for m in METRICS],
                "residual": [self.model[m] / self.paper[m] - 1.0 for m in METRICS],
                "offset_emphasis": self.offset_emphasis,
            }
        )


def paper_row() -> dict[str, float]:
    """The paper's Table 1 values of the proposed controller."""
    table = pd.read_csv(paper_dir() / "table1.csv").set_index("controller")
    return {m: float(table.loc[PROPOSED, m]) for m in METRICS}


def lane_change_metrics(offset_emphasis: float, plant: str = "single_track") -> dict[str, float]:
    """Table 1's metrics of ``proposed_hinf`` with ``offset_emphasis`` on the lane change."""
    scenario = load_scenario(
        "lane_change", [f"controllers.{PROPOSED}.offset_emphasis={offset_emphasis!r}"]
    )
    metrics = run_one(scenario, RunSetup(plant, PROPOSED, 0)).metrics
    return {m: float(metrics[m]) for m in METRICS}


def rms_residual(model: dict[str, float], paper: dict[str, float]) -> float:
    """√(mean of (model/paper − 1)²) over ``METRICS``."""
    return math.sqrt(sum((model[m] / paper[m] - 1.0) ** 2 for m in METRICS) / len(METRICS))


def fit_offset_emphasis(plant: str = "single_track") -> EmphasisFit:
    """Golden-section search of log k on ``BRACKET`` for the least ``rms_residual``."""
    paper = paper_row()

    def cost(log_k: float) -> float:
        return rms_residual(lane_change_metrics(math.exp(log_k), plant), paper)

    low, high = (math.log(b) for b in BRACKET)
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    left, right = high - ratio * (high - low), low + ratio * (high - low)
    cost_left, cost_right = cost(left), cost(right)
    for _ in range(ITERATIONS):
        if cost_left <= cost_right:
            high, right, cost_right = right, left, cost_left
            left = high - ratio * (high - low)
            cost_left = cost(left)
        else:
            low, left, cost_left = left, right, cost_right
            right = low + ratio * (high - low)
            cost_right = cost(right)
    best = float(f"{math.exp((low + high) / 2.0):.{DIGITS}g}")
    model = lane_change_metrics(best, plant)
    return EmphasisFit(best, rms_residual(model, paper), model, paper)
