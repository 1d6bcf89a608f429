"""Linear design models of the lane-keeping loop and the generalized plants built from them.

Frames and signs follow ``lkbench.interfaces``: ISO 8855 vehicle axes (x forward, y
left), every lane signal is "lane relative to vehicle", positive to the left, so a
positive reading asks for a left (positive) road-wheel angle δ. The curvature
disturbance ρ [1/m] is positive for a left-hand bend. Derivations and every deviation
from the paper (Eqs. 20-22) are in ``docs/control.md``.

Single-track states: v [m/s] lateral velocity of the CG, γ [rad/s] yaw rate. Lane
states: ψ_e [rad] lane heading at the preview point minus vehicle yaw
(``Measurement.preview_yaw_error``); y_e [m] lateral offset of the lane (at the CG:
``lateral_offset_cg``, or at the preview point: ``preview_offset``); β_e [rad] target
heading (``target_heading``), linearised as Y_e / L.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np

from lkbench.control import weights
from lkbench.vehicle.linear_response import single_track_matrices
from lkbench.vehicle.params import VehicleParams

OffsetPoint = Literal["cg", "preview"]

DISTURBANCE = "rho"
STEERING = "delta"


@dataclass(frozen=True)
class GeneralizedPlant:
    """A generalized plant P for H∞ synthesis.

    ``system`` has inputs [w (disturbances), u (controls)] and outputs
    [z (performance), y (measurements)], in that order; the last ``ncon`` inputs are
    controls and the last ``nmeas`` outputs are measurements.
    """

    system: ct.StateSpace
    nmeas: int
    ncon: int




def proposed_model(
    vehicle: VehicleParams, speed: float, preview_distance: float, offset_point: OffsetPoint = "cg"
) -> ct.StateSpace:
    """Design model of the proposed controller.

    State [v, γ, ψ_e, y_e], inputs [ρ, δ], outputs [ψ_e, y_e].

    ψ_e' = uρ − γ. With ``offset_point`` "cg" (look-down, the paper's stated design):
    y_e' = −v + uψ_e − uLρ; with "preview" (the row printed in Eq. 21):
    y_e' = −v − Lγ + uψ_e.
    """
    u, length = speed, _positive_length(preview_distance)
    a2, b2 = single_track_matrices(vehicle, speed)
    a_mat = np.zeros((4, 4))
    a_mat[:2, :2] = a2
    a_mat[2, 1] = -1.0
    a_mat[3, 2] = u
    a_mat[3, 0] = -1.0
    b_mat = np.zeros((4, 2))
    b_mat[:2, 1:] = b2
    b_mat[2, 0] = u
    if offset_point == "cg":
        b_mat[3, 0] = -u * length
    elif offset_point == "preview":
        a_mat[3, 1] = -length
    else:
        raise ValueError(f"offset_point must be 'cg' or 'preview' (got {offset_point!r})")
    c_mat = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return ct.ss(
        a_mat,
        b_mat,
        c_mat,
        np.zeros((2, 2)),
        states=["v", "gamma", "psi_e", "y_e"],
        inputs=[DISTURBANCE, STEERING],
        outputs=["psi_e", "y_e"],
    )


def heading_model(vehicle: VehicleParams, speed: float, preview_distance: float) -> ct.StateSpace:
    """Design model of the heading-angle controller.

    State [v, γ, ψ_e, β_e], inputs [ρ, δ], output β_e.

    β_e ≈ Y_e/L with Y_e' = −v − Lγ + uψ_e, so β_e' = (−v − Lγ + uψ_e)/L; ψ_e' = uρ − γ.
    ψ_e is an unmeasured state: the paper's three states [v, γ, β_e] do not close.
    """
    u, length = speed, _positive_length(preview_distance)
    a2, b2 = single_track_matrices(vehicle, speed)
    a_mat = np.zeros((4, 4))
    a_mat[:2, :2] = a2
    a_mat[2, 1] = -1.0
    a_mat[3] = [-1.0 / length, -1.0, u / length, 0.0]
    b_mat = np.zeros((4, 2))
    b_mat[:2, 1:] = b2
    b_mat[2, 0] = u
    c_mat = np.array([[0.0, 0.0, 0.0, 1.0]])
    return ct.ss(
        a_mat,
        b_mat,
        c_mat,
        np.zeros((1, 2)),
        states=["v", "gamma", "psi_e", "beta_e"],
        inputs=[DISTURBANCE, STEERING],
        outputs=["beta_e"],
    )


def weighted_plant(
    model: ct.StateSpace,
    output_weights: Sequence[ct.LTI],
    input_weight: ct.LTI,
) -> GeneralizedPlant:
    """Generalized plant (Fig. 5, Eq. 22 corrected) of a model with inputs [ρ, δ].

    Performance z = [W_1 y_1, ..., W_k y_k, W_u δ]; measurements y = model outputs
    (no noise channel: D21 = 0). State order [model, output weights, input weight].
    """
    if model.ninputs != 2 or model.noutputs != len(output_weights):
        raise ValueError(
            f"model has {model.ninputs} inputs and {model.noutputs} outputs; expected "
            f"inputs [rho, delta] and one weight per output ({len(output_weights)} given)"
        )
    wy = ct.append(*[ct.ss(w) for w in output_weights])
    wu = ct.ss(input_weight)
    n, nwy, nwu, ny = model.nstates, wy.nstates, wu.nstates, model.noutputs
    a_mat = np.block(
        [
            [model.A, np.zeros((n, nwy)), np.zeros((n, nwu))],
            [wy.B @ model.C, wy.A, np.zeros((nwy, nwu))],
            [np.zeros((nwu, n)), np.zeros((nwu, nwy)), wu.A],
        ]
    )
    b_mat = np.vstack([model.B, wy.B @ model.D, np.hstack([np.zeros((nwu, 1)), wu.B])])
    c_mat = np.block(
        [
            [wy.D @ model.C, wy.C, np.zeros((ny, nwu))],
            [np.zeros((1, n)), np.zeros((1, nwy)), wu.C],
            [model.C, np.zeros((ny, nwy)), np.zeros((ny, nwu))],
        ]
    )
    d_mat = np.vstack([wy.D @ model.D, np.hstack([np.zeros((1, 1)), wu.D]), model.D])
    outputs = [f"z_{name}" for name in model.output_labels] + ["z_delta", *model.output_labels]
    system = ct.ss(a_mat, b_mat, c_mat, d_mat, inputs=list(model.input_labels), outputs=outputs)
    return GeneralizedPlant(system=system, nmeas=ny, ncon=1)


def with_measurement_noise(
    plant: GeneralizedPlant, amplitudes: Sequence[float]
) -> GeneralizedPlant:
    """The plant with a noise input per measurement: y_i += amplitudes[i] · n_i.

    ``amplitudes`` are in the units of each measurement (rad, m). The noise inputs are
    appended to the disturbances (before the controls), which makes D21 = [0, diag(amplitudes)]
    full row rank, so the Riccati route applies.
    """
    sys, nmeas, ncon = plant.system, plant.nmeas, plant.ncon
    if len(amplitudes) != nmeas or not all(a > 0.0 for a in amplitudes):
        raise ValueError(f"need {nmeas} positive noise amplitudes (got {list(amplitudes)})")
    nw = sys.ninputs - ncon
    nz = sys.noutputs - nmeas
    b_mat = np.hstack([sys.B[:, :nw], np.zeros((sys.nstates, nmeas)), sys.B[:, nw:]])
    noise = np.vstack([np.zeros((nz, nmeas)), np.diag(amplitudes)])
    d_mat = np.hstack([sys.D[:, :nw], noise, sys.D[:, nw:]])
    return GeneralizedPlant(ct.ss(sys.A, b_mat, sys.C, d_mat), nmeas=nmeas, ncon=ncon)


def _positive_length(preview_distance: float) -> float:
    if not preview_distance > 0.0:
        raise ValueError(f"preview distance must be > 0 m (got {preview_distance})")
    return preview_distance


def proposed_plant(
    vehicle: VehicleParams,
    speed: float,
    preview_distance: float,
    offset_point: OffsetPoint = "cg",
    offset_emphasis: float = 1.0,
) -> GeneralizedPlant:
    """Generalized plant of the proposed controller with the paper's weights Eqs. (23)-(24).

    ``offset_emphasis`` [-] multiplies W_ye (1: the paper's plant; docs/control.md).
    """
    model = proposed_model(vehicle, speed, preview_distance, offset_point)
    return weighted_plant(
        model,
        [weights.paper_yaw_error_weight(), offset_emphasis * weights.paper_offset_weight()],
        weights.paper_input_weight(),
    )


def heading_plant(
    vehicle: VehicleParams, speed: float, preview_distance: float
) -> GeneralizedPlant:
    """Generalized plant of the heading-angle controller with the paper's weights Eqs. (23)-(24)."""
    model = heading_model(vehicle, speed, preview_distance)
    return weighted_plant(
        model, [weights.paper_target_heading_weight()], weights.paper_input_weight()
    )


def lane_model(vehicle: VehicleParams, speed: float, preview_distance: float) -> ct.StateSpace:
    """Evaluation model: every sensor signal of ``Measurement`` for a lane of curvature ρ.

    State [v, γ, ψ_e, y_cg] (the "cg" proposed model), inputs [ρ, δ], outputs
    [ψ_e, y_cg, Y_e, β_e] with Y_e = y_cg + Lψ_e − ρL²/2 (lane offset at the preview
    point for a lane of constant curvature, second order in L) and β_e = Y_e/L.
    """
    base = proposed_model(vehicle, speed, preview_distance, "cg")
    length = preview_distance
    preview_row = np.array([[0.0, 0.0, length, 1.0]])
    preview_d = np.array([[-(length**2) / 2, 0.0]])
    c_mat = np.vstack([base.C, preview_row, preview_row / length])
    d_mat = np.vstack([base.D, preview_d, preview_d / length])
    return ct.ss(
        base.A,
        base.B,
        c_mat,
        d_mat,
        states=list(base.state_labels),
        inputs=list(base.input_labels),
        outputs=["psi_e", "y_cg", "Y_e", "beta_e"],
    )
