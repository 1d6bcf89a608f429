"""Studies: sweeps, the paper reproduction and its tables, claims and golden metrics, the
leaderboard, the H∞ design report, and the Dask backend."""
