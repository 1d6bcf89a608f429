"""Point-contact tire force element, computed natively inside ``mj_step``.

The equations are in ``tire.c`` (and docs/model.md): vertical load from a radial
spring-damper against the road plane z = 0, slip ratio and slip angle from the velocity
of the wheel's material point at the contact point and the wheel spin, a linear, Fiala
or simple Magic Formula (saturating, friction mu) law on the combined slip, or the full
PAC2002 Magic Formula (load-dependent, combined slip, aligning moment; coefficients
from a ``.tir`` file, ``lkbench.vehicle.tir``), optional first-order relaxation of the
lateral slip, the force applied at the contact point (the aligning moment about the
road normal), and the rolling resistance as a moment about the spin axis. The same
callback applies the aerodynamic drag of the chassis (``resistance.py``).

The tire runs at every physics step, so it is C, not Python: ``tire.c`` is built with
the package into the extension module ``lkbench.vehicle._tire`` (setup.py), loaded from
the installed package with ctypes and installed as MuJoCo's ``mjcb_passive`` callback;
nothing is compiled or cached at run time. The callback acts only on models that carry
the custom numeric ``lkbench_tire`` (written by :func:`add_tires`), and the per-wheel
outputs (loads, forces, slips) land in ``mjData.userdata`` where :class:`TireOutputs`
reads them. A missing, damaged or mismatched module is a one-line :class:`LkbenchError`.
The same module holds the multi-body plant's state read (``chassis_state.c``, used by
``chassis_state.py``).
"""

from __future__ import annotations

import ctypes
import enum
import hashlib
import importlib.util
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from lkbench.errors import LkbenchError
from lkbench.vehicle.resistance import N_DRAG

EXTENSION = "lkbench.vehicle._tire"
SOURCE = Path(__file__).with_name("tire.c")
SOURCES = (SOURCE, SOURCE.with_name("chassis_state.c"))
"""The sources the module is built from, in the order of their hash (shipped with the
package; checked when present): the tire and the multi-body plant's state read
(``chassis_state.py``)."""
NUMERIC_NAME = "lkbench_tire"
N_HEADER = 4
"""Header of the numeric: number of wheels, law, v_min, first userdata index."""
PAC_KEYS = (
    "FNOMIN", "LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY",
    "LEY", "LKY", "LHY", "LVY", "LTR", "LRES", "LXAL", "LYKA", "LVYKA", "LS",
    "LSGAL",
    "PCX1", "PDX1", "PDX2", "PEX1", "PEX2", "PEX3", "PEX4", "PKX1", "PKX2", "PKX3",
    "PHX1", "PHX2", "PVX1", "PVX2", "RBX1", "RBX2", "RCX1", "REX1", "REX2", "RHX1",
    "PCY1", "PDY1", "PDY2", "PEY1", "PEY2", "PEY3", "PKY1", "PKY2", "PHY1", "PHY2",
    "PVY1", "PVY2", "RBY1", "RBY2", "RBY3", "RCY1", "REY1", "REY2", "RHY1", "RHY2",
    "RVY1", "RVY2", "RVY4", "RVY5", "RVY6", "PTY1", "PTY2",
    "QBZ1", "QBZ2", "QBZ3", "QBZ9", "QBZ10", "QCZ1", "QDZ1", "QDZ2", "QDZ6", "QDZ7",
    "QEZ1", "QEZ2", "QEZ3", "QEZ4", "QHZ1", "QHZ2", "SSZ1", "SSZ2",
)  # fmt: skip
"""The PAC2002 coefficients the C law reads, in the order of its table (names of the
``.tir`` file; the enum before ``LK_NPAC`` in ``tire.c``)."""
N_SIMPLE = 11
"""Per wheel first: body id, r0, k_z, c_z, C_alpha, C_kappa, mu, relaxation length, Magic
Formula shape and curvature factors, rolling resistance coefficient."""
N_PARAMS = N_SIMPLE + len(PAC_KEYS)
"""Per wheel: the simple-law parameters and the rolling resistance, then the PAC2002
coefficients."""
N_OUTPUTS = 9
"""Per wheel in userdata: F_z, F_x, F_y, tan(alpha), kappa, relaxed tan(alpha), r_l, V_x,
M_z."""


