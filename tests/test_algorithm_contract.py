"""The algorithm contract (empower_rl/algorithms/base.py), checked on every conf/algorithm/*.yaml:
built as train.py builds it, it is an Algorithm, its policy acts, one tiny update (and the work it
defers to the trainer) trains its networks and the reward networks (whoever's data they train on), and its state_dict round
trips into a fresh one. An algorithm that misses the contract fails at construction."""

from __future__ import annotations

import inspect

import pytest
import torch
from omegaconf import OmegaConf
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.algorithms.base import REWARD_DATA, Algorithm
from empower_rl.build import build, build_pieces
from empower_rl.config import ConfigError
from empower_rl.envs import make_env

from .conftest import CONF

ALGORITHMS = sorted(p.stem for p in (CONF / "algorithm").glob("*.yaml"))
STEPS = 50  # one episode of the goal env, which every algorithm can run (HER needs the goal)


def test_every_algorithm_config_is_found():
    assert {"ppo", "sac", "ddpg_her"} <= set(ALGORITHMS)


def construct(cfg, env, reward):
    env_cfg = OmegaConf.to_container(cfg.env, resolve=True)
    return build(cfg.algorithm, observation_spec=env.observation_spec, action_spec=env.action_spec,
                 policy_keys=env_cfg["policy_keys"], reward=reward, env=env_cfg)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_every_algorithm_meets_the_contract(make_cfg, name):
    torch.manual_seed(0)
    cfg = make_cfg("debug=tiny", f"algorithm={name}", "env=fetch_pick_place", "reward=icm",
                   "reward.components.icm.zero_init=false")  # the tiny knobs of each algorithm
    _, reward, _ = build_pieces(cfg)  # the reward pipeline as train.py builds it
    env = make_env(OmegaConf.to_container(cfg.env, resolve=True), num_envs=2, seed=0)
    try:
        algorithm = construct(cfg, env, reward)
        assert isinstance(algorithm, Algorithm) and algorithm.reward_data in REWARD_DATA
        assert (algorithm.buffer is not None) == (algorithm.reward_data == "replay")
        # the reward pipeline is the trainer's, not the algorithm's: no weights of it inside
        assert not any(k.startswith("reward") for k in algorithm.state_dict())
        with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
            batch = env.rollout(STEPS, algorithm.policy, break_when_any_done=False)  # [2, 50]
        icm_before = [p.clone() for p in reward.components[0].parameters()]
        weights_before = [p.clone() for p in algorithm.parameters() if p.requires_grad]
        metrics = algorithm.update(reward.apply(batch, frames=0), frames=STEPS * 2)
        if (deferred := algorithm.take_deferred()) is not None:  # PPO's overlap_reward_train: the trainer's part
            metrics.update(deferred())
        assert metrics and all(isinstance(v, float) for v in metrics.values())
        assert any(k.startswith("loss/icm") for k in metrics), metrics  # the reward trained ...
        assert any(not torch.equal(a, b) for a, b in zip(icm_before, reward.components[0].parameters()))
        assert any(not torch.equal(a, b) for a, b in  # ... and so did the algorithm
                   zip(weights_before, (p for p in algorithm.parameters() if p.requires_grad)))
        twin = construct(cfg, env, reward)
        twin.load_state_dict(algorithm.state_dict())
        td = env.reset()
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            torch.testing.assert_close(twin.policy(td.clone())["action"], algorithm.policy(td.clone())["action"])
        assert twin.optimizer.state_dict()["state"].keys() == algorithm.optimizer.state_dict()["state"].keys()
    finally:
        env.close(raise_if_closed=False)


def test_an_algorithm_missing_a_member_fails_at_construction():
    class NoPolicy(Algorithm):
        reward_data = "batch"

        def __init__(self, *, lr: float = 1.0, **kwargs) -> None:
            super().__init__(**kwargs)

        def update(self, batch, *, frames=0):
            return {}

    with pytest.raises(TypeError, match="NoPolicy does not meet the algorithm contract.*no policy"):
        NoPolicy()
    assert list(inspect.signature(NoPolicy).parameters)[0] == "lr"  # config validation reads it

    class NoUpdate(Algorithm):
        reward_data = "batch"

    with pytest.raises(TypeError, match="abstract method update"):
        NoUpdate()


def test_a_target_that_is_not_an_algorithm_is_named(make_cfg):
    cfg = make_cfg()
    OmegaConf.set_struct(cfg, False)
    cfg.algorithm = OmegaConf.create({"_target_": "builtins.dict"})  # accepts any keyword
    with pytest.raises(ConfigError, match=r"algorithm._target_=builtins.dict: not an empower_rl"):
        build_pieces(cfg)
