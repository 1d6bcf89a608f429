"""Golden metrics guarded by lkbench check (package data: lkbench.data.golden)."""
