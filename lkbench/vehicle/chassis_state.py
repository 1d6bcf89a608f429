"""The multi-body plant's state read, one native call per control period.

``chassis_state.c`` (built into the extension module of ``tire.py``) reads, from the
poses and velocities of the current instant (after ``mj_kinematics``): the CG position
and yaw, the CG velocity in vehicle axes, the yaw rate, the two front road-wheel angles,
the largest loop-closure gap, the four wheel travels and the rack force. Its header
comment states the frames and formulas. Reading them with numpy and Python floats took
about a quarter of the closed loop's Python time per period (docs/model.md, "Speed").
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from functools import cache

import mujoco
import numpy as np

from lkbench.errors import LkbenchError
from lkbench.vehicle import tire

LAYOUT_HEADER = 11
"""Ids before the loop equalities: chassis body, its free joint's qpos and dof address,
the two front knuckles, four wheels, the rack drive's constraint row, number of loops."""
N_CONSTANTS = 7
"""The CG in chassis axes [m] (3), the wheel-centre heights in the design position [m] (4)."""
OUTPUTS = ("x", "y", "yaw", "vx", "vy", "yaw_rate", "steer_fl_rad", "steer_fr_rad",
           "loop_closure_max_m", "travel_fl_m", "travel_fr_m", "travel_rl_m", "travel_rr_m",
           "rack_force_n")
"""What one read gives, in this order (SI units; angles in rad, ISO 8855)."""


@cache
def _library() -> ctypes.CDLL:
    """The extension module, checked to have this module's table sizes."""
    lib = tire.library()
    info = (ctypes.c_int * 3)()
    lib.lk_chassis_build_info(info)
    expected = [LAYOUT_HEADER, N_CONSTANTS, len(OUTPUTS)]
    if list(info) != expected:
        raise tire.unavailable(f"its state read has tables of sizes {list(info)}, "
                               f"chassis_state.py expects {expected}")
    return lib


class ChassisStateReader:
    """Reads ``OUTPUTS`` of one model's ``data`` into :attr:`values` (one call per read).

    ``bodies``: the chassis, the front-left and front-right knuckles and the four wheels
    (body ids); ``free_joint``: the chassis free joint's (qpos address, dof address);
    ``rack_row``: the rack drive's row in ``efc_force``; ``loops``: (first row, rows) in
    ``efc_pos`` of every loop equality; ``cg_local``: the CG in chassis axes [m];
    ``design_heights``: the wheel-centre heights above the chassis origin in the design
    position [m].
    """

    def __init__(
        self, data: mujoco.MjData, bodies: Sequence[int], free_joint: tuple[int, int],
        rack_row: int, loops: Sequence[tuple[int, int]], cg_local: Sequence[float],
        design_heights: Sequence[float],
    ) -> None:
        if len(bodies) != 7 or len(cg_local) != 3 or len(design_heights) != 4:
            raise ValueError("chassis state read: needs 7 bodies, a CG and 4 heights")
        chassis, knuckle_left, knuckle_right, *wheels = bodies
        self._layout = np.array(
            [chassis, *free_joint, knuckle_left, knuckle_right, *wheels, rack_row, len(loops),
             *(index for loop in loops for index in loop)], dtype=np.intc)
        self._constants = np.array([*cg_local, *design_heights], dtype=np.float64)
        self.values = np.zeros(len(OUTPUTS))
        """The last read, in the order of ``OUTPUTS``."""
        double = ctypes.POINTER(ctypes.c_double)
        self._arguments = (
            ctypes.c_void_p(data._address),
            self._layout.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
            self._constants.ctypes.data_as(double), self.values.ctypes.data_as(double))
        self._data = data  # the arguments point into it and the arrays: keep them alive
        self._read = _library().lk_chassis_state

    def read(self) -> int:
        """Read the current instant into :attr:`values`; return the number of MuJoCo
        warnings so far (then :attr:`values` is left as it was).

        Raises
        ------
        LkbenchError
            If the equality constraints' rows are not all in ``mjData`` (an equality
            disabled or made inactive): the loops cannot be checked, the rack not read.
        """
        warnings = int(self._read(*self._arguments))
        if warnings < 0:
            raise LkbenchError("multibody plant: the model's equality constraints are not all "
                               "active (mjData has fewer constraint rows than its equalities)")
        return warnings
