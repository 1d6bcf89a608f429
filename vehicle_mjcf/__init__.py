"""The vehicle files shipped with lkbench (package data: lkbench.data.vehicles)."""
