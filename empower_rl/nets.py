"""Network builders: the one MLP builder, GLU stacks, the policies' actor and input pieces.

Two shapes from the paper's "Empowerment Implementation" (appendix, Experiment Details):

- :func:`mlp`: fully connected layers (TorchRL's ``MLP``), e.g. the JSD/KLD ``T`` network with
  six hidden layers (512, 512, 216, 128, 64, 32);
- :class:`GLUStack`: gated linear units (Dauphin et al., 2017), e.g. the VLB network on PR2 with
  four GLU layers of 256 gates followed by fully connected (128, 64).

And what the algorithms share: :func:`in_features` (the policy inputs' widths, read from the
env's spec), :func:`tanh_normal_actor` (PPO's and SAC's policy), :class:`InputNorm` (PPO's
``obs_norm`` and DDPG+HER's input normalizer) and :class:`ActionBox` (DDPG+HER's squashing).

Example:
    >>> import torch
    >>> net = mlp(6, 1, hidden=(32, 16))
    >>> net(torch.zeros(5, 6)).shape
    torch.Size([5, 1])
    >>> glu = GLUStack(6, gates=8, layers=2)
    >>> glu(torch.zeros(5, 6)).shape
    torch.Size([5, 8])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import torch
from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictModuleBase, TensorDictSequential
from tensordict.nn.distributions import AddStateIndependentNormalScale
from torch import nn
from torchrl.data import Composite, TensorSpec
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal

from empower_rl.constraints import check_arguments
from empower_rl.errors import ConfigError
from empower_rl.keys import LOC, SCALE
from empower_rl.moments import RunningMoments
from empower_rl.spaces import action_bounds

_ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "tanh": nn.Tanh,
    "silu": nn.SiLU,
}
#: the names ``activation`` accepts: the keys above, read by the preflight as a Literal
Activation = Literal[tuple(_ACTIVATIONS)]  # type: ignore[valid-type]
#: the policy's TanhNormal scale: a second head of the state (state) or one log-std per action dim (param)
Scale = Literal["state", "param"]


def activation_class(name: Activation) -> type[nn.Module]:
    """The ``nn.Module`` class of an activation named in config."""
    try:
        return _ACTIVATIONS[name]
    except KeyError:
        raise ValueError(
            f"activation={name!r}: no such activation; choose one of {', '.join(_ACTIVATIONS)}"
        ) from None


def mlp(
    in_dim: int,
    out_dim: int,
    hidden: Sequence[int] = (256,),
    *,
    activation: Activation = "relu",
) -> MLP:
    """A fully connected network ``[B, in_dim] -> [B, out_dim]``, linear output: TorchRL's
    ``MLP`` (which also concatenates several inputs) with the activation named in config.

    Args:
        in_dim: input width.
        out_dim: output width.
        hidden: widths of the hidden layers, in order; ``()`` gives one linear layer.
        activation: nonlinearity after each hidden layer.
    """
    return MLP(in_features=in_dim, out_features=out_dim, num_cells=list(hidden),
               activation_class=activation_class(activation))


def output_layer(net: nn.Module) -> nn.Linear:
    """The last ``nn.Linear`` of ``net``: the layer that output-init schemes set."""
    return [m for m in net.modules() if isinstance(m, nn.Linear)][-1]


def zero_output_layer(net: nn.Module, *, bias: float = 0.0, gain: float = 0.0) -> None:
    """Zero the weights of the last ``nn.Linear`` in ``net`` and set its bias to ``bias``: its
    output starts at that constant (an untrained intrinsic reward network then says nothing,
    instead of a random function of its inputs). ``gain`` > 0 keeps PyTorch's initial weights
    scaled by ``gain`` instead of zeros: the output starts within ``gain`` x its usual spread of
    the constant, and the layers below get gradients from the first step."""
    last = output_layer(net)
    with torch.no_grad():
        last.weight.mul_(gain)
    nn.init.constant_(last.bias, bias)


class GLUStack(nn.Module):
    """``layers`` gated linear units, ``[B, in_dim] -> [B, gates]``.

    Each layer is ``h -> (W h + b) * sigmoid(V h + c)`` (Dauphin et al., 2017), the block the
    paper stacks four times (256 gates) in its PR2 VLB network.

    Example:
        >>> import torch
        >>> GLUStack(3, gates=4, layers=2)(torch.ones(2, 3)).shape
        torch.Size([2, 4])
    """

    def __init__(self, in_dim: int, *, gates: int = 256, layers: int = 4) -> None:
        super().__init__()
        if layers < 1:
            raise ValueError(f"layers={layers}: a GLU stack needs at least one layer")
        blocks: list[nn.Module] = []
        width = in_dim
        for _ in range(layers):
            # One Linear producing both halves; nn.GLU splits the last dim into value and gate.
            blocks += [nn.Linear(width, 2 * gates), nn.GLU(dim=-1)]
            width = gates
        self.net = nn.Sequential(*blocks)
        self.out_dim = gates

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        """``[B, in_dim] -> [B, gates]``."""
        return self.net(h)


def glu_mlp(
    in_dim: int,
    out_dim: int,
    *,
    glu_layers: int = 4,
    glu_gates: int = 256,
    hidden: Sequence[int] = (128, 64),
    activation: Activation = "relu",
) -> nn.Sequential:
    """A GLU stack then an MLP: the paper's PR2 empowerment network when called with defaults.

    ``glu_layers=0`` drops the GLU stack and leaves a plain :func:`mlp`.
    """
    if glu_layers == 0:
        return mlp(in_dim, out_dim, hidden, activation=activation)
    stack = GLUStack(in_dim, gates=glu_gates, layers=glu_layers)
    return nn.Sequential(stack, mlp(stack.out_dim, out_dim, hidden, activation=activation))


def in_features(observation_spec: Composite, keys: Sequence[str]) -> dict[str, int]:
    """Feature size of each of ``keys`` (the env's ``policy_keys``), or a one-line error."""
    missing = [k for k in keys if k not in observation_spec.keys(True)]
    if missing:
        raise ConfigError(
            f"env.policy_keys: {missing} not in the env's observation; it has "
            f"{sorted(str(k) for k in observation_spec.keys())}"
        )
    return {k: observation_spec[k].shape[-1] for k in keys}


class InputNorm(TensorDictModuleBase):
    """Standardizes each of ``keys`` into ``<key>_norm`` with its own :class:`RunningMoments`
    (``clip((x - μ) / max(σ, eps), ±clip)``), updated only by :meth:`update`.

    It sits first in the networks that read it (PPO's policy and critic, DDPG+HER's actor
    and critic), so a relabelled HER goal is normalized after relabelling (a replay-buffer
    transform would normalize the stale goal, TORCHRL_NOTES). σ is floored at ``eps`` as in
    OpenAI baselines' HER normalizer (Andrychowicz et al. 2017).

    Shapes: ``<key>`` ``[*B, D]`` -> ``<key>_norm`` ``[*B, D]``.
    """

    def __init__(self, dims: dict[str, int], *, clip: float = 5.0, eps: float = 1e-2) -> None:
        super().__init__()
        self.in_keys = list(dims)
        self.out_keys = [f"{k}_norm" for k in dims]
        self.norms = nn.ModuleDict({k: RunningMoments((d,), eps=eps, clip=clip) for k, d in dims.items()})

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


def tanh_normal_actor(
    *,
    in_keys: Sequence[str],
    n_in: int,
    action_spec: TensorSpec,
    hidden: Sequence[int],
    activation: type[nn.Module] = nn.Tanh,
    scale: Scale = "state",
    scale_init: float = 1.0,
    head_gain: float | None = None,
    first: Sequence[TensorDictModuleBase] = (),
    device: str | torch.device = "cpu",
) -> ProbabilisticActor:
    """A ``TanhNormal`` policy over the action box of ``action_spec`` (PPO's and SAC's).

    An MLP on ``in_keys`` (concatenated, ``n_in`` wide) gives the mean and, for
    ``scale="state"``, a second head mapped to the scale by a biased softplus
    (``NormalParamExtractor``); ``scale="param"`` learns one log-std per action dimension
    shared by every state (stable-baselines3, CleanRL), starting at ``scale_init``.
    ``head_gain``: orthogonal init gain of the output layer, bias 0 (SB3: 0.01); None keeps
    PyTorch's default. ``first``: modules run before the MLP (an :class:`InputNorm`).
    The actor records ``action_log_prob``, ``loc`` and ``scale`` (the empowerment bounds read them).
    """
    check_arguments(tanh_normal_actor, scale=scale)
    n_act = action_spec.shape[-1]
    net = MLP(in_features=n_in, out_features=2 * n_act if scale == "state" else n_act,
              num_cells=list(hidden), activation_class=activation)
    if head_gain is not None:
        last = output_layer(net)
        nn.init.orthogonal_(last.weight, gain=head_gain)
        nn.init.zeros_(last.bias)
    head = NormalParamExtractor() if scale == "state" else AddStateIndependentNormalScale(
        n_act, init_value=math.log(scale_init))
    low, high = action_bounds(action_spec)
    return ProbabilisticActor(
        TensorDictSequential(
            *first,
            TensorDictModule(net, in_keys=list(in_keys), out_keys=["policy_params"]),
            TensorDictModule(head, in_keys=["policy_params"], out_keys=[LOC, SCALE]),
        ),
        in_keys=[LOC, SCALE], spec=action_spec, distribution_class=TanhNormal,
        distribution_kwargs={"low": low.to(device), "high": high.to(device)}, return_log_prob=True,
    ).to(device)


class ActionBox(nn.Module):
    """The action box ``[low, high]`` of DDPG+HER's networks, around an MLP ``net``.

    ``squash=True`` (the actor): ``mid + half_range * tanh(net(*inputs))``, an action in the
    box. ``squash=False`` (the critic): ``net(*inputs[:-1], (action - mid) / half_range)``,
    the last input (the action) entering in ``[-1, 1]``.
    """

    def __init__(self, net: nn.Module, low: torch.Tensor, high: torch.Tensor, *, squash: bool) -> None:
        super().__init__()
        self.net, self.squash = net, squash
        self.register_buffer("mid", ((high + low) / 2).float())
        self.register_buffer("half_range", ((high - low) / 2).float())

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        if self.squash:
            return self.mid + self.half_range * torch.tanh(self.net(*inputs))
        *rest, action = inputs
        return self.net(*rest, (action - self.mid) / self.half_range)
