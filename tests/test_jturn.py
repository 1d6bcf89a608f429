"""J-turn: the multi-body model against the single-track model (paper Fig. 3)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from lkbench.maneuvers.jturn import check_agreement, run_study
from lkbench.vehicle.params import load_vehicle_params

# pytest-xdist runs this module on one worker, so that its module-scoped fixtures (seconds
# each) are built once, not once per worker (pyproject.toml: --dist loadgroup)
pytestmark = pytest.mark.xdist_group("jturn")


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("jturn")
    return run_study("jturn", out), out


def test_outputs_are_written(study: tuple[dict, Path]) -> None:
    summary, out = study
    assert json.loads((out / "jturn.json").read_text()) == summary
    assert (out / "fig3_jturn.png").stat().st_size > 10_000
    for case in ("34deg", "10deg"):
        for model in ("multibody", "single_track"):
            values = summary["cases"][case]["models"][model]
            assert set(values) >= {
                "yaw_rate_steady_deg_s",
                "ay_steady_m_s2",
                "yaw_rate_rise_time_s",
                "yaw_rate_peak_deg_s",
            }


def test_single_track_matches_the_closed_form_steady_state(study: tuple[dict, Path]) -> None:
    summary, _ = study
    p = load_vehicle_params()
    u = summary["speed_m_s"]
    for case in summary["cases"].values():
        delta = math.radians(case["steering_wheel_angle_deg"]) / p.steering_ratio
        ay = delta / (p.wheelbase / u**2 + p.understeer_gradient)
        values = case["models"]["single_track"]
        assert values["ay_steady_m_s2"] == pytest.approx(ay, rel=2e-3)
        assert values["yaw_rate_steady_deg_s"] == pytest.approx(math.degrees(ay / u), rel=2e-3)


def test_multibody_runs_are_clean(study: tuple[dict, Path]) -> None:
    summary, _ = study
    for case in summary["cases"].values():
        for label in ("multibody", "multibody_magic_formula", "multibody_fiala",
                      "multibody_linear_tires"):
            values = case["models"][label]
            assert values["loop_closure_max_m"] < 5e-4
            assert values["speed_error_max_m_s"] < 0.1


def test_acceptance_agreement_with_the_single_track_model(study: tuple[dict, Path]) -> None:
    """Issue 3: steady yaw rate and a_y within 5 % at 34 deg and 3 % at 10 deg, held by the
    multi-body car on the single-track model's tire law (linear, C_alpha at the static
    loads) and on the simple Magic Formula, and at 10 deg on the Fiala law."""
    summary, _ = study
    assert check_agreement(summary, {"34deg": 5.0, "10deg": 3.0},
                           ["multibody_linear_tires", "multibody_magic_formula"]) == []
    assert check_agreement(summary, {"10deg": 3.0}, ["multibody_fiala"]) == []


def test_the_default_pac2002_car_understeers_more_than_the_linear_model(
    study: tuple[dict, Path],
) -> None:
    """Issue 15: the default tire (PAC2002 from the .tir) adds what the linear single-track
    model lacks: the pneumatic trail (aligning-torque understeer, and the aligning moments
    steering the front wheels back through the compliance) and the degressive K_y(F_z)
    under load transfer. Measured -9.2 % (34 deg) and -5.2 % (10 deg) steady yaw rate and
    a_y; bands 10 % and 6 %, and less yaw, not more, in both cases."""
    summary, _ = study
    assert check_agreement(summary, {"34deg": 10.0, "10deg": 6.0}, ["multibody"]) == []
    for case in ("34deg", "10deg"):
        diff = summary["cases"][case]["difference_to_reference_pct"]["multibody"]
        assert diff["yaw_rate_steady_deg_s"] < -1.0 and diff["ay_steady_m_s2"] < -1.0


def test_34deg_with_the_fiala_law_leaves_the_linear_range(study: tuple[dict, Path]) -> None:
    """The Fiala law departs from linear already at small slip (loss ~ F/(3 mu Fz)): at
    34 deg it gives clearly less yaw than the linear models, and more so than at 10 deg
    (docs/model.md, J-turn)."""
    summary, _ = study
    diff = {
        case: summary["cases"][case]["difference_to_reference_pct"]["multibody_fiala"][
            "yaw_rate_steady_deg_s"
        ]
        for case in ("34deg", "10deg")
    }
    assert diff["34deg"] < -5.0 < diff["10deg"] < 0.0
    assert check_agreement(summary, {"34deg": 5.0}, ["multibody_fiala"]) != []


def test_cli_reports_a_bad_jturn_file_in_one_line(cli, tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "x"\nspeed_m_s = 22.0\nsteering_wheel_angles_deg = [10.0]\n'
        'duration_s = 1.0\nreference = "st"\n'
        '[[models]]\nlabel = "st"\nplant = "single_track"\n'
    )
    result = cli("jturn", str(bad), "--out", str(tmp_path))
    assert result.code == 2
    assert "steady window" in result.err and str(bad) in result.err
    assert not (tmp_path / "bad").exists()


def test_difference_to_reference_is_none_where_a_metric_is_undefined():
    """A NaN metric is written as null: the difference to the reference is then null, not
    a division by None."""
    from lkbench.maneuvers.jturn import percent_difference

    assert percent_difference(10.5, 10.0) == pytest.approx(5.0)
    assert percent_difference(None, 10.0) is None
    assert percent_difference(10.0, None) is None
    assert percent_difference(1.0, 0.0) is None
