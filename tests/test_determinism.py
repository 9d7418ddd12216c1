"""A seed fixes a run: the first batch (observations, actions, rewards) and the weights after
a few updates are identical for the same seed, with the envs in this process or in worker
processes, and another seed gives another run."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch

import empower_rl.train as train_module
from empower_rl import checkpoint

from .conftest import ROOT, TINY

# 2 batches of 100 frames, 2 PPO minibatch steps each, ICM and empowerment trained on each
RUN = (*TINY, "evaluation.every_frames=null")
KEYS = ("observation", "object_state", "action", "action_log_prob", ("next", "observation"),
        ("next", "reward"), ("next", "extrinsic_reward"), ("next", "intrinsic_reward"))


def same(a, b) -> bool:
    """``a`` and ``b`` hold the same values: tensors bit for bit, containers recursively."""
    if isinstance(a, torch.Tensor):
        return isinstance(b, torch.Tensor) and a.dtype == b.dtype and torch.equal(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(same, a, b))
    return a == b


@pytest.fixture
def first_batch(monkeypatch):
    """Records the first batch each run trains on (rewards added), as ``update`` returns it."""
    seen = []
    update = train_module.update

    def recording(batch, reward, algorithm, *, frames, **kwargs):
        batch, metrics = update(batch, reward, algorithm, frames=frames, **kwargs)
        if frames == 0:
            seen.append(batch.clone())
        return batch, metrics

    monkeypatch.setattr(train_module, "update", recording)
    return seen


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_same_seed_same_batches_and_weights_another_seed_another_run(make_cfg, tmp_path, first_batch, workers):
    states = []
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        train_module.run(make_cfg(*RUN, f"collector.num_workers={workers}", f"seed={seed}"), run_dir=tmp_path / name)
        state = checkpoint.load(tmp_path / name)
        states.append({"algorithm": state["algorithm"], "reward": state["reward"]})
    a, b, c = first_batch
    for key in KEYS:
        assert torch.equal(a[key], b[key]), f"seed 3 twice: {key} differs in the first batch"
    assert same(states[0], states[1]), "seed 3 twice: the weights after 4 updates differ"
    for key in ("observation", "action", ("next", "observation")):
        assert not torch.equal(a[key], c[key]), f"seeds 3 and 4: the same {key}"
    assert not same(states[0]["algorithm"], states[2]["algorithm"])
    assert not same(states[0]["reward"], states[2]["reward"])


@pytest.mark.slow
@pytest.mark.cli
def test_same_seed_same_weights_across_processes_and_hash_seeds(tmp_path):
    """Two ``python train.py`` processes with different ``PYTHONHASHSEED``: nothing (set
    order, dict of str hashes, import order) leaks into the run."""
    states = []
    for hash_seed in ("1", "2"):
        run_dir = tmp_path / hash_seed
        result = subprocess.run([sys.executable, str(ROOT / "train.py"), *RUN, "seed=3", f"hydra.run.dir={run_dir}"],
                                cwd=ROOT, capture_output=True, text=True, timeout=300,
                                env={**os.environ, "PYTHONHASHSEED": hash_seed})
        assert result.returncode == 0, result.stderr[-2000:]
        state = checkpoint.load(run_dir)
        states.append({"algorithm": state["algorithm"], "reward": state["reward"], "rng": state["rng"]["torch"]})
    assert same(*states)
