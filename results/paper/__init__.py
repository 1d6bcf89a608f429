"""The paper's published tables, reference data (package data: lkbench.data.paper)."""
