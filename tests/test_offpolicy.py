"""Off-policy learners: replay-time intrinsic rewards (SAC), HER relabelling (DDPG+HER),
exploration only while collecting, the goal-env check, and tiny end-to-end runs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.build import build
from empower_rl.config import ConfigError
from empower_rl.envs import make_env
from empower_rl.train import run

from .conftest import CONF, TINY

PICK_PLACE = OmegaConf.to_container(OmegaConf.load(CONF / "env" / "fetch_pick_place.yaml"))
STEPS = 50  # one Fetch episode


def algorithm(make_cfg, option: str, env, *overrides: str, reward=None):
    cfg = make_cfg(f"algorithm={option}", "env=fetch_pick_place", *overrides)
    return build(cfg.algorithm, observation_spec=env.observation_spec, action_spec=env.action_spec,
                 policy_keys=list(cfg.env.policy_keys), reward=reward,
                 env=OmegaConf.to_container(cfg.env, resolve=True))


def reward_pipeline(make_cfg, option: str, env, *overrides: str):
    cfg = make_cfg(f"reward={option}", *overrides)
    return build(cfg.reward, observation_spec=env.observation_spec, action_spec=env.action_spec)


class Replay:
    """A policy that replays recorded actions ``[num_envs, T, A]`` one step at a time."""

    def __init__(self, actions: torch.Tensor) -> None:
        self.actions, self.t = actions, 0

    def __call__(self, td):
        td.set("action", self.actions[:, self.t])
        self.t += 1
        return td


@pytest.fixture(scope="module")
def env():
    e = make_env(PICK_PLACE, num_envs=2, seed=0)
    yield e
    e.close(raise_if_closed=False)


def icm_via_env(make_cfg, icm_state, actions):
    """The env path (``_step``): an ICM twin with the given weights attached to a fresh env
    that replays ``actions`` from the same seed (MuJoCo steps deterministically)."""
    twin = reward_pipeline(make_cfg, "icm", make_env(PICK_PLACE, num_envs=1)).components[0]
    twin.load_state_dict(icm_state)
    attached = TransformedEnv(make_env(PICK_PLACE, num_envs=2, seed=0), twin)
    try:
        rollout = attached.rollout(STEPS, Replay(actions), break_when_any_done=False)
    finally:
        attached.close()
    return rollout.get(("next", "intrinsic", "icm")).reshape(-1), rollout.get(("next", "observation")).reshape(-1, 25)


@pytest.mark.slow
def test_replay_samples_carry_intrinsic_rewards_of_the_current_networks(make_cfg, env):
    torch.manual_seed(0)
    # PyTorch's init: a zero-initialized forward model already predicts these still
    # transitions exactly, so "the model improved on them" could not be seen
    reward = reward_pipeline(make_cfg, "icm", env, "reward.components.icm.zero_init=false")
    sac = algorithm(make_cfg, "sac", env, "algorithm.batch_size=64", "algorithm.warmup_frames=100000",
                    reward=reward)
    icm = reward.components[0]
    env.set_seed(0)
    rollout = env.rollout(STEPS, break_when_any_done=False)  # random actions, [2, 50]
    sac.update(reward.apply(rollout))  # stored; warm-up, so no SAC step yet

    def sample_and_compare():
        sample, info = sac.sample(return_info=True)
        idx = torch.as_tensor(info["index"])
        via_env, next_obs = icm_via_env(make_cfg, icm.state_dict(), rollout["action"])
        torch.testing.assert_close(sample["next", "observation"], next_obs[idx])  # same transitions
        torch.testing.assert_close(sample["next", "intrinsic", "icm"], via_env[idx])
        return via_env, sample

    first, sample = sample_and_compare()
    for _ in range(20):  # the reward networks learn on the replay sample
        reward.update(sample)
    second, _ = sample_and_compare()
    assert not torch.allclose(first, second)  # the stored rewards would have gone stale
    assert (second.mean() < first.mean())  # ICM's forward model improved on those transitions


@pytest.mark.parametrize("reward_train,every", [("sample", 1), ("sample", 5), ("batch", 1)])
def test_reward_train_sets_what_trains_when_and_samples_carry_the_current_networks_rewards(
        make_cfg, env, reward_train, every):
    """``reward_train=sample``: one reward-network step per ``reward_update_every``-th replay
    sample; ``batch``: one per collected batch (its 100 frames < minibatch_size), warm-up batch
    included. Either way every sample the algorithm steps on carries the rewards of the
    networks of that moment, not the stale ones stored at collection."""
    torch.manual_seed(0)
    reward = reward_pipeline(make_cfg, "icm", env, "reward.components.icm.zero_init=false")
    sac = algorithm(make_cfg, "sac", env, "algorithm.batch_size=16", "algorithm.warmup_frames=250",
                    "algorithm.updates_per_frame=0.25", f"algorithm.reward_update_every={every}",
                    f"algorithm.reward_train={reward_train}", reward=reward)
    icm = reward.components[0]
    steps = []
    icm.optimizer().register_step_post_hook(lambda *_: steps.append(1))
    checked = []
    sample = sac.sample

    def checked_sample(**kw):  # what the replay loop draws, compared before the step uses it
        out, info = sample(return_info=True)
        idx = torch.as_tensor(info["index"])
        stored = sac.buffer.storage.get(idx).get(("next", "intrinsic", "icm"))
        with torch.no_grad():
            current = icm.errors(out)
        torch.testing.assert_close(out.get(("next", "intrinsic", "icm")), current)
        checked.append(not torch.allclose(out.get(("next", "intrinsic", "icm")), stored))
        return (out, info) if kw.get("return_info") else out

    sac.sample = checked_sample
    per_batch = []
    for i in range(3):  # 100 frames each; the first two are warm-up
        env.set_seed(i)
        with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
            rollout = env.rollout(STEPS, sac.policy, break_when_any_done=False)
        before = len(steps)
        metrics = sac.update(reward.apply(rollout))
        n_updates = int(metrics.get("train/updates", 0))
        per_batch.append((len(steps) - before, n_updates))
        assert ("loss/icm" in metrics) == (reward_train == "batch" or n_updates > 0)
    if reward_train == "sample":
        assert per_batch == [(0, 0), (0, 0), (-(-25 // every), 25)]
    else:
        assert per_batch == [(1, 0), (1, 0), (1, 25)]
    # recomputed: once trained, the networks' values differ from those stored at collection
    # (schedule "sample" first trains on the first sample, after drawing it)
    assert len(checked) == 25 and all(checked[1 if reward_train == "sample" else 0:])


def synthetic_episodes(n_episodes: int, steps: int = 10, dx: float = 0.01) -> TensorDict:
    """Episodes ``[n_episodes * steps]`` whose object moves ``dx`` along x per step, with a
    fixed far-away goal (reward 0): a substituted future goal k steps ahead is k·dx away."""
    t = torch.arange(steps, dtype=torch.float32).repeat(n_episodes)
    episode = torch.arange(n_episodes).repeat_interleave(steps).float()
    achieved = torch.stack([t * dx, episode, torch.zeros_like(t)], -1)
    goal = torch.full_like(achieved, 10.0)
    done = (t == steps - 1).unsqueeze(-1)
    n = t.numel()
    return TensorDict({
        "observation": torch.randn(n, 25), "achieved_goal": achieved, "desired_goal": goal,
        "action": torch.zeros(n, 4),
        "next": {"observation": torch.randn(n, 25), "achieved_goal": achieved + torch.tensor([dx, 0, 0]),
                 "desired_goal": goal, "reward": torch.zeros(n, 1), "extrinsic_reward": torch.zeros(n, 1),
                 "done": done, "terminated": torch.zeros_like(done), "truncated": done},
    }, [n])


def test_her_relabels_with_future_goals_and_the_tasks_reward(make_cfg, env):
    torch.manual_seed(0)
    her = algorithm(make_cfg, "ddpg_her", env)
    data = synthetic_episodes(20)
    her.buffer.extend(data)
    sample, info = her.buffer.sample(return_info=True)
    idx = torch.as_tensor(info["index"])
    n_her = int(her.buffer.her_ratio * len(idx))
    assert her.buffer.her_ratio == pytest.approx(0.8)  # replay_k = 4

    relabelled = sample[:n_her]
    goal = relabelled["desired_goal"]
    # future strategy on the goal achieved after acting: same episode, step t or later
    assert torch.equal(goal[:, 1], data["achieved_goal"][idx[:n_her], 1])
    ahead = torch.round((goal[:, 0] - data["next", "achieved_goal"][idx[:n_her], 0]) / 0.01)
    assert (ahead >= 0).all() and (ahead <= 9).all() and (ahead == 0).any() and (ahead > 5).any()
    assert torch.equal(relabelled["next", "desired_goal"], goal)
    # the reward of the substituted goal is the task's own compute_reward (0/1, 0.05 m)
    task = gym.make(PICK_PLACE["task"]).unwrapped
    expected = task.compute_reward(relabelled["next", "achieved_goal"].numpy(), goal.numpy(), None)
    np.testing.assert_array_equal(relabelled["next", "extrinsic_reward"].squeeze(-1).numpy(), expected)
    assert 0 < expected.sum() < n_her  # both outcomes occur: the test can tell them apart
    # the rest keep their goal and reward
    assert torch.equal(sample[n_her:]["desired_goal"], data["desired_goal"][idx[n_her:]])
    assert not sample[n_her:]["next", "extrinsic_reward"].any()
    # the reward the critic learns from is the relabelled task reward (reward=none)
    reward = reward_pipeline(make_cfg, "none", env)
    torch.testing.assert_close(reward(sample.clone())["next", "reward"], sample["next", "extrinsic_reward"])


def test_exploration_noise_only_while_collecting(make_cfg, env):
    her = algorithm(make_cfg, "ddpg_her", env)
    td = env.reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a, b = her.policy(td.clone())["action"], her.policy(td.clone())["action"]
    assert torch.equal(a, b)
    with set_exploration_type(ExplorationType.RANDOM):
        c = her.policy(td.clone())["action"]
    assert not torch.equal(a, c)
    assert (c.abs() <= 1).all()


def test_ddpg_her_on_an_env_without_a_goal_names_both_choices(make_cfg, tmp_path):
    cfg = make_cfg(*TINY, "algorithm=ddpg_her", "env=fetch_box")
    with pytest.raises(ConfigError, match="algorithm=ddpg_her.*env=fetch_box"):
        run(cfg, run_dir=tmp_path)
    assert not any(tmp_path.iterdir())  # nothing written


@pytest.mark.slow
@pytest.mark.parametrize("option", ["sac", "ddpg_her"])
def test_checkpoint_round_trips_optimizer_and_normalizer(make_cfg, env, option):
    reward = reward_pipeline(make_cfg, "none", env)
    algo = algorithm(make_cfg, option, env, "algorithm.batch_size=32", "algorithm.warmup_frames=0", reward=reward)
    env.set_seed(0)
    algo.update(reward.apply(env.rollout(STEPS, algo.policy, break_when_any_done=False)))
    twin = algorithm(make_cfg, option, env)
    twin.load_state_dict(algo.state_dict())
    td = env.reset()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        torch.testing.assert_close(twin.policy(td.clone())["action"], algo.policy(td.clone())["action"])
    assert twin.steps == algo.steps > 0
    assert twin.optimizer.state_dict()["state"].keys() == algo.optimizer.state_dict()["state"].keys()


SMOKE = [("sac", "none", "fetch_sphere"), ("sac", "icm", "fetch_sphere"),
         ("sac", "empowerment_icm", "fetch_sphere"), ("ddpg_her", "none", "fetch_pick_place")]


@pytest.mark.slow
@pytest.mark.parametrize("option,reward,env_name", SMOKE, ids=lambda x: str(x))
def test_tiny_offpolicy_run(make_cfg, tmp_path, option, reward, env_name):
    cfg = make_cfg(*TINY, f"algorithm={option}", f"reward={reward}", f"env={env_name}",
                   "collector.total_frames=300", "evaluation.every_frames=300")
    metrics = run(cfg, run_dir=tmp_path)
    assert 0.0 <= metrics["eval/success_rate"] <= 1.0
    assert metrics["train/updates"] > 0 and np.isfinite(metrics["loss/actor"])
    if reward != "none":  # the reward networks trained on replay samples
        assert any(k.startswith("loss/icm") for k in metrics)


@pytest.mark.slow
def test_collector_workers_see_the_trained_normalizer(make_cfg, env):
    """The input statistics are buffers updated in place: the collector's weight sync must
    carry them to the worker processes, or the workers' actor would read raw inputs."""
    from empower_rl.envs import make_collector

    her = algorithm(make_cfg, "ddpg_her", env)
    collector = make_collector(PICK_PLACE, her.policy, num_envs=2, num_workers=2, frames_per_batch=100,
                               total_frames=200, seed=0)
    try:
        batches = iter(collector)
        first = next(batches)
        her.input_norm.update(first.reshape(-1))  # the trainer folds in a batch
        collector.update_policy_weights_()
        second = next(batches)
    finally:
        collector.shutdown()
    expected = her.input_norm.norms["observation"](second["observation"])
    torch.testing.assert_close(second["observation_norm"], expected)
    assert not torch.allclose(second["observation_norm"], second["observation"].clamp(-5, 5))


