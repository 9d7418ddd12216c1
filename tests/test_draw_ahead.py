"""``algorithm.draw_ahead``: a batch's replay samples drawn before its steps, their rewards
recomputed in chunks, are the samples and rewards of drawing them one at a time."""

from __future__ import annotations

import statistics

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.config import ConfigError
from empower_rl.keys import INTRINSIC, W_ICM

from .test_offpolicy import STEPS, algorithm, env, reward_pipeline  # noqa: F401 (env: a fixture)

N = 12  # samples a "batch" of steps draws


def filled_sac(make_cfg, env, *overrides, reward_overrides=()):
    """SAC + Empowerment+ICM (a constant switch threshold) whose buffer holds two batches and
    whose reward networks trained on them (``reward_train=batch``), no SAC step taken."""
    torch.manual_seed(0)
    reward = reward_pipeline(make_cfg, "empowerment_icm", env, "reward.adaptive.calibrate=null", *reward_overrides)
    sac = algorithm(make_cfg, "sac", env, "algorithm.batch_size=16", "algorithm.reward_train=batch",
                    "algorithm.warmup_frames=100000", *overrides, reward=reward)
    for i in range(2):
        env.set_seed(i)
        with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
            rollout = env.rollout(STEPS, sac.policy, break_when_any_done=False)
        sac.update(reward.apply(rollout))
    return sac, reward


def one_at_a_time(sac, seed: int):
    torch.manual_seed(seed)
    return [sac.sample() for _ in range(N)]


@pytest.mark.parametrize("average", ["batch", "step"])  # the default reward's switch, and the paper's
def test_drawn_ahead_samples_carry_the_rewards_each_would_get_alone(make_cfg, env, average):
    sac, reward = filled_sac(make_cfg, env, "algorithm.draw_ahead=true", "algorithm.draw_chunk=5",
                             reward_overrides=(f"reward.adaptive.average={average}",))
    # the switch's threshold at the median of the samples' own mean ICM errors and its slope
    # steep across their spread: about half the samples mix towards empowerment, half towards
    # ICM, so a mean over all the drawn samples would show
    means = [float(s.get(("next", INTRINSIC, "icm")).mean()) for s in one_at_a_time(sac, seed=1)]
    reward.mix.adaptive["threshold"] = statistics.median(means)
    reward.mix.adaptive["slope"] = 8.0 / (max(means) - min(means))
    alone = one_at_a_time(sac, seed=1)
    torch.manual_seed(1)
    ahead = sac.draw(N)  # chunks of 5, 5 and 2 samples
    assert len(ahead) == N and all(s.shape == alone[0].shape for s in ahead)
    for a, b in zip(ahead, alone):
        # the same rows, and the same pointwise rewards (bit for bit on the machine this was
        # written on; a matmul over more rows may round otherwise elsewhere)
        for key in [("observation",), ("next", INTRINSIC, "icm"), ("next", INTRINSIC, "empowerment")]:
            torch.testing.assert_close(a.get(key), b.get(key), rtol=1e-6, atol=1e-6, msg=str(key))
        # the mix on each sample alone: averaging over all the drawn samples instead would move
        # w_icm by more than 0.25 (below); 1e-3 leaves room for the switch's steep slope
        for key in [("next", INTRINSIC, W_ICM), ("next", "intrinsic_reward"), ("next", "reward")]:
            torch.testing.assert_close(a.get(key), b.get(key), rtol=0, atol=1e-3, msg=str(key))
    weights = [float(s.get(("next", INTRINSIC, W_ICM)).mean()) for s in alone]
    assert min(weights) < 0.25 and max(weights) > 0.75, weights  # the samples' switches differ
    assert len({float(s.get(("next", "reward")).sum()) for s in ahead}) == N  # N different samples


def test_draw_ahead_takes_the_same_steps(make_cfg, env):
    """An update with ``draw_ahead`` takes as many steps, each on a drawn sample."""
    sac, reward = filled_sac(make_cfg, env, "algorithm.draw_ahead=true", "algorithm.warmup_frames=0",
                             "algorithm.updates_per_frame=0.1")
    seen = []
    step = sac.step
    sac.step = lambda sample: (seen.append(sample.shape), step(sample))[1]
    env.set_seed(5)
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        rollout = env.rollout(STEPS, sac.policy, break_when_any_done=False)
    metrics = sac.update(reward.apply(rollout))
    assert metrics["train/updates"] == 10 and seen == [torch.Size([16])] * 10


def test_draw_ahead_refuses_rewards_that_change_between_samples(make_cfg, env):
    with pytest.raises(ConfigError, match="algorithm.draw_ahead=true: needs algorithm.reward_train=batch"):
        algorithm(make_cfg, "sac", env, "algorithm.draw_ahead=true")
