"""Random network distillation (Burda et al. 2018) under the empower-rl reward contract.

The networks, the observation statistics and the loss are TorchRL's (``RNDLoss`` over a
frozen random target and a trained predictor, ``RunningMeanStd`` for the observations); what
this adds is the contract TorchRL's ``RNDTransform`` lacks: the same computation on a batch
(``forward``, so it runs on replay-buffer samples) and in an env (``_step``), statistics that
update only when the trainer says so, and reward normalization left to ``RewardMix``.
"""

from __future__ import annotations


import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.data import Composite, TensorSpec
from torchrl.envs.transforms import RunningMeanStd
from torchrl.modules import MLP
from torchrl.objectives import RNDLoss

from empower_rl.constraints import Layers, Positive, PositiveInt
from empower_rl.keys import OBSERVATION
from empower_rl.rewards.base import IntrinsicReward, require_key


class RNDReward(IntrinsicReward):
    """RND novelty of the next observation.

    Reads ``("next", <key>)`` [*B, D] (default the full ``observation``); writes
    ``("next", "intrinsic", "rnd")`` [*B] = mean_j (predictor(ô)_j − target(ô)_j)², with
    ô the observation standardized by running statistics and clipped to ±``obs_clip``.
    """

    name = "rnd"

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        key: str = OBSERVATION,
        hidden: Layers = (256, 256),
        features: PositiveInt = 64,
        obs_clip: float = 5.0,
        update_fraction: float = 1.0,
        lr: Positive = 1e-4,
        epochs: PositiveInt = 1,
        minibatch_size: PositiveInt | None = None,
        name: str | None = None,
    ) -> None:
        super().__init__(name=name, lr=lr, epochs=epochs, minibatch_size=minibatch_size)
        dim = require_key(observation_spec, key, self.name).shape[-1]
        self.key = key

        def net() -> nn.Module:
            return MLP(in_features=dim, out_features=features, num_cells=list(hidden), activation_class=nn.ReLU)

        self.obs_rms = RunningMeanStd(shape=(dim,))
        self.rnd_loss = RNDLoss(net(), net(), obs_rms=self.obs_rms, obs_clip=obs_clip,
                                update_fraction=update_fraction)
        self.rnd_loss.set_keys(observation=("next", key))

    def compute(self, td: TensorDictBase) -> torch.Tensor:
        obs = self.obs_rms.normalize(td.get(("next", self.key)).float()).clamp(
            -self.rnd_loss.obs_clip, self.rnd_loss.obs_clip
        )
        return (self.rnd_loss.predictor_network(obs) - self.rnd_loss.target_network(obs)).pow(2).mean(-1)

    def loss(self, td: TensorDictBase) -> TensorDict:
        # the observation statistics follow the training data, once per update
        self.obs_rms.update(td.get(("next", self.key)).float().reshape(-1, self.obs_rms.mean.shape[-1]))
        return TensorDict({f"loss_{self.name}": self.rnd_loss(td.reshape(-1))["loss_predictor"]}, [])

    def optimizer(self) -> torch.optim.Optimizer:
        if self._optimizer is None:  # the target network stays at its random init
            self._optimizer = torch.optim.Adam(self.rnd_loss.predictor_network.parameters(), lr=self.lr)
        return self._optimizer