def test_her_td_targets_are_clipped_to_the_return_range(make_cfg, env):
    her = algorithm(make_cfg, "ddpg_her", env, "algorithm.clip_return=2.0")
    her.buffer.extend(synthetic_episodes(4))
    sample = her.sample()
    with torch.no_grad():  # a critic that overestimates wildly: the target stays in range
        her.critic[-1].module.net[-1].bias.fill_(1e6)
        target = her.loss.value_estimator.value_estimate(sample.clone())
    assert target.max() <= 2.0 and target.min() >= -2.0


def test_her_td_targets_read_the_online_normalizer(make_cfg, env):
    """TorchRL's SoftUpdate moves parameters only; the targets' copies of the normalizer's
    buffers must follow the online ones, or the TD target Q'(s', μ'(s')) sees every input
    clipped to ±5 (count 0) and ignores the next state (the bug behind docs/offpolicy.md's
    first runs). Before any optimizer step target and online weights are equal, so the
    target must be r + γ Q(s', μ(s')) computed with the online networks."""
    torch.manual_seed(0)
    her = algorithm(make_cfg, "ddpg_her", env, "algorithm.updates_per_frame=0.0")
    env.set_seed(0)
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        her.update(env.rollout(STEPS, her.policy, break_when_any_done=False))
    sample = her.sample()
    with torch.no_grad():
        target = her.loss.loss_value(sample.clone())[1]["target_value"]  # with the target networks
        nxt = sample.get("next").clone()
        her.critic(her.actor(nxt))
    expected = sample["next", "reward"].squeeze(-1) + 0.98 * nxt["state_action_value"].squeeze(-1)
    torch.testing.assert_close(target, expected)


