"""Golden comparison: tolerances, missing and extra rows and metrics."""

import math
from pathlib import Path

import pandas as pd
import pytest

from lkbench.study.golden import compare, read_golden, tables_to_json

GOLDEN = {"table1": [{"controller": "cubic", "delta_max_deg": 1.0, "t_s_s": 2.5},
                     {"controller": "proposed_hinf", "delta_max_deg": 4.0, "t_s_s": None}]}


def _copy():
    return {k: [dict(r) for r in v] for k, v in GOLDEN.items()}


def test_identical_tables_pass():
    assert compare(_copy(), GOLDEN) == []


def test_a_moved_metric_is_named():
    new = _copy()
    new["table1"][0]["delta_max_deg"] = 1.001
    (diff,) = compare(new, GOLDEN)
    assert (diff.table, diff.metric) == ("table1", "delta_max_deg")
    assert "controller=cubic" in str(diff) and "1.0 -> 1.001" in str(diff)


def test_tolerances():
    new = _copy()
    new["table1"][0]["delta_max_deg"] = 1.0 + 5e-6  # within rel 1e-5
    new["table1"][0]["t_s_s"] = 2.51  # one control period
    assert compare(new, GOLDEN) == []
    new["table1"][0]["t_s_s"] = 2.52
    assert [d.metric for d in compare(new, GOLDEN)] == ["t_s_s"]


def test_nan_equals_only_nan():
    new = _copy()
    new["table1"][1]["t_s_s"] = 3.0
    assert [d.metric for d in compare(new, GOLDEN)] == ["t_s_s"]


def test_missing_and_extra_rows_and_metrics_fail():
    new = _copy()
    del new["table1"][1]
    new["table1"].append({"controller": "stanley", "delta_max_deg": 1.0, "t_s_s": 1.0})
    del new["table1"][0]["t_s_s"]
    new["table1"][0]["extra_metric"] = 1.0
    messages = sorted(str(d) for d in compare(new, GOLDEN))
    assert any("controller=proposed_hinf: *: row missing" in m for m in messages)
    assert any("controller=stanley: *: extra row" in m for m in messages)
    assert any("t_s_s: metric missing from the regenerated results" in m for m in messages)
    assert any("extra_metric: metric missing from the golden file" in m for m in messages)
    assert compare({}, GOLDEN)[0].message == "table missing from the regenerated results"


def test_tables_to_json_turns_nan_into_null():
    table = pd.DataFrame({"controller": ["cubic"], "t_s_s": [math.nan]})
    assert tables_to_json({"t": table}) == {"t": [{"controller": "cubic", "t_s_s": None}]}


def test_a_long_table_names_the_moved_metric_of_its_row():
    """The manoeuvres' table has a row per (maneuver, model, metric) and one value."""
    golden = {"maneuvers": [
        {"maneuver": "iso4138_constant_radius", "model": model, "metric": metric, "value": v}
        for model, metric, v in (("multibody", "understeer_gradient_rad_m_s2", 0.0041848),
                                 ("single_track", "understeer_gradient_rad_m_s2", 0.0041795),
                                 ("multibody", "sideslip_gradient_rad_m_s2", -0.0042581))]}
    new = {"maneuvers": [dict(r) for r in golden["maneuvers"]]}
    assert compare(new, golden) == []
    new["maneuvers"][1]["value"] = 0.0041800
    (diff,) = compare(new, golden)
    assert "model=single_track, metric=understeer_gradient_rad_m_s2" in str(diff)
    assert diff.metric == "value"


def test_a_long_table_takes_the_tolerance_of_the_metric_it_names():
    golden = {"maneuvers": [{"maneuver": "m", "model": "x", "metric": metric, "value": 0.56}
                            for metric in ("left.yaw_rate_peak_response_time_s",
                                           "left.yaw_rate_response_time_s")]}
    new = {"maneuvers": [dict(r, value=0.57) for r in golden["maneuvers"]]}
    (diff,) = compare(new, golden)  # one sample for a peak instant, not for the 90 % time
    assert "metric=left.yaw_rate_response_time_s" in str(diff)


