"""The ``heading_paper_fit`` reference law: its discrete lag, its fit, and the figures of
docs/controllers.md (single-track plant)."""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path

import pandas as pd
import pytest

from examples.heading_paper_fit import fit, measure, paper_heading, rounded
from lkbench.control.heading_fit import HeadingPaperFitController, HeadingPaperFitOptions
from lkbench.errors import ConfigError
from lkbench.interfaces import Measurement
from lkbench.registry import CONTROLLERS, display_name
from lkbench.study.claims import FINDINGS, HEADING_FIT

pytestmark = pytest.mark.xdist_group("heading_paper_fit")

DOC = Path(__file__).resolve().parents[1] / "docs" / "controllers.md"
DT = 0.01


def reading(beta: float) -> Measurement:
    return Measurement(time=0.0, lateral_offset_cg=0.0, yaw_error_cg=0.0, preview_offset=0.0,
                       preview_yaw_error=0.0, target_heading=beta, preview_curvature=0.0,
                       preview_distance=37.0, speed=22.0)


def test_lag_has_its_pole_and_unit_dc_gain():
    options = HeadingPaperFitOptions(gain=0.5, lag_rad_s=20.0)
    law = HeadingPaperFitController(options)
    pole = math.exp(-20.0 * DT)
    first = law.update(reading(0.1), DT)
    assert first == pytest.approx((1 - pole) * 0.05, rel=1e-12)
    assert law.update(reading(0.1), DT) == pytest.approx(0.05 + pole * (first - 0.05), rel=1e-12)
    for _ in range(1000):
        steady = law.update(reading(0.1), DT)
    assert steady == pytest.approx(0.05, rel=1e-12)
    law.reset()
    assert law.update(reading(0.0), DT) == 0.0


def test_registered_labelled_and_options_validated():
    assert "heading_paper_fit" in CONTROLLERS
    assert "not H∞" in display_name("heading_paper_fit")
    with pytest.raises(ConfigError, match="gain"):
        import lkbench
        lkbench.run("circle_300", controller="heading_paper_fit", plant="single_track",
                    overrides={"controllers.heading_paper_fit.gain": -1.0})


@pytest.fixture(scope="module")
def fitted():
    return fit()


def test_defaults_are_the_fit_to_three_digits(fitted):
    defaults = HeadingPaperFitOptions()
    assert rounded(fitted.gain, 3) == defaults.gain
    assert rounded(fitted.lag_rad_s, 3) == defaults.lag_rad_s
    paper = paper_heading()
    assert fitted.offset_target_m == paper["table2"]["y_e_mean_m"].iloc[0]


@pytest.fixture(scope="module")
def measured() -> pd.DataFrame:
    return measure()


def doc_rows() -> pd.DataFrame:
    """The measured table of docs/controllers.md (the lines after its marker)."""
    text = DOC.read_text(encoding="utf-8").split("<!-- heading_paper_fit table -->", 1)[1]
    lines = list(itertools.takewhile(lambda line: line.startswith("|"),
                                     text.strip().splitlines()))[2:]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    frame = pd.DataFrame(cells, columns=["table", "row", "metric", "fit", "paper"])
    return frame.astype({"fit": float, "paper": float})


def test_doc_table_is_the_measurement(measured):
    doc = doc_rows()
    assert list(doc["row"]) == list(measured["row"])
    assert list(doc["metric"]) == list(measured["metric"])
    for column in ("fit", "paper"):
        for shown, value in zip(doc[column], measured[column], strict=True):
            assert shown == pytest.approx(value, rel=2e-3, abs=1e-5), column


def test_trends_the_doc_states(measured):
    """Offsets: inside the curve at nominal; added mass moves the car outward, through
    zero between +300 and +400 kg (|y_e mean| falls, then rises again; the paper's falls to
    +400 kg and rises to +500 kg);
    |y_e mean| rises with cornering stiffness as in the paper; yaw noise δ STD within
    5 % of the paper at ±1 deg (fitted) and 15 % at ±2 deg."""
    offsets = measured[(measured["table"] == "table3") & (measured["metric"] == "y_e_mean_m")]
    mass = offsets[offsets["row"].str.startswith("mass")]
    signs = [math.copysign(1.0, v) for v in mass["fit"]]
    assert signs == [-1, -1, -1, -1, 1, 1]
    magnitude = mass["fit"].abs().tolist()
    assert magnitude[:4] == sorted(magnitude[:4], reverse=True) and magnitude[5] > magnitude[4]
    assert mass["paper"].tolist()[:5] == sorted(mass["paper"].tolist()[:5], reverse=True)
    assert mass["paper"].iloc[5] > mass["paper"].iloc[4]
    stiffness = offsets[offsets["row"].str.startswith("cornering")]
    assert stiffness["fit"].abs().is_monotonic_increasing
    assert stiffness["paper"].is_monotonic_increasing
    yaw = measured[measured["row"].str.startswith("yaw") & (measured["metric"] == "delta_std_deg")]
    ratio = (yaw["fit"] / yaw["paper"]).tolist()
    assert abs(ratio[0] - 1) < 0.05 and abs(ratio[1] - 1) < 0.15


def test_doc_states_the_targets_and_defaults():
    text = " ".join(DOC.read_text(encoding="utf-8").split())
    defaults = HeadingPaperFitOptions()
    assert f"k = {defaults.gain:g} rad/rad" in text
    assert f"ω = {defaults.lag_rad_s:g} rad/s" in text
    paper = paper_heading()
    table4 = paper["table4"]
    std = table4[(table4["noise"] == "yaw") & (table4["level"] == "±1 deg")]["delta_std_deg"]
    assert f"{paper['table2']['y_e_mean_m'].iloc[0]:g} m" in text
    assert f"{std.iloc[0]:g}°" in text
    assert re.search(r"`heading_paper_fit` \|", text)


def test_results_page_carries_the_finding():
    """docs/results.md's "Other findings" is FINDINGS verbatim, the fit's among them."""
    text = (DOC.parent / "results.md").read_text(encoding="utf-8")
    assert HEADING_FIT in FINDINGS and f"- {HEADING_FIT}" in text