@pytest.mark.slow
def test_ddpg_her_learns_fetch_reach():
    """End to end on the easiest goal task (gymnasium-robotics FetchReach, -1/0 reward):
    baselines' DDPG+HER on one worker solves it within a few thousand steps. Before the
    target-normalizer fix this stayed at 0.1-0.4 success up to 15,000 frames.

    Measured (issue 10) on the same 10 evaluation episodes, seeds 0-4 (network init, env,
    exploration), one thread: success 0.4-0.7 at 1,000 frames, 0.6-0.8 at 2,000, 0.8-1.0
    at 3,000 and 1.0 for every seed at 4,000, the number tested; the threshold, 0.8, allows
    two missed episodes of ten."""
    from empower_rl.algorithms.ddpg_her import DDPGHER
    from empower_rl.evaluate import Evaluator

    torch.manual_seed(0)
    reach = {"task": "FetchReach-v4", "info_keys": ["is_success"], "max_episode_steps": STEPS,
             "success_key": "is_success"}
    train_env = make_env(reach, num_envs=2, seed=0)
    her = DDPGHER(observation_spec=train_env.observation_spec, action_spec=train_env.action_spec,
                  policy_keys=["observation", "desired_goal"], env=reach)
    evaluator = Evaluator(reach, episodes=10, seed=123)
    try:
        for _ in range(40):  # 4,000 frames, 1,500 optimizer steps
            with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
                rollout = train_env.rollout(STEPS, her.policy, break_when_any_done=False)
            her.update(rollout)
        success = evaluator(her.actor)["eval/success_rate"]
    finally:
        train_env.close(raise_if_closed=False)
        evaluator.close()
    assert success >= 0.8


