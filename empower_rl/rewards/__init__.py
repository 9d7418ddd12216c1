"""Intrinsic rewards as TorchRL transforms, and the pipeline that mixes them.

``make_reward`` is what ``conf/reward/*.yaml`` instantiates: it builds each component from a
partial (shapes come from the specs passed at the call site, never from YAML) and returns a
:class:`RewardModule`, i.e. ``Compose(<intrinsic rewards>, RewardMix)`` with ``update``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import Compose

from empower_rl.rewards.base import IntrinsicReward, RewardError
from empower_rl.rewards.mix import RewardMix

__all__ = ["IntrinsicReward", "RewardError", "RewardMix", "RewardModule", "make_reward"]


class RewardModule(Compose):
    """The intrinsic rewards followed by their :class:`RewardMix`; one object to apply,
    train and checkpoint. ``forward(batch)`` writes the reward keys of DESIGN.md;
    ``update(batch)`` trains every component once and returns ``loss/<name>`` metrics."""

    def __init__(self, components: list[IntrinsicReward], mix: RewardMix) -> None:
        super().__init__(*components, mix)
        self.components = list(components)
        self.mix = mix

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        # the trainer-side path: statistics follow every collected batch exactly once
        self.mix.update_stats = True
        try:
            return super().forward(tensordict)
        finally:
            self.mix.update_stats = False

    def update(self, batch: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        metrics: dict[str, float] = {}
        for component in self.components:
            for key, value in component.update(batch, frames=frames).items():
                metrics[f"loss/{key.removeprefix('loss_')}"] = value
        return metrics


def make_reward(
    *,
    observation_spec: Composite,
    action_spec,
    components: Mapping[str, Callable[..., IntrinsicReward]] | None = None,
    beta: float = 0.01,
    weights: Mapping[str, float] | None = None,
    normalize: bool = True,
) -> RewardModule:
    """Build the reward pipeline; ``components`` maps a name to a partial of its class."""
    built = [
        factory(name=name, observation_spec=observation_spec, action_spec=action_spec)
        for name, factory in (components or {}).items()
    ]
    mix = RewardMix(tuple(c.name for c in built), beta=beta, weights=weights, normalize=normalize)
    return RewardModule(built, mix)
