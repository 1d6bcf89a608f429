"""The shipped files by name: closed-loop scenarios, J-turn studies, sweeps, manoeuvres.

Listing them reads the TOML files and nothing else (no road, vehicle or plant), so that
``lkbench list`` and a name's resolution stay cheap.
"""

from __future__ import annotations

from pathlib import Path

from lkbench.data import scenario_dir
from lkbench.errors import LkbenchError
from lkbench.validation import read_toml

SCENARIO_DIR = scenario_dir()
"""Folder of the scenario files shipped with lkbench (names resolve here)."""
SWEEP_DIR = SCENARIO_DIR / "sweeps"
"""Folder of the shipped sweep files."""
MANEUVER_DIR = SCENARIO_DIR / "maneuvers"
"""Folder of the shipped manoeuvre files."""

CLOSED_LOOP_TABLES = ("road", "double_lane_change")
"""A scenario file has one of these tables; other files in ``scenarios/`` are studies."""


def _stems(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.toml"))


def scenario_names() -> list[str]:
    """The closed-loop scenarios in ``scenarios/`` (files with a road-defining table)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")
                  if any(table in read_toml(p) for table in CLOSED_LOOP_TABLES))


def study_names() -> list[str]:
    """The other files in ``scenarios/``: the open-loop studies (``lkbench jturn NAME``)."""
    return sorted(set(_stems(SCENARIO_DIR)) - set(scenario_names()))


def sweep_names() -> list[str]:
    """The sweep files shipped in ``scenarios/sweeps/``."""
    return _stems(SWEEP_DIR)


def maneuver_names() -> list[str]:
    """The manoeuvre files shipped in ``scenarios/maneuvers/``."""
    return _stems(MANEUVER_DIR)


def resolve_named_file(name_or_path: str, folder: Path, kind: str, known: list[str]) -> Path:
    """A file given by name (``folder/<name>.toml``) or by path; else a one-line error."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    candidate = folder / f"{name_or_path}.toml"
    if candidate.exists():
        return candidate
    shown = ", ".join(known) or "none"
    raise LkbenchError(f"unknown {kind} {name_or_path!r} (known: {shown}; or give a path)")
