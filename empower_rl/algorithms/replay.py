"""The replay learner: what SAC and DDPG+HER share, written once.

:class:`ReplayLearner` owns the replay buffer, the warm-up, the update-per-frame credit, the
sampling loop, the replay-time reward recomputation and the reward networks' training on the
samples (``reward_data = "replay"``, algorithms/base.py). Per collected batch::

    store        batch [num_envs, T] -> transitions [num_envs * T] in a 1-D storage, each
                 env's steps contiguous (``batch.reshape(-1)``), so episodes stay whole (HER)
    warm-up      nothing more until the buffer holds max(warmup_frames, batch_size)
    credit       updates_per_frame * frames optimizer steps (fractions carried over)
    each step    sample [batch_size] -> rewards recomputed by the current networks (one
                 path: ``recompute``) -> (``reward_train="sample"``) every
                 reward_update_every-th sample trains the reward networks -> ``step(sample)``,
                 the algorithm's own losses

When the reward networks train (``reward_train``, through the one ``update_reward`` path):

- ``"sample"`` (the default): on every ``reward_update_every``-th replay sample, before the
  algorithm's step on it: 0.25 x 3,000 = 750 critic steps of 256 per SAC batch, about half of
  SAC's time (docs/benchmarks.md, "SAC with intrinsic rewards");
- ``"batch"``: once on each collected batch (warm-up batches included), before it is stored,
  as PPO does: ``epochs`` passes of ``minibatch_size`` (3 critic steps of 1,000 per 3,000
  frames). The samples are then only evaluated; since the networks change between collected
  batches only, each sample's rewards are still those of the current networks.

``draw_ahead`` (with ``"batch"`` only): a collected batch's samples are all drawn before its
first step, the same way one at a time (``buffer.sample()``); each intrinsic reward (pointwise)
then runs once on ``draw_chunk`` samples together, and the mix on each sample alone, since its
switch averages the ICM error over the sample. The rewards are those of one call per sample to
float rounding (bit for bit where written, tests/test_draw_ahead.py); only the order of random draws changes: all of a batch's buffer draws
come before its SAC steps' action draws.

The seconds each phase took per collected batch are logged as ``perf/sample_s``,
``perf/recompute_s``, ``perf/reward_train_s`` and ``perf/policy_update_s`` (the trainer's
:class:`~empower_rl.timing.Timer`, empower_rl/timing.py, which adds the rest of the batch;
``python -m empower_rl.analysis.bench --sections sac`` reads them).

A subclass supplies the buffer (``make_buffer``) and ``step``, and may adjust what is stored
(``store``: HER checks whole episodes and folds the inputs into its normalizer).

Replay-time rewards (the paper's off-policy section, Figure 4): the reward pipeline
(``Compose(<intrinsic rewards>, RewardMix)``) runs the contract's ``forward`` path on every
sample, so it carries fresh ``("next", "intrinsic", <name>)`` values and a re-mixed
``("next", "reward")`` = r^e + β r^i. ``RewardMix`` reads the stored
``("next", "extrinsic_reward")`` (relabelled by HER before this), so re-mixing is idempotent
and an intrinsic bonus is never added before relabelling; the mix's running statistics are
left alone (they update on collected batches only, in ``RewardModule.apply``).
"""

from __future__ import annotations

import abc
import json
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import ReplayBuffer
from torchrl.data.replay_buffers.checkpointers import StorageCheckpointerBase

from empower_rl.algorithms.base import Algorithm, StepMeans
from empower_rl.errors import ConfigError
from empower_rl.keys import EXTRINSIC_REWARD, REWARD
from empower_rl.timing import Timer

#: when the reward networks train (module docstring); "sample" is today's schedule
RewardTrain = Literal["sample", "batch"]
REWARD_TRAIN: tuple[str, ...] = typing.get_args(RewardTrain)


def storable(batch: TensorDictBase) -> TensorDictBase:
    """A collected batch ``[num_envs, T]`` as transitions ``[num_envs * T]`` for a 1-D
    storage, each env's steps contiguous; the collector's bookkeeping is dropped, and any
    autograd history (a policy run outside ``no_grad``) too, or the storage would keep it."""
    return batch.exclude("collector").reshape(-1).detach()