class TireLaw(enum.IntEnum):
    """Horizontal force law (the values are the codes used by ``tire.c``)."""

    VERTICAL = 0
    """No horizontal force (used to settle the car at rest)."""
    LINEAR = 1
    """F = C * slip, no saturation: the single-track model's law."""
    FIALA = 2
    """Fiala brush law on the combined slip, saturating at mu * F_z."""
    MAGIC = 3
    """Simple Magic Formula (Pacejka) on the combined slip, peak mu * F_z."""
    PAC2002 = 4
    """PAC2002 Magic Formula from a ``.tir`` file: load-dependent, combined slip, M_z."""


@dataclass(frozen=True)
class TireParams:
    """Parameters of one tire (SI).

    ``cornering_stiffness`` [N/rad] is the same per-tire C of the single-track model;
    ``longitudinal_stiffness`` [N] per unit slip ratio; ``radial_stiffness`` [N/m] and
    ``radial_damping`` [N s/m] of the vertical spring-damper; ``unloaded_radius`` r0 [m];
    ``relaxation_length`` sigma [m], 0 for none (with PAC2002, > 0 switches on the
    ``.tir``'s load-dependent sigma_alpha); ``shape_factor`` C and ``curvature_factor`` E
    of the simple Magic Formula; ``rolling_resistance`` f_r [-], the moment f_r F_z r_l
    against the spin (every law); ``pac2002`` the coefficients of ``PAC_KEYS`` (empty for
    a tire without, whose PAC2002 table stays zero).
    """

    cornering_stiffness: float
    longitudinal_stiffness: float
    friction: float
    unloaded_radius: float
    radial_stiffness: float
    radial_damping: float
    relaxation_length: float = 0.0
    shape_factor: float = 1.3
    curvature_factor: float = 0.0
    rolling_resistance: float = 0.0
    pac2002: tuple[float, ...] = ()


def unavailable(cause: str) -> LkbenchError:
    """The one-line error of a missing, damaged or mismatched extension module."""
    return LkbenchError(
        f"tire model unavailable: {cause}; reinstall lkbench, or use --plant single_track"
    )


def _libmujoco() -> Path:
    """The MuJoCo shared library that the Python bindings use."""
    package = Path(mujoco.__file__).parent
    found = next(
        (p for pattern in ("libmujoco.so*", "libmujoco*.dylib") for p in package.glob(pattern)),
        None,
    )
    if found is None:
        raise unavailable(f"no libmujoco shared library in the mujoco package {package}")
    return found


def _extension_file() -> Path:
    """The file of the built tire module in the installed package."""
    spec = importlib.util.find_spec(EXTENSION)
    if spec is None or spec.origin is None:
        raise unavailable(f"the compiled module {EXTENSION} is not installed")
    return Path(spec.origin)


def _check_complete(path: Path) -> None:
    """Refuse a 64-bit ELF file shorter than its headers say: the dynamic loader maps a
    truncated library and dies of SIGBUS instead of failing. Other formats are left to
    their loader."""
    with path.open("rb") as file:
        head = file.read(64)
        if len(head) < 64 or head[:5] != b"\x7fELF\x02":
            return
        order = "<" if head[5] == 1 else ">"
        phoff, shoff = struct.unpack_from(order + "QQ", head, 32)
        phentsize, phnum, shentsize, shnum = struct.unpack_from(order + "HHHH", head, 54)
        file.seek(phoff)
        table = file.read(phentsize * phnum)
    ends = [shoff + shentsize * shnum, phoff + phentsize * phnum]
    for i in range(len(table) // phentsize if phentsize >= 48 else 0):
        kind, _, offset, _, _, filesz = struct.unpack_from(order + "IIQQQQ", table, i * phentsize)
        if kind == 1:  # PT_LOAD: mapped from the file
            ends.append(offset + filesz)
    size = path.stat().st_size
    if size < max(ends):
        raise unavailable(f"{path} is truncated ({size} of {max(ends)} bytes)")


def _version(code: int) -> str:
    """MuJoCo's integer version (4000001) as text (4.0.1)."""
    return f"{code // 1000000}.{code // 1000 % 1000}.{code % 1000}"


def _load(path: Path) -> tuple[ctypes.CDLL, list[ctypes.c_void_p]]:
    """The module at ``path`` with its functions' signatures, and the MuJoCo functions it
    calls (from the libmujoco of the mujoco package)."""
    try:
        lib = ctypes.CDLL(str(path))
        signatures = {
            "lk_tire_build_info": (None, [ctypes.POINTER(ctypes.c_int)]),
            "lk_tire_source_sha256": (ctypes.c_char_p, []),
            "lk_tire_bind": (None, [ctypes.c_void_p, ctypes.c_void_p]),
            "lk_tire_law": (None, [ctypes.c_int] + [ctypes.c_double] * 8
                            + [ctypes.POINTER(ctypes.c_double)]),
            "lk_pac2002": (None, [ctypes.POINTER(ctypes.c_double)] + [ctypes.c_double] * 4
                           + [ctypes.POINTER(ctypes.c_double)]),
            "lk_tire_passive": (None, [ctypes.c_void_p, ctypes.c_void_p]),
            "lk_chassis_build_info": (None, [ctypes.POINTER(ctypes.c_int)]),
            "lk_chassis_state": (ctypes.c_int, [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int)]
                                 + [ctypes.POINTER(ctypes.c_double)] * 2),
        }
        for name, (restype, argtypes) in signatures.items():
            getattr(lib, name).restype = restype
            getattr(lib, name).argtypes = argtypes
        libmujoco = ctypes.CDLL(str(_libmujoco()))
        functions = [ctypes.cast(libmujoco[name], ctypes.c_void_p)
                     for name in ("mj_objectVelocity", "mj_applyFT")]
    except (OSError, AttributeError) as exc:
        raise unavailable(f"cannot load {path}: {exc}") from None
    return lib, functions


