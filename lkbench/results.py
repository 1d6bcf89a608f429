"""Writing run results: one directory per (scenario, controller), written atomically."""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import mujoco
import tomli_w

from lkbench._version import __version__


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
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")


def write_toml(path: Path, data: Mapping[str, Any]) -> None:
    path.write_text(tomli_w.dumps(dict(data)), encoding="utf-8")


def write_directory_atomically(target: Path, fill: Callable[[Path], None]) -> None:
    """Let ``fill`` write into a fresh temporary directory, then move it to ``target``.

    A failure inside ``fill`` leaves ``target`` untouched; an existing ``target`` is
    replaced only once the new one is complete.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        fill(staging)
        if target.exists():
            retired = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
            os.replace(target, retired / target.name)
            os.replace(staging, target)
            shutil.rmtree(retired)
        else:
            os.replace(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