def check_whole_episodes(batch: TensorDictBase) -> None:
    """HER reads episode boundaries from ``("next", "done")`` in a flat storage, so every
    env's row of a batch must end on an episode end; otherwise the flattened rows would glue
    one env's unfinished episode to the next env's (TORCHRL_NOTES, HER)."""
    done = batch.get(("next", "done"))
    if not bool(done[..., -1, :].all()):
        steps = batch.shape[-1]
        raise ConfigError(
            f"collector.frames_per_batch={batch.numel()}: {steps} steps per env does not end on an "
            "episode end; use a multiple of collector.num_envs x env.max_episode_steps"
        )


class FilledRows(StorageCheckpointerBase):
    """The storage checkpointer of our replay buffers (``ReplayBuffer(checkpointer=...)``):
    ``buffer.dumps/loads`` keep their writer (cursor, write count) and sampler state, and the
    storage's filled rows are written as a memory-mapped TensorDict and set back at the same
    indices. TorchRL's ``TensorStorageCheckpointer`` writes the whole capacity instead: 199 MB
    for 3,000 transitions of 50 floats in a 1M-transition buffer (measured here)."""

    def dumps(self, storage, path) -> None:
        path = Path(path)
        path.mkdir(exist_ok=True)
        n = len(storage)
        if n:
            storage.get(torch.arange(n)).memmap(path / "rows")
        (path / "rows.json").write_text(json.dumps({"len": n}))

    def loads(self, storage, path) -> None:
        path = Path(path)
        n = json.loads((path / "rows.json").read_text())["len"]
        if n:
            storage.set(torch.arange(n), TensorDict.load_memmap(path / "rows").clone())


