"""Build lkbench's native code, the tire force element ``lkbench/vehicle/tire.c`` and the
multi-body plant's state read ``lkbench/vehicle/chassis_state.c``, as the extension module
``lkbench.vehicle._tire``. Everything else about the package is in pyproject.toml.

The MuJoCo headers come from the ``mujoco`` wheel, a build requirement. The module is
not linked against libmujoco (tire.py hands it the MuJoCo functions at load time), so it
has no path of the build environment in it. It uses only the stable ABI of Python 3.10
(one wheel per platform for every CPython >= 3.10). The SHA-256 of the sources is built in,
so that tire.py can tell a module built from other sources (an editable install not
rebuilt). Floating-point contraction (fused multiply-add) is off: the state read gives the
same bits on every platform.
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

from setuptools import Extension, setup

LIMITED_API = 0x030A0000  # Python 3.10, the oldest supported
SOURCES = ["lkbench/vehicle/tire.c", "lkbench/vehicle/chassis_state.c"]
"""Relative to the project folder, where setup.py runs; hashed in this order (tire.py)."""
SOURCE_SHA256 = hashlib.sha256(b"".join(Path(source).read_bytes() for source in SOURCES))


def mujoco_include() -> str:
    """The include directory of the installed ``mujoco`` package, found without importing it."""
    spec = importlib.util.find_spec("mujoco")
    folders = spec.submodule_search_locations if spec else None
    include = Path(folders[0]) / "include" if folders else None
    if include is None or not (include / "mujoco" / "mujoco.h").is_file():
        raise SystemExit("building lkbench needs the mujoco package and its C headers")
    return str(include)


setup(
    ext_modules=[
        Extension(
            "lkbench.vehicle._tire",
            sources=SOURCES,
            include_dirs=[mujoco_include()],
            define_macros=[
                ("Py_LIMITED_API", hex(LIMITED_API)),
                ("LK_SOURCE_SHA256", f'"{SOURCE_SHA256.hexdigest()}"'),
            ],
            py_limited_api=True,
            libraries=["m"],
            extra_compile_args=["-ffp-contract=off"],
        )
    ],
    options={"bdist_wheel": {"py_limited_api": "cp310"}},
)
