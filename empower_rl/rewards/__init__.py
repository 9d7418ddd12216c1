"""Intrinsic rewards as TorchRL transforms, and the pipeline that mixes them.

``make_reward`` is what ``conf/reward/*.yaml`` instantiates: it builds each component from a
partial (shapes come from the specs passed at the call site, never from YAML) and returns a
:class:`RewardModule`, i.e. ``Compose(<intrinsic rewards>, RewardMix)`` with ``update``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import Compose

from empower_rl.constraints import NonNegative
from empower_rl.rewards.base import IntrinsicReward, MissingKeyError, RewardError
from empower_rl.rewards.mix import Adaptive, NormWindow, RewardMix

__all__ = ["IntrinsicReward", "MissingKeyError", "RewardError", "RewardMix", "RewardModule", "make_reward"]


class RewardModule(Compose):
    """The intrinsic rewards followed by their :class:`RewardMix`; one object to apply,
    train and checkpoint. ``forward(batch)`` writes the reward keys of DESIGN.md;
    ``update(batch)`` trains every component once and returns ``loss/<name>`` metrics."""

    def __init__(self, components: list[IntrinsicReward], mix: RewardMix) -> None:
        super().__init__(*components, mix)
        self.components = list(components)
        self.mix = mix

    def apply(self, batch: TensorDictBase, *, frames: int = 0) -> TensorDictBase:
        """The trainer's path: rewards on a collected batch, statistics updated once per
        batch, and a :class:`RewardError` naming the reward if any value is not finite."""
        self.mix.update_stats = True
        try:
            batch = self(batch)
        finally:
            self.mix.update_stats = False
        for component in self.components:
            value = batch.get(("next", *component.out_key))
            if not torch.isfinite(value).all():
                raise RewardError(
                    f"reward {component.name}: {int((~torch.isfinite(value)).sum())} non-finite "
                    f"values at frame {frames}; stopping before training on them"
                )
        return batch

    def update(self, batch: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        metrics: dict[str, float] = {}
        for component in self.components:
            for key, value in component.update(batch, frames=frames).items():
                metrics[f"loss/{key.removeprefix('loss_')}"] = value
        if self.mix.threshold is not None:  # the adaptive switch's (a calibrated one once it is set)
            metrics["reward/threshold"] = self.mix.threshold
        return metrics


def make_reward(
    *,
    observation_spec: Composite,
    action_spec,
    components: Mapping[str, Callable[..., IntrinsicReward]] | None = None,
    beta: NonNegative = 0.01,
    weights: Mapping[str, NonNegative] | None = None,
    normalize: bool = True,
    norm_center: bool = False,
    norm_window: NormWindow | None = None,
    adaptive: Adaptive | None = None,
) -> RewardModule:
    """Build the reward pipeline; ``components`` maps a name to a partial of its class."""
    built = [
        factory(name=name, observation_spec=observation_spec, action_spec=action_spec)
        for name, factory in (components or {}).items()
    ]
    mix = RewardMix(tuple(c.name for c in built), beta=beta, weights=weights, normalize=normalize,
                    norm_center=norm_center, norm_window=norm_window, adaptive=adaptive)
    return RewardModule(built, mix)