def test_replay_round_trips_in_place_even_after_wrapping(make_cfg, env, tmp_path):
    """checkpoint.save_replay/load_replay (``ReplayBuffer.dumps/loads``): a fresh buffer
    restored from the saved replay holds the same transitions at the same indices, with the
    same write cursor and count, so HER finds the same episodes and the next batch overwrites
    the same (oldest) slots; only the filled rows are written."""
    from empower_rl import checkpoint

    her = algorithm(make_cfg, "ddpg_her", env, "algorithm.buffer_size=50")
    data = synthetic_episodes(7)  # 70 transitions into 50 slots: wrapped, cursor at 20
    her.buffer.extend(data)
    checkpoint.save_replay(tmp_path, her.buffer, frames=70)
    checkpoint.save(tmp_path, {"frames": 70})
    twin = algorithm(make_cfg, "ddpg_her", env, "algorithm.buffer_size=50")
    assert checkpoint.load_replay(tmp_path, twin.buffer, frames=70) == 50
    torch.testing.assert_close(twin.buffer.storage[:50], her.buffer.storage[:50])
    assert twin.buffer.write_count == her.buffer.write_count == 70
    more = synthetic_episodes(1, dx=0.02)
    twin.buffer.extend(more.clone())
    her.buffer.extend(more.clone())  # both overwrite slots 20-29, the oldest episode
    torch.testing.assert_close(twin.buffer.storage[:50], her.buffer.storage[:50])
    sample, info = twin.buffer.sample(return_info=True)  # HER still samples within episodes
    assert sample["desired_goal"].shape == (twin.batch_size, 3)
    third = algorithm(make_cfg, "ddpg_her", env, "algorithm.buffer_size=50")
    with pytest.warns(UserWarning, match="from frame 70, the checkpoint from frame 80"):
        assert checkpoint.load_replay(tmp_path, third.buffer, frames=80) == 0
    assert len(third.buffer) == 0


