"""Shared fixtures: configs composed the way ``train.py`` composes them."""

from __future__ import annotations

import os
import random
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("WANDB_SILENT", "true")
# one intra-op thread: on 2 shared cores, two spinning threads slowed small nets tenfold
THREADS = 1
torch.set_num_threads(THREADS)

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"


@pytest.fixture(autouse=True)
def isolated_rng():
    """Every test starts from the same global state, whatever ran before it: ``random``,
    ``numpy`` and ``torch`` seeded with 0 and one torch thread. A test's outcome then
    depends on its own code only, in any order (``--reverse``, ``-p randomly``), alone
    or in the full suite (issue 10: a learning test scored differently in the suite)."""
    random.seed(0)
    np.random.seed(0)
    torch.manual_seed(0)
    torch.set_num_threads(THREADS)
    yield


def pytest_addoption(parser):
    parser.addoption("--reverse", action="store_true",
                     help="run the collected tests in reverse order (an isolation check)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--reverse"):
        items.reverse()


@pytest.fixture
def make_cfg():
    """``make_cfg(*overrides)`` -> the composed config, as ``python train.py`` would see it."""

    def _make(*overrides: str):
        with initialize_config_dir(str(CONF), version_base="1.3"):
            return compose("config", overrides=list(overrides))

    return _make


# every pipeline piece once, in a few seconds, with any algorithm and experiment: debug=tiny
# (conf/debug/tiny.yaml: 2 workers x 1 env, 2 batches of 50 frames, checkpoints at 100 and 200,
# an evaluation at 200), logged to CSV only
TINY = ("debug=tiny", "logger=csv", "progress=false")
