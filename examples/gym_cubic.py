"""The cubic controller as the agent of the Gymnasium environment ``lkbench/LaneKeeping-v0``.

Run it from the repository root (after ``pip install -e ".[gym]"``):

    python -m examples.gym_cubic

It prints the metrics of the episode (``LaneKeepingEnv.metrics()``); they are those of
``lkbench run lane_change --plant single_track -c cubic`` (tests/test_gym_env.py checks it):
the environment steps the same closed loop, and the controller reads the ``Measurement``
the environment hands over in ``info``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np

from lkbench.envs import LaneKeepingEnv  # importing lkbench.envs registers the id
from lkbench.sim.guard import build_controller


def drive(scenario: str = "lane_change", plant: str = "single_track", controller: str = "cubic",
          overrides: Mapping[str, Any] | None = None, seed: int | None = None) -> LaneKeepingEnv:
    """One episode of ``scenario`` on ``plant`` driven by ``controller`` (``seed``: of the
    sensor noise, default the scenario's); returns the environment after the episode."""
    env = gymnasium.make("lkbench/LaneKeeping-v0", scenario=scenario, plant=plant,
                         overrides=overrides)
    lane_keeping = env.unwrapped  # the environment inside Gymnasium's checking wrappers
    assert isinstance(lane_keeping, LaneKeepingEnv)
    agent = build_controller(controller, lane_keeping.controller_context(controller))
    _, info = env.reset(seed=seed)
    agent.reset()
    done = False
    while not done:
        command = agent.update(info["measurement"], lane_keeping.control_dt)
        _, _, terminated, truncated, info = env.step(np.array([command]))
        done = terminated or truncated
    env.close()
    return lane_keeping


if __name__ == "__main__":
    print(json.dumps(drive().metrics(), indent=2))
