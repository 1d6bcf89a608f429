"""The tables ``lkbench reproduce`` and ``lkbench check`` make, by name, and the sweeps each
is built from (names only: the CLI's help reads them without importing the studies)."""

from __future__ import annotations

TABLE_SWEEPS = {
    "table1": ("paper_lane_change",),
    "table2": ("paper_circle",),
    "table3": ("paper_mass", "paper_cornering"),
    "table4": ("paper_circle", "paper_noise"),
}
"""The sweeps each table is built from."""
TABLES = (*TABLE_SWEEPS, "design", "jturn", "maneuvers")
