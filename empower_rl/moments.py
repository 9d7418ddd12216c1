"""Running moments: the one normalizer of the library.

Three things standardize a stream by its running statistics: the reward mix (each intrinsic
reward divided by its running std, the paper's "normalized using running average"), the MI
bounds (their network inputs, whose scales differ by orders of magnitude) and the policy
inputs of PPO (``obs_norm``) and DDPG+HER (baselines' input normalizer). They differ only in
how they *read* the moments, so they share :class:`RunningMoments`, whose accumulation is
TorchRL's ``RunningMeanStd`` (Welford/Chan parallel update, buffers in ``state_dict``).

The moments change only when :meth:`RunningMoments.update` is called, never as a side effect
of a forward pass or of ``self.training`` (TORCHRL_NOTES: transforms are put in eval mode by
``TransformedEnv`` and replay buffers), and in place (``copy_``), so the collector's
shared-memory weight sync carries a policy's normalizer to its workers.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torchrl.envs.transforms import RunningMeanStd


class RunningMoments(nn.Module):
    """Running mean and variance of values ``[..., *shape]``, and ``forward`` reading them.

    ``forward(x) = clip((x - mean) / max(std, eps), ±clip)``; ``center=False`` divides by the
    std only (a reward keeps its sign and ordering); ``clip=None`` does not clip. Before the
    first update the mean is 0, and until two values are in, the std is 1 (one value has no
    scale): ``forward`` is then the identity, clipped. Moments pool exactly (no prior count),
    so one update on a data set equals many on its parts.

    Args:
        shape: the shape of one value (``()`` for a scalar stream, ``(D,)`` per feature).
        eps: floor of the std (a constant feature does not blow up).
        center: subtract the mean.
        clip: clip the standardized value to ``[-clip, clip]``.
        unbiased: the sample std (n - 1 in the denominator) instead of the population std.
        window: forget: after each update the pooled count is capped at ``window`` values,
            so an update of ``n`` values weighs at least ``n / window`` and old ones decay
            geometrically (an exponential moving average of the moments); ``None`` never
            forgets (the exact pooled moments of everything seen).

    Example:
        >>> norm = RunningMoments((2,))
        >>> norm.update(torch.tensor([[0.0, 10.0], [2.0, 30.0]]))
        >>> norm(torch.tensor([[1.0, 20.0]]))
        tensor([[0., 0.]])
    """

    def __init__(self, shape: Sequence[int] | int = (), *, eps: float = 1e-8, center: bool = True,
                 clip: float | None = None, unbiased: bool = False, window: int | None = None) -> None:
        super().__init__()
        self.shape = (shape,) if isinstance(shape, int) else tuple(shape)
        self.eps, self.center, self.clip, self.unbiased, self.window = eps, center, clip, unbiased, window
        self.rms = RunningMeanStd(shape=self.shape, epsilon=0.0)  # no prior: exact pooled moments

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Fold every value of ``x`` ``[..., *shape]`` into the moments."""
        x = x.detach().reshape(-1, *self.shape)
        if x.shape[0]:
            self.rms.update(x)
            if self.window is not None:
                self.rms.count.clamp_(max=float(self.window))

    @property
    def mean(self) -> torch.Tensor:
        return self.rms.mean

    @property
    def std(self) -> torch.Tensor:
        count = self.rms.count
        var = self.rms.var * (count / (count - 1).clamp(min=1.0)) if self.unbiased else self.rms.var
        std = var.sqrt().clamp(min=self.eps)
        return torch.where(count >= 2, std, torch.ones_like(std))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = (x - self.rms.mean) if self.center else x
        y = y / self.std.to(x.dtype)
        return y if self.clip is None else y.clamp(-self.clip, self.clip)
