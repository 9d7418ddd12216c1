"""evaluation.sampled: the evaluation episodes once more with sampled actions (issue 26: the
screen's policies lift with their noise while their deterministic mean scores 0)."""

from __future__ import annotations

import torch
from torchrl.envs.utils import ExplorationType

from empower_rl.envs import probe_specs

PENDULUM = {"task": "Pendulum-v1", "max_episode_steps": 20}


def policy():
    from empower_rl.algorithms.ppo import PPO

    probe = probe_specs(PENDULUM)
    torch.manual_seed(0)
    ppo = PPO(observation_spec=probe.observation_spec, action_spec=probe.action_spec,
              policy_keys=["observation"], hidden=(16,))
    probe.close(raise_if_closed=False)
    return ppo.policy


def evaluate(sampled: bool, calls: int = 2):
    """Each call's metrics and the caller's torch generator state after them."""
    from empower_rl.evaluate import Evaluator

    pi = policy()
    evaluator = Evaluator(PENDULUM, episodes=3, seed=5, sampled=sampled)
    torch.manual_seed(1)
    try:
        metrics = [evaluator(pi) for _ in range(calls)]
    finally:
        evaluator.close()
    return metrics, torch.get_rng_state()


def test_sampled_episodes_add_their_metrics_and_leave_the_deterministic_ones_and_the_generator_alone():
    plain, plain_rng = evaluate(sampled=False)
    both, both_rng = evaluate(sampled=True)
    for p, b in zip(plain, both):
        assert set(p) == {"eval/episode_return"}
        assert set(b) == {"eval/episode_return", "eval/sampled/episode_return"}
        assert b["eval/episode_return"] == p["eval/episode_return"]  # the deterministic episodes as before
        assert b["eval/sampled/episode_return"] != b["eval/episode_return"]  # noise changed the actions
    # the second call's episodes are fresh ones, for both kinds
    assert both[0]["eval/sampled/episode_return"] != both[1]["eval/sampled/episode_return"]
    assert torch.equal(plain_rng, both_rng)  # training draws the same numbers with or without them


def test_sampled_episodes_start_where_the_deterministic_ones_do_and_repeat_for_a_seed():
    from empower_rl.evaluate import Evaluator

    pi = policy()
    evaluator = Evaluator(PENDULUM, episodes=3, seed=5, sampled=True)
    try:
        det = evaluator.rollout(pi)
        drawn = evaluator.rollout(pi, exploration=ExplorationType.RANDOM)
        again = evaluator.rollout(pi, exploration=ExplorationType.RANDOM)
    finally:
        evaluator.close()
    assert torch.equal(det["observation"][:, 0], drawn["observation"][:, 0])
    assert not torch.equal(det["action"], drawn["action"])
    assert torch.equal(drawn["action"], again["action"])  # their own seeded generator
