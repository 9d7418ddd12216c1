"""The Fetch observation from envs.fetch_logic readings equals gymnasium-robotics' own, entry for entry."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium_robotics.envs.fetch.fetch_env import MujocoFetchEnv

import envs

from ..conftest import grid

FETCH_IDS = [t for t in sorted(envs.TASKS) if "Fetch" in t]


@pytest.mark.parametrize("task", grid(FETCH_IDS))  # FetchBox by default; the rest: -m grid
def test_fast_fetch_observation_matches_upstream(task):
    env = envs.make(task)
    env.reset(seed=0)
    env.action_space.seed(0)
    base = env.unwrapped
    for _ in range(15):
        env.step(env.action_space.sample())
        ours = base.generate_mujoco_observations()
        upstream = MujocoFetchEnv.generate_mujoco_observations(base)
        for a, b in zip(ours, upstream):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    env.close()
