"""DIAYN (issue 15): the skill primer, the reward's contract and its property, tiny runs.

tests/test_rewards.py checks the shipped ``reward=diayn`` and ``reward=empowerment_diayn``
with the other rewards (env path = batch path, specs, ParallelEnv); this file checks the
reward on a hand-built env with the primer, its state_dict round trip and what it learns.
The fixed-skill primer and per-skill evaluation: tests/test_skills.py.
"""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Composite, OneHot, Unbounded
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from empower_rl.envs import make_env
from empower_rl.rewards.base import MissingKeyError
from empower_rl.rewards.diayn import SKILL, DIAYNReward, skill_primer

from .conftest import grid

K = 5


def _env(seed: int = 0, n: int = 3):
    cfg = {"task": "EmpowerRL/FetchBox-v0", "backend": "batched", "kwargs": {}, "max_episode_steps": 10,
           "transforms": [{"_target_": "empower_rl.rewards.diayn.skill_primer", "skills": K}]}
    return make_env(cfg, num_envs=n, seed=seed)


def test_the_primer_draws_one_skill_per_episode_and_keeps_it():
    env = _env()
    try:
        check_env_specs(env)
        assert env.observation_spec[SKILL].shape == (3, K) and env.observation_spec[SKILL].dtype == torch.bool
        r = env.rollout(40, break_when_any_done=False)  # four 10-step episodes per env
        skill = r[SKILL].float().argmax(-1)  # [3, 40]
        assert (r[SKILL].sum(-1) == 1).all()  # one-hot
        episodes = skill.reshape(3, 4, 10)
        assert (episodes == episodes[..., :1]).all()  # fixed within each episode
        assert torch.equal(r["next", SKILL], r[SKILL])  # carried to "next"
    finally:
        env.close()
    with pytest.raises(ValueError, match=r"^skills=1: must be a number of skills >= 2$"):
        skill_primer(1)


def test_diayn_contract_env_path_equals_batch_path_and_state_dict_round_trips():
    env = _env(seed=1)
    reward = DIAYNReward(observation_spec=env.observation_spec, hidden=(64,))
    attached = TransformedEnv(env, reward)
    try:
        check_env_specs(attached)
        rollout = attached.rollout(20, break_when_any_done=False)
    finally:
        attached.close()
    key = ("next", "intrinsic", "diayn")
    assert rollout.get(key).abs().max() == 0  # untrained: q uniform, log q + log K = 0
    for _ in range(5):
        reward.update(rollout)
    via_env_twin = DIAYNReward(observation_spec=env.observation_spec, hidden=(64,))
    via_env_twin.load_state_dict(reward.state_dict())
    a = reward(rollout.exclude(key).clone()).get(key)
    b = via_env_twin(rollout.exclude(key).clone()).get(key)
    torch.testing.assert_close(a, b)
    assert a.abs().max() > 0  # training moved it
    assert via_env_twin.optimizer().state_dict()["state"].keys() == reward.optimizer().state_dict()["state"].keys()


def _data(separable: bool, n: int = 2000, seed: int = 0) -> tuple[TensorDict, Composite]:
    g = torch.Generator().manual_seed(seed)
    z = torch.randint(0, K, (n,), generator=g)
    obs = torch.randn(n, 6, generator=g)
    if separable:  # skill k leads to states around 2 e_k
        obs[torch.arange(n), z] += 2.0
    td = TensorDict({SKILL: torch.nn.functional.one_hot(z, K).bool(), "next": {"observation": obs}}, [n])
    spec = Composite(observation=Unbounded((6,)), skill=OneHot(K, dtype=torch.bool))
    return td, spec


@pytest.mark.parametrize("seed", grid([0, 1, 2], default=(0,)))  # seeds 1, 2: -m grid
def test_the_discriminator_tells_skills_apart_only_where_their_states_differ(seed):
    """Measured over seeds 0-2 (100 full-batch steps, lr 3e-3), mean reward on held-out samples:
    separable data 0.99-1.02 nats (log 5 = 1.61 is perfect; training samples 1.03-1.04), data
    where every skill visits the same states -0.04 to -0.05 (training samples 0.08: a little
    overfitting). Thresholds 0.8 and 0.15 sit outside both spreads."""
    torch.manual_seed(seed)
    means = {}
    for separable in (True, False):
        train, spec = _data(separable, seed=seed)
        test, _ = _data(separable, seed=seed + 100)
        reward = DIAYNReward(observation_spec=spec, hidden=(64,), lr=3e-3)
        for _ in range(100):
            reward.update(train)
        means[separable] = float(reward(test.clone())["next", "intrinsic", "diayn"].mean())
    assert means[True] > 0.8, means
    assert abs(means[False]) < 0.15, means


def test_diayn_without_a_skill_names_the_key():
    with pytest.raises(MissingKeyError, match=r"reward diayn reads 'skill', which the env does not emit; add the skill primer: env.transforms="):
        DIAYNReward(observation_spec=Composite(observation=Unbounded((6,))))


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
@pytest.mark.parametrize("reward", ["diayn", "empowerment_diayn"])
def test_a_tiny_run_of_each_skill_reward_trains_and_the_policy_reads_the_skill(make_cfg, tmp_path, reward, algorithm):
    from empower_rl import checkpoint
    from empower_rl.build import env_config
    from empower_rl.train import run

    from .conftest import TINY

    cfg = make_cfg(*TINY, f"reward={reward}", f"algorithm={algorithm}")
    env_cfg = env_config(cfg)
    assert env_cfg["policy_keys"][-1] == SKILL and env_cfg["transforms"][-1]["skills"] == K
    run(cfg, run_dir=tmp_path)
    rows = (tmp_path / "csv" / "scalars" / "reward" / "intrinsic" / "diayn.csv").read_text().split()
    assert rows and all(abs(float(r.split(",")[1])) < 10 for r in rows)
    assert any(k.startswith("diayn") or ".diayn." in k for k in checkpoint.load(tmp_path)["reward"])