def _rows(values: dict[tuple[str, str], float]) -> dict[tuple[str, str, str], float | None]:
    """(row key, metric) -> value, as rows of table2."""
    return {("table2", row, metric): v for (row, metric), v in values.items()}


def test_derived_tolerances_are_relative_above_the_noise_and_absolute_at_it():
    from lkbench.study.golden import SAFETY, derive_tolerances

    default = _rows({("controller=cubic", "delta_std_deg"): 5.8e-5,
                     ("controller=heading", "delta_std_deg"): 0.2,
                     ("controller=cubic", "y_e_mean_m"): 0.5})
    sparse = _rows({("controller=cubic", "delta_std_deg"): 9.0e-5,  # +55 %: numerical noise
                    ("controller=heading", "delta_std_deg"): 0.2 * (1 + 1e-4),
                    ("controller=cubic", "y_e_mean_m"): 0.5})
    nudged = _rows({("controller=cubic", "delta_std_deg"): 5.8e-5,
                    ("controller=heading", "delta_std_deg"): 0.2 * (1 - 3e-4),  # the larger
                    ("controller=cubic", "y_e_mean_m"): 0.5})
    tolerances = derive_tolerances(default, [sparse])
    assert derive_tolerances(default, [sparse, nudged])[
        "table2: controller=heading: delta_std_deg"].relative == pytest.approx(SAFETY * 3e-4)
    noise = tolerances["table2: controller=cubic: delta_std_deg"]
    assert noise.absolute == pytest.approx(SAFETY * 3.2e-5) and noise.relative == 1e-5
    assert tolerances["table2: controller=heading: delta_std_deg"].relative == pytest.approx(
        SAFETY * 1e-4)
    assert tolerances["table2: controller=cubic: y_e_mean_m"].relative == 1e-5  # identical
    # the noise row passes at +55 %, a 2 % move of the other does not
    golden = {"table2": [{"controller": "cubic", "delta_std_deg": 5.8e-5},
                         {"controller": "heading", "delta_std_deg": 0.2}]}
    moved = {"table2": [{"controller": "cubic", "delta_std_deg": 9.0e-5},
                        {"controller": "heading", "delta_std_deg": 0.204}]}
    diffs = compare(moved, golden, tolerances)
    assert [(d.row, d.metric) for d in diffs] == [("controller=heading", "delta_std_deg")]


def test_a_malformed_tolerances_file_is_one_line(tmp_path):
    from lkbench.errors import LkbenchError
    from lkbench.study.golden import Tolerance, read_tolerances, write_tolerances

    path = tmp_path / "tolerances.json"
    write_tolerances({"t_s_s": Tolerance(0.011, 1e-5)}, path)
    assert read_tolerances(path) == {"t_s_s": Tolerance(0.011, 1e-5)}
    path.write_text('{"t_s_s": {"abs": -1, "rel": 0}}')
    with pytest.raises(LkbenchError, match=r"tolerances.json: t_s_s: expected"):
        read_tolerances(path)


def test_the_shipped_tables_are_those_of_the_golden_run():
    """results/tables/*.csv, what a reader of the repository sees, hold the golden metrics
    to the last bit: both are written by the same `lkbench reproduce --update-golden`."""
    results = Path(__file__).resolve().parents[1] / "results"
    golden = read_golden(results / "golden" / "metrics.json")
    shipped = tables_to_json({name: pd.read_csv(results / "tables" / f"{name}.csv")
                              for name in golden})
    moved = [(name, i) for name in golden for i, (row, kept) in
             enumerate(zip(shipped[name], golden[name], strict=True)) if row != kept]
    assert moved == [], "results/tables differ from results/golden (rows): regenerate both"
