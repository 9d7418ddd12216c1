"""Contracts that every file of a config group must meet, its cases discovered from conf/:
a new env, reward or experiment file is tested without editing a list here."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import get_class
from omegaconf import OmegaConf
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type

from empower_rl.build import build
from empower_rl.config import ENV_SETTINGS, group_options, sweep_jobs, validate
from empower_rl.envs import make_env, probe_specs

from .conftest import CONF, TINY, grid

ENVS = group_options("env")
EXPERIMENTS = group_options("experiment")
REWARDS = group_options("reward")
T = 20  # steps of the batch-path rollout


# -- env files ------------------------------------------------------------------------

@pytest.mark.parametrize("experiment", [None, *EXPERIMENTS], ids=str)
@pytest.mark.parametrize("env", grid(ENVS, default=("fetch_box", "pr2_box")))  # the rest: -m grid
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


# -- reward pipelines -------------------------------------------------------------------

def pipeline(cfg, specs):
    """The reward pipeline of ``cfg`` as build.build_pieces builds it: shapes from the specs
    of a one-env probe of the env."""
    return build(cfg.reward, observation_spec=specs.observation_spec, action_spec=specs.action_spec)


@pytest.fixture(scope="module")
def default_env():
    """The default env's config and a one-env probe of its specs."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(CONF), version_base="1.3"):
        env_cfg = OmegaConf.to_container(compose("config").env, resolve=True)
    specs = probe_specs(env_cfg)
    yield env_cfg, specs
    specs.close(raise_if_closed=False)


@pytest.mark.parametrize("reward", REWARDS)
def test_reward_pipeline_on_the_env_path_and_the_batch_path(make_cfg, default_env, reward):
    """Every conf/reward file (multi-component ones with their RewardMix included), with the
    default env: attached last to an env, its specs hold (check_env_specs); on a collected
    batch [2, T] of the policy, ``apply`` writes the DESIGN.md reward keys, finite and of the
    contract's shapes, and ``update`` trains every component (a finite loss each, and an
    optimizer step). Under a second each: not marked slow."""
    cfg = make_cfg(f"reward={reward}")
    env_cfg, specs = default_env
    from empower_rl.build import env_config

    if env_config(cfg) != env_cfg:  # a skill reward: the env as the run builds it, with the skill
        env_cfg = env_config(cfg)
        specs = probe_specs(env_cfg)
    names = list(cfg.reward.components or {})

    # the env path (_step): the pipeline appended to a small env stepped in this process
    attached = make_env(env_cfg, num_envs=2, seed=1)
    attached.append_transform(pipeline(cfg, specs))  # a transform belongs to one env: its own instance
    try:
        check_env_specs(attached)
    finally:
        attached.close(raise_if_closed=False)

    # the batch path: what the trainer does with each collected batch
    reward_module = pipeline(cfg, specs)
    assert [c.name for c in reward_module.components] == names
    algorithm = build(cfg.algorithm, observation_spec=specs.observation_spec, action_spec=specs.action_spec,
                      policy_keys=env_cfg["policy_keys"])
    env = make_env(env_cfg, num_envs=2, seed=0)
    try:
        with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
            batch = env.rollout(T, algorithm.policy, break_when_any_done=False)
    finally:
        env.close(raise_if_closed=False)
    task_reward = batch.get(("next", "reward")).clone()
    batch = reward_module.apply(batch)
    keys = {("next", "reward"): (2, T, 1), ("next", "extrinsic_reward"): (2, T, 1),
            ("next", "intrinsic_reward"): (2, T, 1),
            **{("next", "intrinsic", n): (2, T) for n in names},
            **{("next", "intrinsic", f"{n}_norm"): (2, T) for n in names},
            **({("next", "intrinsic", "w_icm"): (2, T)} if cfg.reward.adaptive else {})}
    for key, shape in keys.items():
        value = batch.get(key)
        assert value.shape == shape and value.dtype == torch.float32, (key, value.shape, value.dtype)
        assert torch.isfinite(value).all(), key
    torch.testing.assert_close(batch.get(("next", "extrinsic_reward")), task_reward)
    torch.testing.assert_close(batch.get(("next", "reward")),
                               task_reward + cfg.reward.beta * batch.get(("next", "intrinsic_reward")))

    metrics = reward_module.update(batch)
    # named losses, and the adaptive switch's threshold where there is one
    assert all(k.startswith("loss/") or k == "reward/threshold" for k in metrics), metrics
    assert all(torch.isfinite(torch.tensor(v)) for v in metrics.values()), metrics
    # (a calibrating switch has none until its calibration batches are in: one batch here)
    constant = bool(cfg.reward.adaptive) and not cfg.reward.adaptive.get("calibrate")
    assert ("reward/threshold" in metrics) == constant, metrics
    for component in reward_module.components:  # each reports its loss and took an optimizer step
        assert any(k.startswith(f"loss/{component.name}") for k in metrics), (component.name, metrics)
        assert component.optimizer().state, component.name
    assert names or not metrics  # reward=none: nothing to train


def test_every_reward_component_is_an_intrinsic_reward(make_cfg):
    """What build.bound_used and the pipeline rely on: each component's _target_ is an
    IntrinsicReward (the contract of empower_rl/rewards/base.py)."""
    from empower_rl.rewards import IntrinsicReward

    for reward in REWARDS:
        for name, node in (make_cfg(f"reward={reward}").reward.components or {}).items():
            assert issubclass(get_class(node._target_), IntrinsicReward), (reward, name)


# -- experiments -----------------------------------------------------------------------

@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_each_job_validates_at_the_tiny_budget(make_cfg, experiment):
    """Each conf/experiment file composes with its own defaults and validates; and every job
    of its sweep (one seed) validates with debug=tiny, whose budget wins over the experiment's."""
    validate(make_cfg(f"experiment={experiment}"))
    tiny = make_cfg(*TINY)
    jobs = sweep_jobs([f"experiment={experiment}", "seed=0", *TINY])
    assert jobs
    for job in jobs:
        validate(job)
        budget = ("num_envs", "num_workers", "frames_per_batch", "total_frames")  # not a preset's stagger
        assert {k: job.collector[k] for k in budget} == {k: tiny.collector[k] for k in budget}
        assert job.checkpoint_every_frames == tiny.checkpoint_every_frames


@pytest.mark.parametrize("debug", group_options("debug"))
@pytest.mark.parametrize("algorithm", group_options("algorithm"))
def test_every_debug_choice_has_each_algorithms_own_settings(debug, algorithm):
    """conf/config.yaml applies conf/debug/algorithm/<debug>_<algorithm>.yaml as optional (there
    is no debug file when debug=null): a missing one would be skipped in silence."""
    assert (CONF / "debug" / "algorithm" / f"{debug}_{algorithm}.yaml").is_file()


# -- algorithms ------------------------------------------------------------------------
# the algorithm contract, on every conf/algorithm file: tests/test_algorithm_contract.py