def test_replay_checkpoint_writes_the_filled_rows_only(make_cfg, env, tmp_path):
    from empower_rl import checkpoint

    her = algorithm(make_cfg, "ddpg_her", env)  # a 1M-transition buffer, 30 of them filled
    her.buffer.extend(synthetic_episodes(3))
    saved = checkpoint.save_replay(tmp_path, her.buffer, frames=30)
    size = sum(f.stat().st_size for f in saved.rglob("*") if f.is_file())
    assert size < 1_000_000  # the full capacity would be ~1 GB
    twin = algorithm(make_cfg, "ddpg_her", env)
    checkpoint.save(tmp_path, {"frames": 30})
    assert checkpoint.load_replay(tmp_path, twin.buffer, frames=30) == 30
    torch.testing.assert_close(twin.buffer.storage[:30], her.buffer.storage[:30])


@pytest.mark.slow
def test_resumed_offpolicy_run_keeps_its_replay_buffer(make_cfg, tmp_path):
    first = make_cfg(*TINY, "algorithm=sac", "env=fetch_sphere", "collector.total_frames=200")
    run(first, run_dir=tmp_path)
    assert (tmp_path / "checkpoints" / "replay" / "frames").read_text() == "200"
    more = make_cfg(*TINY, "algorithm=sac", "env=fetch_sphere", "collector.total_frames=300",
                    f"resume={tmp_path}")
    run(more, run_dir=tmp_path)
    sizes = dict((int(s), float(v)) for s, v in (r.split(",") for r in
                 (tmp_path / "csv" / "scalars" / "train" / "buffer_size.csv").read_text().split()))
    assert sizes[300] == 300  # 200 restored + the 100 collected after resuming


