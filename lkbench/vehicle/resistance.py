"""Aerodynamic drag of the multi-body car, computed natively inside ``mj_step``.

The drag F = -k |v| v, k = rho C_d A / 2, acts at a site on the chassis (the centre of
pressure), v the site's velocity relative to still air (world frame). ``tire.c`` applies
it in the same passive-force callback as the tires, for models that carry the custom
numeric ``lkbench_drag`` (site id, k) written here; no Python runs per physics step.
The rolling resistance is part of the tire element (``tire.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

NUMERIC_NAME = "lkbench_drag"
N_DRAG = 2
"""Values of the numeric: site id, k [kg/m]."""
SITE_NAME = "centre_of_pressure"


def add_drag(spec: mujoco.MjSpec, body: str, centre: Sequence[float]) -> None:
    """Add the centre-of-pressure site at ``centre`` (x, y, z) [m] in the frame of ``body``
    and reserve the drag numeric in ``spec``; set its constant with :func:`configure`."""
    spec.body(body).add_site(name=SITE_NAME, pos=list(centre), size=[0.03, 0.0, 0.0],
                             rgba=[0.2, 0.9, 0.9, 1.0])
    spec.add_numeric(name=NUMERIC_NAME, data=[0.0] * N_DRAG)


def configure(model: mujoco.MjModel, drag_constant: float) -> None:
    """Write the site id and k = rho C_d A / 2 [kg/m] into a compiled model's numeric."""
    model.numeric(NUMERIC_NAME).data[:] = (model.site(SITE_NAME).id, drag_constant)
