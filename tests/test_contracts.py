"""Contracts that every file of a config group must meet, its cases discovered from conf/:
a new env, reward or experiment file is tested without editing a list here."""

from __future__ import annotations

import pytest
import torch
from omegaconf import OmegaConf

from empower_rl.config import ENV_SETTINGS, group_options
from empower_rl.envs import make_env

ENVS = group_options("env")
EXPERIMENTS = group_options("experiment")


# -- env files ------------------------------------------------------------------------

@pytest.mark.parametrize("experiment", [None, *EXPERIMENTS], ids=str)
@pytest.mark.parametrize("env", ENVS)
def test_every_env_setting_is_one_the_code_reads(make_cfg, env, experiment):
    """config.ENV_SETTINGS lists what the code reads of an env; a key beyond it in a composed
    env (under any experiment) would be read by nothing, and validate refuses it."""
    cfg = make_cfg(f"env={env}", *([f"experiment={experiment}"] if experiment else []))
    assert set(cfg.env) == set(ENV_SETTINGS), set(cfg.env) ^ set(ENV_SETTINGS)


def test_max_episode_steps_sets_the_training_episodes(make_cfg):
    """env.max_episode_steps reaches gymnasium's TimeLimit in make_env (so the collector's
    episodes end there), not only the evaluator's rollout length."""
    env_cfg = OmegaConf.to_container(make_cfg("env=fetch_box", "env.max_episode_steps=7").env, resolve=True)
    env = make_env(env_cfg, num_envs=2, seed=0)
    try:
        rollout = env.rollout(10, break_when_any_done=False)
    finally:
        env.close(raise_if_closed=False)
    done = rollout.get(("next", "truncated")).squeeze(-1)
    assert done[:, 6].all() and not done[:, :6].any()
    assert torch.equal(rollout.get(("next", "step_count")).squeeze(-1)[:, 6], torch.full((2,), 7))
