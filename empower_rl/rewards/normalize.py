"""Running statistics for intrinsic rewards (the paper normalizes each "using running average").

What divides what: each intrinsic reward r (raw, per step and env) is divided by the running
standard deviation of r itself, pooled over every step and every parallel env seen so far
(Welford/Chan parallel update of mean and variance, one batch at a time). The mean is not
subtracted, so a reward that is always positive stays positive and its ordering across
states is kept; only its scale is made comparable to the other rewards.
"""

from __future__ import annotations

import torch
from torch import nn


class RunningNorm(nn.Module):
    """Running mean/variance of a scalar stream; ``normalize(x) = x / (std + eps)``.

    Statistics update only when ``update(x)`` is called, never implicitly on ``self.training``
    (TORCHRL_NOTES: transforms are put in eval mode by TransformedEnv and replay buffers).

    Example:
        >>> norm = RunningNorm()
        >>> norm.update(torch.tensor([1.0, 3.0]))
        >>> float(norm.normalize(torch.tensor(2.0))) > 0
        True
    """

    def __init__(self, eps: float = 1e-8) -> None:
        super().__init__()
        self.eps = eps
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros((), dtype=torch.float64))
        self.register_buffer("m2", torch.zeros((), dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold every element of ``x`` (any shape: [B, T], [B], ...) into the statistics."""
        x = x.detach().double().reshape(-1)
        n = x.numel()
        if n == 0:
            return
        batch_mean = x.mean()
        batch_m2 = ((x - batch_mean) ** 2).sum()
        total = self.count + n
        delta = batch_mean - self.mean
        self.mean += delta * n / total
        self.m2 += batch_m2 + delta**2 * self.count * n / total
        self.count.copy_(total)

    @property
    def std(self) -> torch.Tensor:
        if self.count < 2:
            return torch.ones((), dtype=torch.float64)
        return (self.m2 / (self.count - 1)).sqrt()

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return x / (self.std.to(x.dtype) + self.eps)
