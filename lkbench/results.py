"""What a result records besides its data: versions, JSON-safe metrics, JSON and TOML files."""

from __future__ import annotations

import json
import math
import platform
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import tomli_w

from lkbench._version import __version__
from lkbench.outputs import write_text


def versions() -> dict[str, str]:
    """Versions that a result depends on."""
    return {
        "lkbench": __version__,
        "mujoco": mujoco.__version__,
        "python": platform.python_version(),
    }


def json_safe(metrics: Mapping[str, float]) -> dict[str, float | None]:
    """NaN/inf (e.g. a settling time that never settles) become JSON null."""
    return {k: (v if math.isfinite(v) else None) for k, v in metrics.items()}


def write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON, written atomically (``lkbench.outputs``)."""
    write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def write_toml(path: Path, data: Mapping[str, Any]) -> None:
    """``data`` as TOML, written atomically."""
    write_text(path, tomli_w.dumps(dict(data)))
