"""Shared fixtures: configs composed the way ``train.py`` composes them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("WANDB_SILENT", "true")
# one intra-op thread: on 2 shared cores, two spinning threads slowed small nets tenfold
torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"


@pytest.fixture
def make_cfg():
    """``make_cfg(*overrides)`` -> the composed config, as ``python train.py`` would see it."""

    def _make(*overrides: str):
        with initialize_config_dir(str(CONF), version_base="1.3"):
            return compose("config", overrides=list(overrides))

    return _make


# every pipeline piece once, in a few seconds: 2 workers x 1 env, 2 batches of 50 frames
TINY = (
    "logger=csv",
    "progress=false",
    "collector.num_envs=2",
    "collector.num_workers=2",
    "collector.frames_per_batch=100",
    "collector.total_frames=200",
    "algorithm.epochs=1",
    "algorithm.minibatch_size=50",
    "checkpoint_every_frames=100",
    "evaluation.every_frames=200",
    "evaluation.episodes=2",
)
