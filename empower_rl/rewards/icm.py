"""ICM curiosity without the inverse model (the paper's appendix, "ICM Implementation").

A forward model f(s^ex_t, a_t) -> s^ex_{t+1} over the extrinsic (object) state only; its
error ½‖f(s^ex_t, a_t) − s^ex_{t+1}‖² is both the training loss and the reward (Pathak et
al. 2017, with pose observations instead of learned features, hence no inverse model).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.data import Composite, TensorSpec
from torchrl.modules import MLP

from empower_rl.constraints import Layers, Positive, PositiveInt
from empower_rl.keys import ACTION, OBJECT_STATE
from empower_rl.nets import zero_output_layer
from empower_rl.rewards.base import IntrinsicReward, require_key


class ForwardModel(nn.Module):
    """f(s^ex, a) -> ŝ^ex', parameterized as s^ex + g(s^ex, a).

    The residual form is the same function class as predicting s^ex' directly, but an
    untrained model already predicts "the object stays put", so the ICM reward starts near
    zero where nothing moves, as the paper's adaptive weight (threshold 0.12) presumes.

    With ``zero_init`` the output layer starts at zero, so the untrained model predicts
    exactly "the object stays put" and the untrained ICM reward is ½‖s^ex' − s^ex‖², the
    object's own motion. With PyTorch's default init the untrained residual g(s^ex, a) is a
    random function of the action, and so is the reward on every step where nothing moves:
    PPO chases it (measured: the policy left the object within five batches).
    """

    def __init__(self, state_dim: int, action_dim: int, hidden: Sequence[int] = (256,), *,
                 zero_init: bool = False) -> None:
        super().__init__()
        self.net = MLP(in_features=state_dim + action_dim, out_features=state_dim,
                       num_cells=list(hidden), activation_class=nn.ReLU)
        if zero_init:
            zero_output_layer(self.net)

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return state + self.net(state, action)


def transition(td: TensorDictBase, key: str = OBJECT_STATE) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(s^ex_t, a_t, s^ex_{t+1}) of a batch of transitions ``[*B]``."""
    return td.get(key), td.get(ACTION), td.get(("next", key))


class ICMReward(IntrinsicReward):
    """ICM forward-model curiosity on ``object_state``.

    Reads ``object_state`` [*B, S], ``action`` [*B, A], ``("next", "object_state")``;
    writes ``("next", "intrinsic", "icm")`` [*B] = ½‖f(s^ex_t, a_t) − s^ex_{t+1}‖².

    Example:
        >>> from torchrl.data import Bounded, Composite, Unbounded
        >>> spec = Composite(object_state=Unbounded((12,)))
        >>> icm = ICMReward(observation_spec=spec, action_spec=Bounded(-1, 1, (4,)))
        >>> td = TensorDict({"object_state": torch.zeros(8, 12), "action": torch.zeros(8, 4),
        ...                  "next": {"object_state": torch.ones(8, 12)}}, [8])
        >>> icm(td)["next", "intrinsic", "icm"].shape
        torch.Size([8])
    """

    name = "icm"

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        hidden: Layers = (256,),
        lr: Positive = 1e-3,
        epochs: PositiveInt = 1,
        minibatch_size: PositiveInt | None = None,
        zero_init: bool = True,
        name: str | None = None,
    ) -> None:
        super().__init__(name=name, lr=lr, epochs=epochs, minibatch_size=minibatch_size)
        state_dim = require_key(observation_spec, OBJECT_STATE, self.name).shape[-1]
        self.model = ForwardModel(state_dim, action_spec.shape[-1], hidden, zero_init=zero_init)

    def errors(self, td: TensorDictBase) -> torch.Tensor:
        state, action, next_state = transition(td)
        return 0.5 * (self.model(state, action) - next_state).pow(2).sum(-1)

    def compute(self, td: TensorDictBase) -> torch.Tensor:
        return self.errors(td)

    def loss(self, td: TensorDictBase) -> TensorDict:
        return TensorDict({f"loss_{self.name}": self.errors(td).mean()}, [])
