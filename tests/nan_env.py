"""A test-only task that turns one observation entry to NaN after a number of steps.

``env.task=tests.nan_env:EmpowerRL-Test/FetchBoxNaN-v0 env.backend=gymnasium`` runs it through the ordinary
pipeline: gymnasium's ``module:id`` syntax imports this module (which registers the task) in
whichever process builds the env, so nothing in ``envs/`` or ``empower_rl/`` knows about it.
Its kwargs (``env.kwargs.nan_key``, ``env.kwargs.nan_at_step``) say where and when.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

TASK_ID = "EmpowerRL-Test/FetchBoxNaN-v0"


class InjectNaN(gym.Wrapper):
    """Write NaN into ``obs[key]`` at the ``at_step``-th step since the env was made
    (counted over episodes, once). A step that ends an episode is one no policy reads,
    so the NaN reaches the trainer instead of tripping the env's own action check."""

    def __init__(self, env: gym.Env, *, key: str, at_step: int) -> None:
        super().__init__(env)
        self.key, self.at_step, self.steps = key, at_step, 0

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps == self.at_step:
            obs = dict(obs)
            obs[self.key] = np.full_like(obs[self.key], np.nan)
        return obs, reward, terminated, truncated, info


def make(*, nan_key: str = "observation", nan_at_step: int = 100, **kwargs: Any) -> gym.Env:
    from envs.fetch_box import FetchBoxEnv

    return InjectNaN(FetchBoxEnv(**kwargs), key=nan_key, at_step=nan_at_step)


if TASK_ID not in gym.registry:
    gym.register(TASK_ID, entry_point=make, max_episode_steps=50)
