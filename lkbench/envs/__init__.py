"""Gymnasium environments (optional extra ``lkbench[gym]``; ``docs/gym.md``).

Importing this package registers ``lkbench/LaneKeeping-v0``. Gymnasium 1.x reads no
plugin entry points, so a fresh process either imports it first or names it in the id::

    import gymnasium
    env = gymnasium.make("lkbench.envs:lkbench/LaneKeeping-v0", scenario="lane_change")
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # the optional extra is not installed
    raise ImportError(f"lkbench.envs needs Gymnasium: pip install 'lkbench[gym]' ({exc})") from exc

from lkbench.envs.lane_keeping import LaneKeepingEnv

__all__ = ["ENV_ID", "LaneKeepingEnv"]

ENV_ID = "lkbench/LaneKeeping-v0"

gymnasium.register(id=ENV_ID, entry_point="lkbench.envs.lane_keeping:LaneKeepingEnv")
