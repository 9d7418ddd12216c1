"""PPO learns: a task that a broken update would not solve, through the repo's env path."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.envs import make_env, probe_specs

PENDULUM = {"task": "Pendulum-v1", "max_episode_steps": 200}
BATCHES = 60  # x 8 envs x 200 steps: 96,000 frames
THRESHOLD = -700.0  # see the test's docstring


@pytest.mark.slow
def test_ppo_learns_pendulum():
    """End to end on a classic continuous task with a dense reward: PPO swings Pendulum up
    within 96,000 frames (8 envs x one 200-step episode per batch, 10 epochs of minibatches of
    200, 64x64 networks; lr 1e-3, gamma 0.9 and no entropy bonus, as rl-baselines3-zoo's
    Pendulum PPO).

    Measured (issue 13) on the same 10 evaluation episodes, seeds 0-4 (network init, env and
    sampling; seed 0 is this test), one thread, 95-117 s each on a loaded 2-core machine:
    -188, -187, -202, -236 and -204 at 96,000 frames (evaluated along the way, two seeds were
    still at -365 and -504 at 80,000: the budget has little to spare). The untrained policy scores -1,632..-1,148 on these episodes (5 seeds); seed 0
    with the advantage's sign flipped in the update scores -1,744, and with lr 0 -1,205. The
    threshold, -700, lies midway: 464 under the worst trained seed, 448 over the best
    untrained one."""
    from empower_rl.algorithms.ppo import PPO
    from empower_rl.evaluate import Evaluator

    probe = probe_specs(PENDULUM)  # shapes from a one-env probe, as build.build_pieces reads them
    train_env = make_env(PENDULUM, num_envs=8, seed=0)  # seeds torch too: network init and sampling
    ppo = PPO(observation_spec=probe.observation_spec, action_spec=probe.action_spec,
              policy_keys=["observation"], hidden=(64, 64), lr=1e-3, gamma=0.9, epochs=10,
              minibatch_size=200, entropy_coeff=0.0)
    probe.close(raise_if_closed=False)
    evaluator = Evaluator(PENDULUM, episodes=10, seed=123)
    frames = 0
    try:
        for _ in range(BATCHES):
            with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
                batch = train_env.rollout(200, ppo.policy, break_when_any_done=False)
            ppo.update(batch, frames=frames)
            frames += batch.numel()
        score = evaluator(ppo.policy)["eval/episode_return"]
    finally:
        train_env.close(raise_if_closed=False)
        evaluator.close()
    assert score > THRESHOLD, score
