"""``env.transforms``: TorchRL transforms a config appends to every env, in the trainer's probe
and in each collector worker; a bad entry is refused in one line before anything runs."""

from __future__ import annotations

import pytest
import torch
from omegaconf import OmegaConf

from empower_rl.build import build_pieces
from empower_rl.config import ConfigError, validate
from empower_rl.envs import make_collector, make_env, probe_specs

from .conftest import TINY

COPY = ("env.transforms=[{_target_:torchrl.envs.transforms.RenameTransform,in_keys:[object_state],"
        "out_keys:[object_copy],create_copy:true}]")


def test_env_transforms_reach_the_probe_and_every_worker(make_cfg):
    cfg = make_cfg(*TINY, COPY)
    validate(cfg)
    env_cfg = OmegaConf.to_container(cfg.env, resolve=True)
    probe = probe_specs(env_cfg)
    try:
        assert "object_copy" in probe.observation_spec.keys()
    finally:
        probe.close(raise_if_closed=False)
    _, _, algorithm = build_pieces(cfg)
    collector = make_collector(env_cfg, algorithm.policy, num_envs=2, num_workers=2, frames_per_batch=20,
                               total_frames=20, seed=0)
    try:
        batch = next(iter(collector))  # [2 envs, 10 steps], one env per worker process
    finally:
        collector.shutdown()
    torch.testing.assert_close(batch["object_copy"], batch["object_state"])
    assert batch["object_copy"].shape[0] == 2
    plain = make_env(OmegaConf.to_container(make_cfg(*TINY).env, resolve=True), num_envs=1)
    try:
        assert "object_copy" not in plain.observation_spec.keys()  # the default list is empty
    finally:
        plain.close(raise_if_closed=False)


@pytest.mark.parametrize("override,message", [
    ("env.transforms=[{_target_:torchrl.envs.transforms.NoSuchTransform}]",
     r"env.transforms\[0\]._target_=torchrl.envs.transforms.NoSuchTransform: no such transform"),
    ("env.transforms=[{_target_:torch.nn.Identity}]", r"env.transforms\[0\]._target_=torch.nn.Identity: not a TorchRL Transform"),
    ("env.transforms=[3]", r"env.transforms\[0\]: not a transform; give a _target_ node"),
    ("env.transforms=[{_target_:torchrl.envs.transforms.RenameTransform,in_keys:[a],out_keys:[b],creat_copy:true}]",
     r"env.transforms.0.creat_copy: not a setting of RenameTransform"),
])
def test_a_bad_env_transform_gets_one_line(make_cfg, override, message):
    with pytest.raises(ConfigError, match=message) as err:
        validate(make_cfg(*TINY, override))
    assert "\n" not in str(err.value)


def test_a_transform_factory_is_accepted_and_its_settings_checked(make_cfg):
    """The fix that DIAYN's missing-key error names (``env.transforms=[{_target_:
    ...skill_primer,skills:5}]``) passes the preflight; its own rule still refuses skills=1."""
    primer = "env.transforms=[{_target_:empower_rl.rewards.diayn.skill_primer,skills:%d}]"
    validate(make_cfg(*TINY, primer % 5))
    with pytest.raises(ConfigError, match=r"env.transforms.0.skills=1: must be a number of skills >= 2") as err:
        validate(make_cfg(*TINY, primer % 1))
    assert "\n" not in str(err.value)
