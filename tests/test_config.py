"""Every file of every config group composes, and instantiates into a working object."""

from __future__ import annotations

import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from empower_rl.build import build
from empower_rl.config import ConfigError, check_group_choices, group_options
from empower_rl.envs import make_env

from .conftest import CONF

GROUPS = sorted(p.name for p in CONF.iterdir() if p.is_dir())


def test_groups_are_the_designed_ones():
    assert {"algorithm", "reward", "env", "bound", "logger", "collector", "experiment"} <= set(GROUPS)


@pytest.mark.parametrize(
    "group,option", [(g, o) for g in GROUPS for o in group_options(g)], ids=lambda x: str(x)
)
def test_every_option_composes(make_cfg, group, option):
    cfg = make_cfg(f"{group}={option}")
    OmegaConf.to_container(cfg, resolve=True)  # every interpolation resolves


@pytest.fixture(scope="module")
def specs():
    from .conftest import CONF as conf

    env_cfg = OmegaConf.to_container(OmegaConf.load(conf / "env" / "fetch_pick_place.yaml"))
    env = make_env(env_cfg, num_envs=1)
    yield env
    env.close(raise_if_closed=False)


@pytest.mark.parametrize("option", group_options("algorithm"))
def test_algorithms_instantiate(make_cfg, specs, option):
    cfg = make_cfg(f"algorithm={option}", "env=fetch_pick_place")
    algo = build(cfg.algorithm, observation_spec=specs.observation_spec, action_spec=specs.action_spec,
                 policy_keys=list(cfg.env.policy_keys), env=OmegaConf.to_container(cfg.env, resolve=True))
    td = specs.reset()
    assert algo.policy(td)["action"].shape == specs.action_spec.shape


@pytest.mark.parametrize("option", group_options("reward"))
def test_rewards_instantiate(make_cfg, option):
    from empower_rl.build import env_config
    from empower_rl.envs import probe_specs

    cfg = make_cfg(f"reward={option}")
    specs = probe_specs(env_config(cfg))  # the env as the run builds it (a skill reward adds the skill)
    try:
        reward = build(cfg.reward, observation_spec=specs.observation_spec, action_spec=specs.action_spec)
    finally:
        specs.close(raise_if_closed=False)
    assert hasattr(reward, "update") and hasattr(reward, "forward")


@pytest.mark.parametrize("option", group_options("bound"))
def test_bounds_instantiate(make_cfg, option):
    bound = instantiate(make_cfg(f"bound={option}").bound)(x_dim=4, y_dim=12, z_dim=25)
    assert sum(p.numel() for p in bound.parameters()) > 0


@pytest.mark.parametrize("option", group_options("env"))
def test_envs_instantiate(make_cfg, option):
    cfg = make_cfg(f"env={option}")
    env = make_env(OmegaConf.to_container(cfg.env, resolve=True), num_envs=1)
    td = env.reset()
    for key in cfg.env.policy_keys:
        assert key in td.keys()
    assert "object_state" in td.keys()
    env.close()


@pytest.mark.parametrize("option", group_options("logger"))
def test_loggers_instantiate(make_cfg, tmp_path, option):
    from empower_rl.logging import RunLogger

    cfg = make_cfg(f"logger={option}")
    logger = RunLogger(tmp_path, backends=list(cfg.logger.backends), total_frames=10, progress=False,
                       config={"seed": 0})
    logger.log({"train/x": 1.0}, step=1)
    logger.close()
    assert (tmp_path / "csv" / "scalars" / "train" / "x.csv").read_text().strip() == "1,1.0"


def test_env_count_comes_from_the_env(make_cfg):
    assert make_cfg().collector.num_envs == make_cfg().env.num_envs


def test_unknown_option_names_the_group_and_the_choices():
    with pytest.raises(ConfigError, match=r"env=fetch_bx: no such env; choose one of .*fetch_pick_place"):
        check_group_choices(["env=fetch_bx"])
    with pytest.raises(ConfigError, match=r"reward=icn: no such reward"):
        check_group_choices(["seed=0,1", "reward=none,icn"])
    check_group_choices(["env=fetch_pick_place", "seed=3", "collector.num_envs=4"])


@pytest.mark.parametrize("reward,used", [("none", False), ("icm", False), ("rnd", False),
                                         ("empowerment", True), ("empowerment_icm", True)])
def test_a_bound_no_reward_reads_is_recorded_as_unused(make_cfg, reward, used):
    from empower_rl.build import bound_used

    assert bound_used(make_cfg(f"reward={reward}", "bound=vlb")) is used


@pytest.mark.parametrize("reward", group_options("reward"))
def test_a_reward_declares_reading_the_bound_exactly_when_the_bound_changes_it(make_cfg, reward):
    """``bound_used`` reads the components' classes (``reads_bound``); held against the config
    itself: the resolved reward differs between bounds exactly when it is declared."""
    from empower_rl.build import bound_used

    by_bound = {str(OmegaConf.to_container(make_cfg(f"reward={reward}", f"bound={b}").reward, resolve=True))
                for b in group_options("bound")}
    assert bound_used(make_cfg(f"reward={reward}")) is (len(by_bound) > 1)


def test_env_picks_the_papers_bound_unless_the_command_line_does(make_cfg):
    assert make_cfg("env=pr2_box").bound._target_.endswith("VLBBound")
    assert make_cfg("env=fetch_box").bound._target_.endswith("JSDBound")
    assert make_cfg("env=pr2_box", "bound=kld").bound._target_.endswith("KLDBound")


def test_a_task_without_a_registered_length_needs_max_episode_steps(make_cfg):
    """``env.max_episode_steps=null`` means the task's registered length; a task that registers
    none is refused in one line by the preflight, not at the run's first evaluation."""
    import gymnasium as gym

    from empower_rl.config import validate

    task = "EmpowerRL-Test/NoLength-v0"
    if task not in gym.registry:
        gym.register(task, entry_point="envs.fetch_box:FetchBoxEnv", max_episode_steps=None)
    base = ("env.backend=gymnasium", f"env.task={task}")
    with pytest.raises(ConfigError, match=f"env.max_episode_steps=null: {task} has no registered episode length; give one"):
        validate(make_cfg(*base, "env.max_episode_steps=null"))
    validate(make_cfg(*base, "env.max_episode_steps=50"))
