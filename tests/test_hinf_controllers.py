"""Design models, the registered H∞ controllers and the design report."""

from __future__ import annotations

import json
import time

import control as ct
import numpy as np
import pytest

from lkbench.control import hinf, plants
from lkbench.errors import ConfigError, LkbenchError
from lkbench.interfaces import Measurement
from lkbench.registry import ControllerContext, controller_factory
from lkbench.study import design
from lkbench.vehicle.params import load_vehicle_params

SPEED = 22.0
PREVIEW = 10.0
DT = 0.01


@pytest.fixture(scope="module")
def context() -> ControllerContext:
    return ControllerContext(load_vehicle_params(), SPEED, PREVIEW, DT)


def measurement(**values: float) -> Measurement:
    fields = dict(
        time=0.0,
        lateral_offset_cg=0.0,
        yaw_error_cg=0.0,
        preview_offset=0.0,
        preview_yaw_error=0.0,
        target_heading=0.0,
        preview_curvature=0.0,
        preview_distance=PREVIEW,
        speed=SPEED,
    )
    fields.update(values)
    return Measurement(**fields)


def test_steady_turn_yaw_error_matches_the_textbook_sideslip(context):
    """On a steady turn ψ_e = β + Lρ with β/ρ = b − m a u²/(2 C_r l) (per-tire C_r)."""
    v = context.vehicle
    beta_per_rho = v.b - v.mass * v.a * SPEED**2 / (2 * v.cornering_stiffness_rear * v.wheelbase)
    loop = design.curvature_responses(context)[hinf.PROPOSED]
    _, psi_per_rho = np.real(ct.dcgain(loop)).ravel()
    assert psi_per_rho == pytest.approx(PREVIEW + beta_per_rho, rel=1e-6)


def test_preview_offset_row_is_consistent_with_the_cg_row(context):
    """d/dt (y_cg + Lψ_e − ρL²/2) at constant ρ equals the Eq. 21 preview row."""
    cg = plants.proposed_model(context.vehicle, SPEED, PREVIEW, "cg")
    preview = plants.proposed_model(context.vehicle, SPEED, PREVIEW, "preview")
    rate_of_y_e = cg.A[3] + PREVIEW * cg.A[2]
    assert np.allclose(rate_of_y_e, preview.A[3])
    assert cg.B[3, 0] + PREVIEW * cg.B[2, 0] == pytest.approx(preview.B[3, 0])


@pytest.mark.parametrize("name", [hinf.PROPOSED, hinf.HEADING])
def test_controller_steers_towards_the_lane(context, name):
    controller = controller_factory(name)(context)
    controller.reset()
    # lane 0.5 m to the left everywhere: held, the command must turn left
    reading = measurement(lateral_offset_cg=0.5, preview_offset=0.5, target_heading=0.05)
    deltas = [controller.update(reading, DT) for _ in range(200)]
    assert all(np.isfinite(deltas))
    assert deltas[-1] > 0.0


def test_design_is_cached(context):
    controller_factory(hinf.PROPOSED)(context)
    start = time.perf_counter()
    controller_factory(hinf.PROPOSED)(context)
    assert time.perf_counter() - start < 0.01


def test_wrong_step_is_refused(context):
    controller = controller_factory(hinf.HEADING)(context)
    with pytest.raises(LkbenchError, match="discretised"):
        controller.update(measurement(), 2 * DT)


def test_bad_option_names_the_key(context):
    bad = ControllerContext(context.vehicle, SPEED, PREVIEW, DT, {"offset_point": "rear"})
    with pytest.raises(ConfigError, match=r"controllers\.proposed_hinf\.offset_point"):
        controller_factory(hinf.PROPOSED)(bad)
    unknown = ControllerContext(context.vehicle, SPEED, PREVIEW, DT, {"gain": 1.0})
    with pytest.raises(ConfigError, match="gain"):
        controller_factory(hinf.HEADING)(unknown)


def test_design_report_and_figure(context, tmp_path):
    report = design.design_report(hinf.PROPOSED, context)
    for key in (
        "gamma_opt",
        "gamma",
        "closed_loop_hinf_norm",
        "controller_order",
        "closed_loop_stable",
        "closed_loop_poles",
        "solve_time_s",
    ):
        assert key in report
    assert report["closed_loop_stable"]
    assert report["closed_loop_hinf_norm"] <= report["gamma"] * (1 + 1e-3)
    assert report["gamma_opt"] == pytest.approx(475200.0, rel=1e-4)
    path = design.write_bode_figure(context, tmp_path / "fig6.png")
    assert path.stat().st_size > 10_000


def test_design_command(cli, tmp_path):
    result = cli("design", "heading_hinf", "--json", "--out", str(tmp_path))
    assert result.code == 0, result.err
    report = json.loads(result.out)
    assert report["closed_loop_stable"] and report["controller_order"] == 6
    assert (tmp_path / "circle_300_fig6_bode.png").exists()


def test_design_command_refuses_a_non_hinf_controller(cli, tmp_path):
    result = cli("design", "cubic", "--out", str(tmp_path))
    assert result.code == 2
    assert "not an H∞ controller" in result.err