class ReplayLearner(Algorithm):
    """Base of the replay algorithms (module docstring).

    Args:
        reward, env: the contract's (algorithms/base.py).
        batch_size: transitions per sample.
        updates_per_frame: optimizer steps per collected frame (update-to-data ratio).
        warmup_frames: frames stored before the first update (at least ``batch_size``).
        reward_update_every: train the reward networks on every k-th sample (``reward_train="sample"``).
        reward_train: ``"sample"``: on replay samples; ``"batch"``: once on each collected batch
            (module docstring). Rewards are recomputed on every sample either way.
        draw_ahead: draw a batch's samples before its steps and recompute their rewards in
            chunks of ``draw_chunk`` samples (``reward_train="batch"`` only: module docstring).
        device: where samples and networks live.

    A subclass sets ``self.policy`` and ``self.optimizer`` and implements :meth:`make_buffer`
    and :meth:`step`.
    """

    reward_data = "replay"

    def __init__(self, *, reward=None, env: Mapping[str, Any] | None = None, batch_size: int = 256,
                 updates_per_frame: float = 0.25, warmup_frames: int = 0, reward_update_every: int = 1,
                 reward_train: RewardTrain = "sample", draw_ahead: bool = False, draw_chunk: int = 8,
                 device: str | torch.device = "cpu") -> None:
        super().__init__(reward=reward, env=env)
        if reward_train not in REWARD_TRAIN:  # the preflight refuses it earlier (validation.check_settings)
            raise ValueError(f"reward_train={reward_train!r}: choose one of {', '.join(REWARD_TRAIN)}")
        if draw_ahead and reward_train != "batch":
            raise ConfigError(f"algorithm.draw_ahead=true: needs algorithm.reward_train=batch (got {reward_train}): "
                              "with sample the reward networks change between samples")
        self.draw_ahead, self.draw_chunk = bool(draw_ahead), int(draw_chunk)
        self.batch_size, self.updates_per_frame = batch_size, updates_per_frame
        self.warmup_frames, self.reward_update_every = warmup_frames, reward_update_every
        self.reward_train = reward_train
        self.device = torch.device(device)
        self.steps = 0  # optimizer steps taken
        self._timer = Timer()  # the phases of the current update
        self._credit = 0.0  # fractional optimizer steps carried to the next batch

    @abc.abstractmethod
    def make_buffer(self) -> ReplayBuffer:
        """The replay buffer (1-D storage, ``batch_size`` samples); called by the subclass."""

    @abc.abstractmethod
    def step(self, sample: TensorDictBase) -> dict[str, float]:
        """One optimizer step of the algorithm's own losses on ``sample`` ``[batch_size]``."""

    def store(self, batch: TensorDictBase) -> TensorDictBase:
        """What a collected batch ``[num_envs, T]`` puts in the buffer: its transitions."""
        return storable(batch)

    def recompute(self, sample: TensorDictBase) -> TensorDictBase:
        """The one replay-time reward path: ``reward`` re-runs on ``sample`` with the current
        networks; without a pipeline the (relabelled) task reward is the reward."""
        if self.reward is not None:
            return self.reward(sample)
        if ("next", EXTRINSIC_REWARD) in sample.keys(True):
            sample.set(("next", REWARD), sample.get(("next", EXTRINSIC_REWARD)).clone())
        return sample

    def sample(self, *, return_info: bool = False):
        """A sample ``[batch_size]`` with recomputed rewards (and the buffer's info: indices)."""
        with self._timer("sample"):
            sample, info = self.buffer.sample(return_info=True)
            sample = sample.to(self.device)
        with self._timer("recompute"):
            sample = self.recompute(sample)
        return (sample, info) if return_info else sample

    def draw(self, n: int) -> list[TensorDictBase]:
        """``n`` samples drawn now (``buffer.sample()`` each, as :meth:`sample` does) and their
        rewards recomputed by the current networks: the pipeline's intrinsic rewards (each
        pointwise: a transition's value reads that transition only) once per ``draw_chunk``
        samples, its last transform, the mix, on each sample alone (its switch averages over the
        sample). About 90 MiB for a Fetch batch's 750 samples of 256, on ``device``."""
        with self._timer("sample"):
            drawn = [self.buffer.sample().to(self.device) for _ in range(n)]
        with self._timer("recompute"):
            transforms = list(getattr(self.reward, "transforms", ()))
            if not transforms or transforms[-1] is not getattr(self.reward, "mix", None):
                return [self.recompute(sample) for sample in drawn]  # no pipeline, or not one we know
            out = []
            for j in range(0, n, self.draw_chunk):
                part = drawn[j:j + self.draw_chunk]
                group = torch.cat(part)
                for transform in transforms[:-1]:
                    group = transform(group)
                out += [self.reward.mix(sample) for sample in group.split([len(s) for s in part])]
        return out

    def update(self, batch: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        """Store ``batch`` ``[num_envs, T]``; then ``updates_per_frame * batch.numel()`` steps,
        each on a fresh sample whose rewards the current networks recompute. The reward
        networks train on every ``reward_update_every``-th sample (``reward_train="sample"``)
        or once on ``batch`` before it is stored (``"batch"``)."""
        rewards, timer = StepMeans(), Timer()
        self._timer = timer
        if self.reward_train == "batch":
            with timer("reward_train"):
                rewards.add(self.update_reward(batch, frames=frames))
        self.buffer.extend(self.store(batch))
        if len(self.buffer) < max(self.warmup_frames, self.batch_size):
            return {**rewards.means(), **timer.metrics(), "train/buffer_size": float(len(self.buffer))}
        self._credit += self.updates_per_frame * batch.numel()
        n_updates, self._credit = int(self._credit), self._credit - int(self._credit)
        on_samples = self.reward_train == "sample"
        algo = StepMeans()
        drawn = self.draw(n_updates) if self.draw_ahead and n_updates else None
        for i in range(n_updates):
            sample = drawn[i] if drawn is not None else self.sample()
            if on_samples and i % self.reward_update_every == 0:
                with timer("reward_train"):
                    rewards.add(self.update_reward(sample, frames=frames))
            with timer("policy_update"):
                algo.add(self.step(sample))
        return {**algo.means(), **rewards.means(), **timer.metrics(),
                "train/buffer_size": float(len(self.buffer)), "train/updates": float(n_updates)}

    def get_extra_state(self) -> dict:
        # the replay buffer is saved beside the checkpoint (checkpoint.save_replay)
        return {"optimizer": self.optimizer.state_dict(), "steps": self.steps, "credit": self._credit}

    def set_extra_state(self, state: dict) -> None:
        self.optimizer.load_state_dict(state["optimizer"])
        self.steps = int(state["steps"])
        self._credit = float(state.get("credit", 0.0))
