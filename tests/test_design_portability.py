"""The four paper designs are the same under another BLAS kernel and under a 1e-9 nudge of
any design input (issue 22's acceptance).

Two fresh interpreters design ``heading_hinf`` and ``proposed_hinf`` for ``lane_change`` and
``circle_300``: one with the machine's OpenBLAS kernel, one with ``OPENBLAS_CORETYPE=Nehalem``
(SSE only: the oldest x86-64 kernel, safe on every x86-64 CPU). OpenBLAS names the kernel it
loaded (``OPENBLAS_VERBOSE=2``), so the test knows that the two runs differ. Every design
output must agree within ``REL``; with the SDP reconstruction γ_opt moved by 4e-4 and
|K(j100)| by 0.7 % here.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import re
import subprocess
import sys

import numpy as np
import pytest

from lkbench.control import hinf
from lkbench.scenario.config import load_scenario
from lkbench.sim.loop import controller_context
from lkbench.study.design import controller_gains

REL = 1e-5
"""Relative agreement [-] required of every design output."""
DESIGNS = """
import json
from lkbench.scenario.config import load_scenario
from lkbench.study.design import design_report, scenario_context
out = {}
for case in ("lane_change", "circle_300"):
    for name in ("heading_hinf", "proposed_hinf"):
        r = design_report(name, scenario_context(load_scenario(case), name))
        out[case + "/" + name] = {
            **{k: r[k] for k in ("backoff", "gamma_opt", "gamma", "closed_loop_hinf_norm",
                                 "paper_closed_loop_hinf_norm", "controller_order",
                                 "steady_y_cg_per_curvature_m2", "steady_psi_e_per_curvature_m",
                                 "vehicle_loop_slowest_mode_rad_s")},
            "gain": r["controller_gain"]["sigma_max"],
            "pole_magnitudes": sorted(abs(complex(*p)) for p in r["controller_poles"]),
        }
print(json.dumps(out))
"""

x86_64 = pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"),
                            reason="OPENBLAS_CORETYPE names x86-64 kernels")


def designs(kernel: str | None) -> tuple[dict, set[str]]:
    env = {**os.environ, "OPENBLAS_VERBOSE": "2"}
    if kernel:
        env["OPENBLAS_CORETYPE"] = kernel
    done = subprocess.run([sys.executable, "-c", DESIGNS], env=env, capture_output=True,
                          text=True, check=True, timeout=600)
    return json.loads(done.stdout), set(re.findall(r"Core: (\S+)", done.stderr))


@x86_64
def test_designs_agree_under_another_blas_kernel():
    native, native_cores = designs(None)
    nehalem, nehalem_cores = designs("Nehalem")
    assert nehalem_cores == {"Nehalem"}
    if native_cores == {"Nehalem"}:
        pytest.skip("this machine's kernel is Nehalem already")
    assert native.keys() == nehalem.keys()
    for design, outputs in native.items():
        for key, value in outputs.items():
            a, b = np.atleast_1d(value), np.atleast_1d(nehalem[design][key])
            assert a.shape == b.shape, (design, key)
            assert np.allclose(b, a, rtol=REL, atol=0.0), (design, key, a, b)


NUDGE = 1e-9
DESIGN_INPUTS = ("mass", "yaw_inertia", "a", "b", "cornering_stiffness_front",
                 "cornering_stiffness_rear", "speed", "preview_distance")
"""The inputs of a design (the single-track parameters, the speed and L)."""


def outputs(spec: hinf.DesignSpec) -> np.ndarray:
    """γ_opt, γ, the verified norm, |K(jω)| at five frequencies and the pole magnitudes."""
    result = hinf.design(spec)
    return np.array([result.gamma_opt, result.gamma, result.closed_loop_hinf_norm,
                     *controller_gains(result.controller, (0.01, 0.1, 1.0, 10.0, 100.0)),
                     *np.sort(np.abs(result.controller_poles))])


@pytest.mark.usefixtures("fresh_designs")
@pytest.mark.parametrize("name", ["heading_hinf", "proposed_hinf"])
def test_every_design_input_nudged_by_1e9_moves_no_output_beyond_1e5(name):
    spec = hinf.design_spec(name, controller_context(load_scenario("lane_change"), name))
    nominal = outputs(spec)
    for field in DESIGN_INPUTS:
        if field in ("speed", "preview_distance"):
            moved = dataclasses.replace(spec, **{field: getattr(spec, field) * (1 + NUDGE)})
        else:
            vehicle = dataclasses.replace(
                spec.vehicle, **{field: getattr(spec.vehicle, field) * (1 + NUDGE)})
            moved = dataclasses.replace(spec, vehicle=vehicle)
        change = np.max(np.abs(outputs(moved) / nominal - 1.0))
        assert change <= REL, (field, change)
