"""Pieces the replay algorithms (SAC, DDPG+HER) share: input normalization and batch checks.

The collector hands over batches ``[num_envs, T]`` (envs first, then time); a replay buffer
wants a 1-D storage of transitions ``[num_envs * T]`` in which each env's steps stay
contiguous (``batch.reshape(-1)``), so episodes stay whole for HER.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.data import Composite

from empower_rl.config import ConfigError


def in_features(observation_spec: Composite, keys: Sequence[str]) -> dict[str, int]:
    """Feature size of each of ``keys`` (the env's ``policy_keys``), or a one-line error."""
    missing = [k for k in keys if k not in observation_spec.keys(True)]
    if missing:
        raise ConfigError(
            f"env.policy_keys: {missing} not in the env's observation; it has "
            f"{sorted(str(k) for k in observation_spec.keys())}"
        )
    return {k: observation_spec[k].shape[-1] for k in keys}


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


class RunningNorm(nn.Module):
    """Per-feature running mean and std of one input, applied as ``clip((x - μ) / σ, ±clip)``.

    The statistics are buffers updated in place (so the collector's shared-memory weight
    sync carries them to the workers) and only when :meth:`update` is called: the trainer
    folds in each collected batch, never the networks' forward passes. σ is floored at
    ``eps`` as in OpenAI baselines' HER normalizer (Andrychowicz et al. 2017).

    Shapes: ``update(x)`` with ``x`` ``[*B, D]``; ``forward(x)`` ``[*B, D] -> [*B, D]``.
    """

    def __init__(self, dim: int, *, clip: float = 5.0, eps: float = 1e-2) -> None:
        super().__init__()
        self.clip, self.eps = clip, eps
        self.register_buffer("count", torch.zeros(()))
        self.register_buffer("total", torch.zeros(dim))
        self.register_buffer("total_sq", torch.zeros(dim))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, x.shape[-1]).float()
        self.count.add_(x.shape[0])
        self.total.add_(x.sum(0))
        self.total_sq.add_(x.pow(2).sum(0))

    def stats(self) -> tuple[torch.Tensor, torch.Tensor]:
        n = self.count.clamp(min=1.0)
        mean = self.total / n
        var = (self.total_sq / n - mean.pow(2)).clamp(min=0.0)
        return mean, var.sqrt().clamp(min=self.eps)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mean, std = self.stats()
        return ((x - mean) / std).clamp(-self.clip, self.clip)


class InputNorm(TensorDictModuleBase):
    """Normalizes each of ``keys`` into ``<key>_norm`` with its own :class:`RunningNorm`.

    Sits first in the actor and the critics, so a relabelled HER goal is normalized after
    relabelling (a replay-buffer transform would normalize the stale goal, TORCHRL_NOTES).
    """

    def __init__(self, dims: dict[str, int], *, clip: float = 5.0) -> None:
        super().__init__()
        self.in_keys = list(dims)
        self.out_keys = [f"{k}_norm" for k in dims]
        self.norms = nn.ModuleDict({k: RunningNorm(d, clip=clip) for k, d in dims.items()})

    def update(self, batch: TensorDictBase, *, extra: dict[str, Sequence] | None = None) -> None:
        """Fold ``batch[key]`` (and ``batch[k]`` for each ``k`` in ``extra[key]``) into the
        statistics of each input."""
        for key, norm in self.norms.items():
            values = [batch.get(key)] + [batch.get(k) for k in (extra or {}).get(key, ())]
            norm.update(torch.cat([v.reshape(-1, v.shape[-1]) for v in values]))

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        for key, out in zip(self.in_keys, self.out_keys):
            tensordict.set(out, self.norms[key](tensordict.get(key)))
        return tensordict


class Mean:
    """Running means of named metrics over the optimizer steps of one ``update``."""

    def __init__(self) -> None:
        self.sums: dict[str, float] = {}
        self.counts: dict[str, int] = {}

    def add(self, metrics: dict[str, float]) -> None:
        for key, value in metrics.items():
            self.sums[key] = self.sums.get(key, 0.0) + value
            self.counts[key] = self.counts.get(key, 0) + 1

    def means(self) -> dict[str, float]:
        return {key: value / self.counts[key] for key, value in self.sums.items()}
