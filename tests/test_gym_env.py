"""The Gymnasium environment lkbench/LaneKeeping-v0 (lkbench.envs, docs/gym.md)."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lkbench
from examples.gym_cubic import drive
from lkbench.envs import ENV_ID, LaneKeepingEnv
from lkbench.errors import LkbenchError

NOISE = {"noise.position_m": 0.05, "noise.yaw_deg": 1.0}


def make(**kwargs) -> LaneKeepingEnv:
    env = gymnasium.make(ENV_ID, **{"plant": "single_track", **kwargs}).unwrapped
    assert isinstance(env, LaneKeepingEnv)
    return env


def episode(env: LaneKeepingEnv, actions, seed: int | None) -> tuple[np.ndarray, list]:
    """Observations of a reset and of a step per action, and the step results."""
    observation, _ = env.reset(seed=seed)
    observations, results = [observation], []
    for action in actions:
        observation, reward, terminated, truncated, info = env.step(np.array([action]))
        observations.append(observation)
        results.append((reward, terminated, truncated, info))
    return np.array(observations), results


def test_check_env_passes_without_warnings():
    env = make(scenario="lane_change")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []
    assert env.action_space.dtype == np.float64
    assert env.action_space.high[0] == pytest.approx(math.radians(30.0))


def test_multibody_episode_starts():
    env = gymnasium.make(ENV_ID, scenario="lane_change", plant="multibody").unwrapped
    observations, results = episode(env, [0.2] * 5, seed=0)
    assert all(o in env.observation_space for o in observations)
    assert observations[0][6] == pytest.approx(22.0, abs=0.05)  # speed [m/s]
    # the rate limit (30 deg/s at 100 Hz) acts on the commanded 0.2 rad
    step = math.radians(30.0) * 0.01
    np.testing.assert_allclose(observations[:, 7], step * np.arange(6), rtol=0, atol=1e-15)
    assert [r[3]["state"].time for r in results] == pytest.approx([0.01 * k for k in range(1, 6)])
    assert not any(r[1] or r[2] for r in results)


def test_same_seed_same_episode_bit_for_bit():
    env = make(scenario="circle_300", overrides=NOISE)
    actions = list(np.linspace(-0.05, 0.05, 40))
    first, results_1 = episode(env, actions, seed=11)
    again, results_2 = episode(make(scenario="circle_300", overrides=NOISE), actions, seed=11)
    other, _ = episode(env, actions, seed=12)
    assert np.array_equal(first, again)
    assert [r[0] for r in results_1] == [r[0] for r in results_2]
    assert not np.array_equal(first, other)  # the noise differs


def test_first_reset_without_seed_uses_the_scenarios_seed():
    spec_seed = lkbench.load_scenario("circle_300").spec.seed
    unseeded, _ = episode(make(scenario="circle_300", overrides=NOISE), [0.0] * 5, seed=None)
    seeded, _ = episode(make(scenario="circle_300", overrides=NOISE), [0.0] * 5, seed=spec_seed)
    assert np.array_equal(unseeded, seeded)


def test_terminates_on_leaving_the_lane():
    env = make(scenario="circle_300", overrides={"max_lane_offset_m": 1.5})
    env.reset(seed=0)
    offsets, outcome = [], None
    for _ in range(env.loop.n_steps):
        observation, reward, terminated, truncated, info = env.step(np.array([0.0]))  # straight
        assert observation in env.observation_space  # clipped where the readings exceed it
        offsets.append(info["lane_offset_m"])
        if terminated or truncated:
            outcome = (terminated, truncated)
            break
    assert outcome == (True, False)
    assert all(abs(y) <= 1.5 for y in offsets[:-1]) and abs(offsets[-1]) > 1.5
    assert reward == pytest.approx(math.exp(-offsets[-1] ** 2))  # no steering, no rate term
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.array([0.0]))


def test_truncates_at_the_scenarios_duration():
    env = make(scenario="lane_change", overrides={"duration_s": 0.5})
    _, results = episode(env, [0.0] * 50, seed=0)
    assert [r[2] for r in results] == [False] * 49 + [True]
    assert not any(r[1] for r in results)
    assert results[-1][3]["measurement"].time == pytest.approx(0.5)
    assert len(env.timeseries()) == 50
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.array([0.0]))


def test_reward_is_the_documented_formula():
    env = make(scenario="lane_change", offset_scale_m=2.0, rate_weight=0.5)
    actions = [0.3] * 10 + [-0.3] * 10 + [0.0] * 10
    observations, results = episode(env, actions, seed=0)
    applied = observations[:, 7]
    rate = np.diff(applied) / 0.01
    offsets = np.array([r[3]["lane_offset_m"] for r in results])
    expected = np.exp(-(offsets / 2.0) ** 2) - 0.5 * (rate / math.radians(30.0)) ** 2
    np.testing.assert_allclose([r[0] for r in results], expected, rtol=1e-12, atol=1e-12)
    assert np.abs(rate).max() == pytest.approx(math.radians(30.0))  # the rate limit acted


@pytest.mark.parametrize(("plant", "overrides", "seed"), [
    ("single_track", None, None),
    ("single_track", NOISE, 5),
    ("multibody", None, None),
])
def test_example_gets_the_metrics_of_lkbench_run(plant, overrides, seed):
    finished = drive("lane_change", plant, "cubic", overrides, seed)
    run = lkbench.run("lane_change", controller="cubic", plant=plant, overrides=overrides,
                      seed=seed)
    assert finished.metrics() == run.metrics
    assert finished.timeseries().equals(run.timeseries)


def test_bad_arguments_are_one_line_errors():
    with pytest.raises(LkbenchError, match="unknown plant 'nope'"):
        LaneKeepingEnv("lane_change", plant="nope")
    with pytest.raises(LkbenchError, match="no render modes"):
        LaneKeepingEnv("lane_change", plant="single_track", render_mode="human")
    with pytest.raises(LkbenchError, match="offset_scale_m must be > 0"):
        LaneKeepingEnv("lane_change", plant="single_track", offset_scale_m=0.0)
    env = LaneKeepingEnv("lane_change", plant="single_track")
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.array([0.0]))
    env.reset(seed=0)
    with pytest.raises(LkbenchError, match="not finite"):
        env.step(np.array([math.nan]))


@pytest.mark.parametrize("code", [
    "import gymnasium; gymnasium.make('lkbench.envs:lkbench/LaneKeeping-v0', plant='multibody')",
    "import gymnasium, lkbench.envs; gymnasium.make('lkbench/LaneKeeping-v0', plant='multibody')",
])
def test_made_by_id_in_a_fresh_process(code, tmp_path):
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
