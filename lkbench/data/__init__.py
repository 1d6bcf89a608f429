"""The data shipped with lkbench, found through ``importlib.resources``.

The project keeps its data in top-level folders (``scenarios/``, ``vehicle_mjcf/``,
``results/golden/``, ``results/paper/``); the build maps them into the wheel as the
sub-packages ``lkbench.data.scenarios``, ``lkbench.data.vehicles``, ``lkbench.data.golden``
and ``lkbench.data.paper`` (``pyproject.toml``, ``[tool.setuptools.package-dir]``), so an
installed wheel and an editable checkout find them the same way. Every data path of the
package comes from this module; nothing walks up from ``__file__``. The data are read,
never written: outputs go to the working directory or ``--out``.
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files
from pathlib import Path

from lkbench.errors import LkbenchError


@cache
def _folder(package: str) -> Path:
    """The file-system folder of data package ``package`` (wheels install unzipped)."""
    try:
        root = files(package)
    except ModuleNotFoundError:
        raise LkbenchError(f"lkbench's data package {package} is not installed "
                           "(reinstall lkbench)") from None
    if not isinstance(root, Path):
        raise LkbenchError(f"lkbench's data package {package} is not a folder on disk "
                           f"({root!r}); install lkbench unzipped")
    return root


def scenario_dir() -> Path:
    """Folder of the shipped scenario files (``*.toml``; ``sweeps/``, ``maneuvers/``)."""
    return _folder("lkbench.data.scenarios")


def vehicle_dir() -> Path:
    """Folder of the shipped vehicle files (``vehicle.toml`` and its MJCF)."""
    return _folder("lkbench.data.vehicles")


def default_vehicle_file() -> Path:
    """The vehicle parameter file used when a scenario names none."""
    return vehicle_dir() / "vehicle.toml"


def golden_file() -> Path:
    """The shipped golden metrics that ``lkbench check`` compares with."""
    return _folder("lkbench.data.golden") / "metrics.json"


def tolerances_file() -> Path:
    """The shipped per-metric tolerances of ``lkbench check``."""
    return _folder("lkbench.data.golden") / "tolerances.json"


def paper_dir() -> Path:
    """Folder of the paper's published tables (``table1.csv``, ...), reference data."""
    return _folder("lkbench.data.paper")
