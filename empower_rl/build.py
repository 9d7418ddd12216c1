"""The pieces of a run, built from its config: the env config, the reward pipeline and the
algorithm (shapes read from the env's specs), the seed, and the run's W&B name, group and
tags. ``train.run`` and the tools that load a trained run (analysis/) build with these."""

from __future__ import annotations

import random

import numpy as np
import torch
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from empower_rl.algorithms.base import Algorithm
from empower_rl.config import ConfigError, _choice
from empower_rl.envs import probe_specs
from empower_rl.rewards import MissingKeyError


def build(node: DictConfig, **kwargs):
    """``instantiate`` with call-site objects (specs) that OmegaConf cannot hold."""
    return instantiate(node, _partial_=True)(**kwargs)


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def bound_used(cfg: DictConfig) -> bool:
    """Whether a component of the reward reads ``bound`` (its class declares
    :attr:`~empower_rl.rewards.IntrinsicReward.reads_bound`)."""
    return any(get_class(c._target_).reads_bound for c in (cfg.reward.get("components") or {}).values())


def run_identity(cfg: DictConfig) -> tuple[str, str, list[str]]:
    """The run's name, W&B group and tags, from Hydra's runtime choices (read from the config
    itself when it was composed without them, :func:`empower_rl.config.config_choice`).

    A W&B group is one curve of a figure: the figure (``logger.group``, else the experiment,
    else the env) with the algorithm, the reward and, when the reward reads it, the bound, so
    ``algorithm=ppo,sac`` or a bound sweep never average into one group. The name adds the
    env and the seed."""
    choices = {g: c for g in ("algorithm", "reward", "env", "bound", "experiment") if (c := _choice(cfg, g))}
    algo, reward = choices.get("algorithm", "ppo"), choices.get("reward", "none")
    bound = [choices["bound"]] if bound_used(cfg) and "bound" in choices else []
    figure = cfg.logger.group or choices.get("experiment") or cfg.env.name
    group = "-".join([figure, algo, reward, *bound])
    tags = [f"{g}:{choices[g]}" for g in ("algorithm", "reward", "env", "bound", "experiment") if g in choices]
    if not bound_used(cfg):  # sweeps cross bound with every reward; say which runs ignore it
        tags = [t if not t.startswith("bound:") else f"{t}(unused)" for t in tags]
    return "-".join([algo, reward, *bound, cfg.env.name, f"s{cfg.seed}"]), group, tags + [f"figure:{figure}"] + list(cfg.logger.tags)


def env_config(cfg: DictConfig, *, note: bool = False):
    """``cfg.env`` as the run's envs are built from it: with the skill primer and ``skill`` in
    ``policy_keys`` when the reward reads the skill (:func:`empower_rl.rewards.diayn.with_skills`);
    with ``note``, also the line saying what was added (None when nothing was)."""
    from empower_rl.rewards.diayn import with_skills

    env_cfg, added = with_skills(OmegaConf.to_container(cfg.env, resolve=True),
                                 OmegaConf.to_container(cfg.reward, resolve=False) if "reward" in cfg else None)
    return (env_cfg, added) if note else env_cfg


def build_pieces(cfg: DictConfig):
    """The env config, reward pipeline and algorithm of ``cfg``, shapes read from the specs."""
    env_cfg = env_config(cfg)
    specs = probe_specs(env_cfg)
    try:
        reward = build(cfg.reward, observation_spec=specs.observation_spec, action_spec=specs.action_spec)
    except MissingKeyError as err:
        raise ConfigError(f"env={cfg.env.name} (task {cfg.env.task}): {err}") from err
    finally:
        specs.close(raise_if_closed=False)
    algorithm = build(cfg.algorithm, observation_spec=specs.observation_spec, action_spec=specs.action_spec,
                      policy_keys=env_cfg["policy_keys"], reward=reward, env=env_cfg, device=cfg.device)
    if not isinstance(algorithm, Algorithm):
        raise ConfigError(f"algorithm._target_={cfg.algorithm._target_}: not an empower_rl.algorithms.base.Algorithm "
                          "(the contract train.py calls: policy, update(batch, *, frames), reward_data)")
    return env_cfg, reward, algorithm


def keeps_replay(cfg: DictConfig, algorithm: Algorithm) -> bool:
    """Whether checkpoints carry the algorithm's replay buffer (``checkpoint_replay``)."""
    return bool(cfg.get("checkpoint_replay", True)) and algorithm.buffer is not None
