"""zero_init: an untrained ICM reward is the object's own motion, an untrained critic says T = 0."""

from __future__ import annotations

from functools import partial

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded

from empower_rl.bounds import JSDBound, KLDBound
from empower_rl.rewards.icm import ICMReward


def test_untrained_zero_init_icm_rewards_motion_only_and_default_init_rewards_actions_too():
    torch.manual_seed(0)
    spec = Composite(object_state=Unbounded((12,)))
    still = torch.randn(64, 12)
    td = TensorDict({"object_state": still, "action": torch.rand(64, 4) * 2 - 1,
                     "next": {"object_state": still.clone()}}, [64])
    moved = td.clone()
    moved["next", "object_state"][:, 0] += 0.1
    zero = ICMReward(observation_spec=spec, action_spec=Bounded(-1, 1, (4,)), zero_init=True)
    assert torch.all(zero.compute(td) == 0)  # nothing moved: no reward, whatever the action
    assert torch.allclose(zero.compute(moved), torch.full((64,), 0.5 * 0.1**2))
    default = ICMReward(observation_spec=spec, action_spec=Bounded(-1, 1, (4,)), zero_init=False)
    assert default.compute(td).std() > 0  # a random function of (s, a) where nothing moved


def test_untrained_zero_init_critics_output_zero_and_still_train():
    torch.manual_seed(0)
    x, y, z = torch.randn(32, 2), torch.randn(32, 3), torch.randn(32, 4)
    for cls in (JSDBound, KLDBound):
        bound = partial(cls, hidden=(16, 8), zero_init=True)(2, 3, 4)
        assert torch.all(bound.pointwise(x, y, z) == 0)
        opt = torch.optim.Adam(bound.parameters(), lr=1e-2)
        for _ in range(3):
            loss = bound.loss(x, y, z, x_neg=torch.randn(32, 2))
            opt.zero_grad()
            loss.backward()
            opt.step()
        assert bound.pointwise(x, y, z).abs().max() > 0


def test_a_centered_critic_starts_at_no_information_and_learns_from_its_first_step():
    """``centered``: PyTorch's init minus a frozen copy of it. T starts at exactly "no
    information" (as a zeroed output layer), yet every layer gets a gradient at the first step
    (a zeroed output layer passes none below it) and the frozen copy never moves."""
    torch.manual_seed(0)
    x, y, z = torch.randn(32, 2), torch.randn(32, 3), torch.randn(32, 4)
    for cls in (JSDBound, KLDBound):
        centered = cls(2, 3, 4, hidden=(16, 8), zero_init=True, centered=True)
        zeroed = cls(2, 3, 4, hidden=(16, 8), zero_init=True)
        assert torch.all(centered.pointwise(x, y, z) == 0)
        frozen = [p.clone() for p in centered.initial.parameters()]
        first = {}
        for name, bound in (("centered", centered), ("zeroed", zeroed)):
            bound.loss(x, y, z, x_neg=torch.randn(32, 2)).backward()
            first[name] = next(bound.net.parameters()).grad.abs().max()  # the first layer's weights
        assert first["centered"] > 0 and first["zeroed"] == 0
        opt = torch.optim.Adam(centered.parameters(), lr=1e-2)
        opt.step()
        assert centered.pointwise(x, y, z).abs().max() > 0
        assert all(torch.equal(a, b) for a, b in zip(frozen, centered.initial.parameters()))
        assert all(p.grad is None for p in centered.initial.parameters())
        restored = cls(2, 3, 4, hidden=(16, 8), zero_init=True, centered=True)
        restored.load_state_dict(centered.state_dict())  # the frozen copy is part of the state
        torch.testing.assert_close(restored.pointwise(x, y, z), centered.pointwise(x, y, z))