def _check_build(lib: ctypes.CDLL, path: Path) -> None:
    """Compare what the module was built for with this MuJoCo, this module and its sources."""
    info = (ctypes.c_int * 7)()
    lib.lk_tire_build_info(info)
    header, *layout = info
    if header != mujoco.mj_version():
        raise unavailable(
            f"{path} was built for MuJoCo {_version(header)}, "
            f"this is MuJoCo {_version(mujoco.mj_version())}"
        )
    expected = [N_HEADER, N_PARAMS, N_OUTPUTS, len(TireLaw), len(PAC_KEYS), N_DRAG]
    if layout != expected:
        raise unavailable(f"{path} has tables of sizes {layout}, tire.py expects {expected}")
    if all(source.exists() for source in SOURCES):
        digest = hashlib.sha256(b"".join(source.read_bytes() for source in SOURCES))
        if lib.lk_tire_source_sha256().decode() != digest.hexdigest():
            names = " and ".join(str(source) for source in SOURCES)
            raise unavailable(f"{path} was built from another version of {names}")


@cache
def library() -> ctypes.CDLL:
    """The tire module built with the package, checked against this MuJoCo, this module's
    tables and its sources, with the MuJoCo functions it calls bound.

    Raises
    ------
    LkbenchError
        One line naming the cause when the module is missing, damaged or mismatched.
    """
    path = _extension_file()
    _check_complete(path)
    lib, mujoco_functions = _load(path)
    _check_build(lib, path)
    lib.lk_tire_bind(*mujoco_functions)
    return lib


@cache
def install() -> None:
    """Make the tire model MuJoCo's passive-force callback (process-wide, idempotent)."""
    callback = library().lk_tire_passive
    pointer = ctypes.c_void_p.in_dll(ctypes.CDLL(str(_libmujoco())), "mjcb_passive")
    pointer.value = ctypes.cast(callback, ctypes.c_void_p).value


def tire_law(
    law: TireLaw, fz: float, kappa: float, tan_alpha: float, tire: TireParams
) -> tuple[float, float]:
    """(F_x, F_y) [N] of one tire at load ``fz`` [N], slip ratio and tan(slip angle).

    The same C function the simulation uses; here for tests and plots.
    """
    out = (ctypes.c_double * 2)()
    library().lk_tire_law(
        int(law), fz, kappa, tan_alpha, tire.cornering_stiffness,
        tire.longitudinal_stiffness, tire.friction, tire.shape_factor,
        tire.curvature_factor, out,
    )  # fmt: skip
    return out[0], out[1]


