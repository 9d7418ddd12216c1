"""Facts read off TorchRL specs, for every module that builds on them (a leaf: it imports no
other empower_rl module, so nets, rewards and algorithms import it without pulling in envs)."""

from __future__ import annotations

import torch
from torchrl.data import TensorSpec


def action_bounds(action_spec: TensorSpec) -> tuple[torch.Tensor, torch.Tensor]:
    """The action box ``([A], [A])``: a batched env's spec repeats it per env (``[*E, A]``)."""
    n_act = action_spec.shape[-1]
    low = torch.as_tensor(action_spec.space.low).float().expand(action_spec.shape).reshape(-1, n_act)[0]
    high = torch.as_tensor(action_spec.space.high).float().expand(action_spec.shape).reshape(-1, n_act)[0]
    return low, high
