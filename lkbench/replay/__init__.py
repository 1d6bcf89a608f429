"""Replay of recorded multi-body runs: trajectory files, offscreen rendering, video."""
