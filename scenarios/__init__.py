"""Scenario, sweep and manoeuvre files of lkbench (package data: lkbench.data.scenarios)."""
