"""Tables 3-4 from synthetic aggregates: labels, order, mean and std over seeds."""

import numpy as np
import pandas as pd
import pytest

from lkbench.study.tables import markdown_robustness, stiffness_label, table3, table4


def _rows(key, values, controllers=("cubic", "proposed_hinf"), seeds=(0,)):
    rows = []
    for c in controllers:
        for v in values:
            for seed in seeds:
                rows.append({key: v, "controller": c, "seed": seed,
                             "delta_std_deg": 0.01 * v + seed, "y_e_mean_m": v / 10 + seed})
    return pd.DataFrame(rows)


def test_labels():
    assert [stiffness_label(s) for s in (0.8, 0.9, 1.0, 1.1, 1.2)] == [
        "-20 %", "-10 %", "nominal", "+10 %", "+20 %"]


def test_table3_order_and_levels():
    mass = _rows("perturbation.added_mass_kg", [0.0, 100.0])
    stiff = _rows("perturbation.cornering_stiffness_scale", [1.2, 0.8])
    t = table3(mass, stiff)
    assert list(t.columns) == ["perturbation", "level", "controller", "delta_std_deg",
                               "y_e_mean_m"]
    assert list(t["controller"]) == ["cubic"] * 4 + ["proposed_hinf"] * 4
    assert list(t["level"][:4]) == ["nominal", "+100 kg", "-20 %", "+20 %"]
    md = markdown_robustness(t, "perturbation", "T3", spread=False)
    assert "| mass | +100 kg | 1.0000 | 10.0000 | 1.0000 | 10.0000 |" in md


def test_table4_mean_and_std_over_seeds():
    nominal = pd.DataFrame({"controller": ["cubic", "proposed_hinf"],
                            "delta_std_deg": [0.0, 0.0], "y_e_mean_m": [0.5, 0.1]})
    noise = pd.concat([_rows("noise.position_m", [0.01], seeds=(0, 1, 2)),
                       _rows("noise.yaw_deg", [1.0], seeds=(0, 1, 2))])
    noise["noise.yaw_deg"] = noise.get("noise.yaw_deg")
    t = table4(nominal, noise)
    row = t[(t["noise"] == "yaw") & (t["level"] == "±1 deg") & (t["controller"] == "cubic")]
    assert row["delta_std_deg"].item() == pytest.approx(0.01 + 1.0)
    assert row["delta_std_deg_sd"].item() == pytest.approx(np.std([0, 1, 2], ddof=1))
    assert row["seeds"].item() == 3
    base = t[(t["noise"] == "position") & (t["level"] == "nominal")]
    assert list(base["y_e_mean_m"]) == [0.5, 0.1]