def pac2002(
    coefficients: Sequence[float], unloaded_radius: float, fz: float, kappa: float,
    tan_alpha: float,
) -> tuple[float, float, float]:
    """(F_x, F_y, M_z) [N, N, N m] of the PAC2002 law at load ``fz`` [N], slip ratio and
    tan(slip angle) (ISO/TYDEX signs), ``coefficients`` in the order of ``PAC_KEYS``.

    The same C function the simulation uses; here for tests and plots.
    """
    if len(coefficients) != len(PAC_KEYS):
        raise ValueError(f"{len(coefficients)} PAC2002 coefficients, expected {len(PAC_KEYS)}")
    table = (ctypes.c_double * len(PAC_KEYS))(*coefficients)
    out = (ctypes.c_double * 3)()
    library().lk_pac2002(table, unloaded_radius, fz, kappa, tan_alpha, out)
    return out[0], out[1], out[2]


def add_tires(spec: mujoco.MjSpec, n_wheels: int) -> None:
    """Reserve the tire numeric and userdata in ``spec``; fill them with :func:`configure`."""
    spec.add_numeric(name=NUMERIC_NAME, data=[0.0] * (N_HEADER + N_PARAMS * n_wheels))
    spec.nuserdata = spec.nuserdata + N_OUTPUTS * n_wheels


def configure(
    model: mujoco.MjModel,
    wheels: Sequence[str],
    tires: Sequence[TireParams],
    law: TireLaw,
    min_speed: float,
) -> None:
    """Write wheel body ids and tire parameters into a compiled model's tire numeric.

    ``min_speed`` [m/s] bounds the slip denominators from below.
    """
    data = model.numeric(NUMERIC_NAME).data
    first_output = model.nuserdata - N_OUTPUTS * len(wheels)
    data[:N_HEADER] = (len(wheels), int(law), min_speed, first_output)
    for i, (wheel, tire) in enumerate(zip(wheels, tires, strict=True)):
        start = N_HEADER + N_PARAMS * i
        pac = tire.pac2002 or (0.0,) * len(PAC_KEYS)
        if len(pac) != len(PAC_KEYS):
            raise ValueError(f"{len(pac)} PAC2002 coefficients, expected {len(PAC_KEYS)}")
        data[start + N_SIMPLE : start + N_PARAMS] = pac
        data[start : start + N_SIMPLE] = (
            model.body(wheel).id,
            tire.unloaded_radius,
            tire.radial_stiffness,
            tire.radial_damping,
            tire.cornering_stiffness,
            tire.longitudinal_stiffness,
            tire.friction,
            tire.relaxation_length,
            tire.shape_factor,
            tire.curvature_factor,
            tire.rolling_resistance,
        )


def set_law(model: mujoco.MjModel, law: TireLaw) -> None:
    """Switch the force law of a configured model."""
    model.numeric(NUMERIC_NAME).data[1] = int(law)


class TireOutputs:
    """Per-wheel tire signals of the last force evaluation, views into ``mjData.userdata``.

    Arrays are ordered like the ``wheels`` given to :func:`configure`: ``fz`` vertical
    load [N], ``fx``/``fy`` longitudinal/lateral force in the wheel's road axes [N],
    ``tan_alpha`` and ``kappa`` the slips [-], ``loaded_radius`` [m], ``mz`` aligning
    moment about the road normal [N m] (PAC2002 only; 0 for the other laws).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        n = int(model.numeric(NUMERIC_NAME).data[0])
        first = model.nuserdata - N_OUTPUTS * n
        self._table = data.userdata[first:].reshape(n, N_OUTPUTS)

    def reset(self) -> None:
        """Clear the outputs and the relaxation states."""
        self._table[:] = 0.0

    @property
    def fz(self) -> np.ndarray:
        return self._table[:, 0]

    @property
    def fx(self) -> np.ndarray:
        return self._table[:, 1]

    @property
    def fy(self) -> np.ndarray:
        return self._table[:, 2]

    @property
    def tan_alpha(self) -> np.ndarray:
        return self._table[:, 3]

    @property
    def kappa(self) -> np.ndarray:
        return self._table[:, 4]

    @property
    def tan_alpha_relaxed(self) -> np.ndarray:
        """tan(alpha) after the relaxation (the law's input; = ``tan_alpha`` without)."""
        return self._table[:, 5]

    @property
    def loaded_radius(self) -> np.ndarray:
        return self._table[:, 6]

    @property
    def mz(self) -> np.ndarray:
        return self._table[:, 8]
