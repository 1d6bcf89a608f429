"""The proposed design's offset emphasis k, fitted to the paper's Table 1 row (docs/control.md)."""

from __future__ import annotations

import pytest

from lkbench.control import hinf
from lkbench.study import proposed_fit

pytestmark = pytest.mark.xdist_group("proposed_fit")

RESIDUALS = {"delta_max_deg": 0.165, "t_s_s": 0.163, "y_e_max_m": 0.151,
             "yaw_rate_max_deg_s": -0.046, "a_y_max_m_s2": 0.322}
"""Model/paper − 1 at the default k, as docs/control.md quotes them."""


@pytest.fixture(scope="module")
def paper() -> dict[str, float]:
    return proposed_fit.paper_row()


def cost(k: float, paper: dict[str, float]) -> float:
    return proposed_fit.rms_residual(proposed_fit.lane_change_metrics(k), paper)


def test_default_emphasis_is_the_fit_and_its_residuals_are_documented(paper):
    k = hinf.OFFSET_EMPHASIS
    model = proposed_fit.lane_change_metrics(k)
    residuals = {m: model[m] / paper[m] - 1.0 for m in proposed_fit.METRICS}
    assert residuals == pytest.approx(RESIDUALS, abs=5e-4)
    here = proposed_fit.rms_residual(model, paper)
    assert here == pytest.approx(0.191, abs=5e-4)
    # a minimum at the reported two digits; the documented neighbours
    assert here < cost(k * 0.9, paper) and here < cost(k * 1.1, paper)
    assert cost(40.0, paper) == pytest.approx(0.193, abs=5e-4)
    assert cost(20.0, paper) == pytest.approx(0.227, abs=5e-4)


def test_the_paper_plant_alone_gives_a_mild_controller():
    """k = 1 (the paper's weights): δ max below 2°, t_s above 2.5 s (docs/control.md)."""
    model = proposed_fit.lane_change_metrics(1.0)
    assert model["delta_max_deg"] < 2.0 and model["t_s_s"] > 2.5
