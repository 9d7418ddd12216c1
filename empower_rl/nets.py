"""Network builders shared by the MI bounds and the intrinsic rewards.

Two shapes from the paper's "Empowerment Implementation" (appendix, Experiment Details):

- :func:`mlp`: fully connected layers, e.g. the JSD/KLD ``T`` network with six hidden layers
  (512, 512, 216, 128, 64, 32);
- :class:`GLUStack`: gated linear units (Dauphin et al., 2017), e.g. the VLB network on PR2 with
  four GLU layers of 256 gates followed by fully connected (128, 64).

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

from collections.abc import Sequence
from typing import Literal

import torch
from torch import nn

Activation = Literal["relu", "elu", "tanh", "silu"]

_ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "tanh": nn.Tanh,
    "silu": nn.SiLU,
}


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
) -> nn.Sequential:
    """A fully connected network ``[B, in_dim] -> [B, out_dim]``, linear output.

    Args:
        in_dim: input width.
        out_dim: output width.
        hidden: widths of the hidden layers, in order; ``()`` gives one linear layer.
        activation: nonlinearity after each hidden layer.
    """
    act = activation_class(activation)
    layers: list[nn.Module] = []
    width = in_dim
    for h in hidden:
        layers += [nn.Linear(width, h), act()]
        width = h
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers)


def output_layer(net: nn.Module) -> nn.Linear:
    """The last ``nn.Linear`` of ``net``: the layer that output-init schemes set."""
    return [m for m in net.modules() if isinstance(m, nn.Linear)][-1]


def zero_output_layer(net: nn.Module, *, bias: float = 0.0) -> None:
    """Zero the weights of the last ``nn.Linear`` in ``net`` and set its bias to ``bias``: its
    output starts at that constant (an untrained intrinsic reward network then says nothing,
    instead of a random function of its inputs)."""
    last = output_layer(net)
    nn.init.zeros_(last.weight)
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


class RunningNorm(nn.Module):
    """Standardizes inputs ``[..., dim]`` with running moments; identity until first updated.

    The bounds' inputs (actions, states, object states; or the benchmark's Y, whose scale grows
    as Z^2) differ in scale by orders of magnitude, and an unnormalized MLP spends most of its
    training fitting those scales. Moments are accumulated in float64 over every ``update``
    (exact pooled mean and variance, so one update on the whole data set equals many on its
    parts), and saved in ``state_dict``.

    Example:
        >>> import torch
        >>> norm = RunningNorm(2)
        >>> norm.update(torch.tensor([[0.0, 10.0], [2.0, 30.0]]))
        >>> norm(torch.tensor([[1.0, 20.0]]))
        tensor([[0., 0.]])
    """

    def __init__(self, dim: int, *, eps: float = 1e-6) -> None:
        super().__init__()
        self.eps = eps
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("m2", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("loc", torch.zeros(dim))
        self.register_buffer("scale", torch.ones(dim))

    @torch.no_grad()
    def update(self, h: torch.Tensor) -> None:
        """Pool the moments of ``h`` ``[..., dim]`` into the running ones (Chan et al.)."""
        h = h.reshape(-1, h.shape[-1]).to(torch.float64)
        n = h.shape[0]
        if n == 0:
            return
        mean = h.mean(0)
        m2 = (h - mean).pow(2).sum(0)
        tot = self.count + n
        delta = mean - self.mean
        self.mean += delta * (n / tot)
        self.m2 += m2 + delta.pow(2) * (self.count * n / tot)
        self.count.fill_(tot)
        self.loc.copy_(self.mean.to(self.loc.dtype))
        var = self.m2 / self.count.clamp(min=1.0)
        self.scale.copy_(var.sqrt().clamp(min=self.eps).to(self.scale.dtype))

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        """``(h - mean) / std``, elementwise over the last dim."""
        return (h - self.loc) / self.scale