@pytest.mark.slow
@pytest.mark.parametrize("loss_impl", ["lean"])  # conf/algorithm/sac.yaml's; torchrl's is tests/test_sac_lean.py's twin
def test_sac_learns_pendulum(loss_impl):
    """End to end on a classic continuous task with a dense reward: SAC swings Pendulum up
    within a few thousand steps.

    Measured (issue 10) on the same 10 evaluation episodes, with these settings (64x64
    networks, lr 1e-3, one update per frame after 1,000 warm-up frames), seeds 0-4 (network
    init, env and sampling), one thread: every seed swung up between 2,800 and 4,000
    frames (three of five still below -800 at 3,600), scoring -171..-156 at 4,000,
    -151..-149 at 4,800 and -301..-146 at 6,000, the number tested (seed 3 then loses part
    of an episode or two). A random policy scores -1,213..-1,120 on these episodes (5
    seeds). The threshold, -700, lies midway between the two: 400 under the worst trained
    seed, 420 over the best random one. The test's former settings (256x256, lr 3e-4)
    scored -1,116 at 6,000 frames, not yet swung up, on every machine. Measured with
    ``loss_impl=torchrl``; ``lean`` computes the same losses to float rounding."""
    from empower_rl.algorithms.sac import SAC
    from empower_rl.evaluate import Evaluator

    torch.manual_seed(0)
    pendulum = {"task": "Pendulum-v1", "max_episode_steps": 200}
    train_env = make_env(pendulum, num_envs=2, seed=0)
    sac = SAC(observation_spec=train_env.observation_spec, action_spec=train_env.action_spec,
              policy_keys=["observation"], warmup_frames=1000, updates_per_frame=1.0, hidden=(64, 64), lr=1e-3,
              loss_impl=loss_impl)
    evaluator = Evaluator(pendulum, episodes=10, seed=123)
    try:
        for _ in range(15):  # 6,000 frames, 5,000 SAC steps
            with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
                rollout = train_env.rollout(200, sac.policy, break_when_any_done=False)
            rollout.set(("next", "extrinsic_reward"), rollout.get(("next", "reward")).clone())
            sac.update(rollout)
        score = evaluator(sac.policy)["eval/episode_return"]
    finally:
        train_env.close(raise_if_closed=False)
        evaluator.close()
    assert score > -700, score


def test_success_curve_table_thins_rows_and_averages_train_success_since_the_last_row(tmp_path):
    from empower_rl.analysis.success_curve import table

    scalars = tmp_path / "csv" / "scalars"
    for name, rows in {"eval/success_rate": "10,0.1\n20,0.2\n30,0.3\n40,0.4\n50,0.5\n",
                       "eval/episode_return": "10,1\n20,2\n30,3\n40,4\n50,5\n",
                       "train/success_rate": "5,0.0\n15,0.2\n25,0.4\n35,0.6\n45,0.8\n"}.items():
        (scalars / name).parent.mkdir(parents=True, exist_ok=True)
        (scalars / f"{name}.csv").write_text(rows)
    rows = table(tmp_path, every=2).splitlines()[2:]
    assert rows == ["| 20 | 0.20 | 2.00 | 0.100 |", "| 40 | 0.40 | 4.00 | 0.500 |", "| 50 | 0.50 | 5.00 | 0.800 |"]
