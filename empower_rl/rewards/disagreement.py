"""Exploration via disagreement (Pathak et al. 2019), as the paper's appendix runs it.

Five forward models of ICM's shape over the extrinsic state, trained on the sum of their
losses; the reward is the variance of their predictions.
"""

from __future__ import annotations

from typing import Annotated

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.data import Composite, TensorSpec

from empower_rl.constraints import AtLeast, Layers, Positive, PositiveInt, check_arguments
from empower_rl.keys import OBJECT_STATE
from empower_rl.rewards.base import IntrinsicReward, require_key
from empower_rl.rewards.icm import ForwardModel, transition


class DisagreementReward(IntrinsicReward):
    """Exploration via disagreement (Pathak et al. 2019) on ``object_state``.

    An ensemble of ``members`` forward models like ICM's, trained on the sum of their
    losses (each on the same batch; they differ by initialization). Writes
    ``("next", "intrinsic", "disagreement")`` [*B] = Σ_d Var_k[ŝ^ex,k_{t+1,d}]: the variance
    of the members' predictions across the ensemble, summed over the state dimensions.
    """

    name = "disagreement"

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        members: Annotated[int, AtLeast(2, "members")] = 5,  # a variance needs two
        hidden: Layers = (256,),
        lr: Positive = 1e-3,
        epochs: PositiveInt = 1,
        minibatch_size: PositiveInt | None = None,
        name: str | None = None,
    ) -> None:
        super().__init__(name=name, lr=lr, epochs=epochs, minibatch_size=minibatch_size)
        check_arguments(DisagreementReward, members=members)
        state_dim = require_key(observation_spec, OBJECT_STATE, self.name).shape[-1]
        self.models = nn.ModuleList(
            ForwardModel(state_dim, action_spec.shape[-1], hidden) for _ in range(members)
        )

    def predictions(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        state, action, next_state = transition(td)
        return torch.stack([m(state, action) for m in self.models]), next_state

    def compute(self, td: TensorDictBase) -> torch.Tensor:
        preds, _ = self.predictions(td)
        return preds.var(dim=0, unbiased=False).sum(-1)

    def loss(self, td: TensorDictBase) -> TensorDict:
        preds, next_state = self.predictions(td)
        errors = 0.5 * (preds - next_state).pow(2).sum(-1)  # [members, *B]
        return TensorDict({f"loss_{self.name}": errors.reshape(len(self.models), -1).mean(1).sum()}, [])
