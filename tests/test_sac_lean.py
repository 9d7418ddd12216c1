"""SAC's lean losses (``algorithm.loss_impl=lean``) against TorchRL's ``SACLoss`` on the same
parameters and random draws: the same losses, gradients and trained weights to float rounding."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded

from empower_rl.algorithms.sac import SAC

KEYS = ("observation", "achieved_goal")


def make_sac(**kwargs) -> SAC:
    torch.manual_seed(0)
    obs = Composite(observation=Unbounded(shape=(10,)), achieved_goal=Unbounded(shape=(3,)))
    action = Bounded(low=torch.tensor([-1.0, -2.0, -0.5, -1.0]), high=torch.tensor([1.0, 2.0, 0.5, 3.0]),
                     shape=(4,))
    return SAC(observation_spec=obs, action_spec=action, policy_keys=KEYS, warmup_frames=0, **kwargs)


def transitions(n: int, seed: int) -> TensorDict:
    """Random transitions: 20 % terminated, and 20 % more truncated (done, not terminated:
    they still bootstrap)."""
    g = torch.Generator().manual_seed(seed)
    u = torch.rand(n, 1, generator=g)
    terminated, done = u < 0.2, u < 0.4
    return TensorDict({
        "observation": torch.randn(n, 10, generator=g), "achieved_goal": torch.randn(n, 3, generator=g),
        "action": torch.rand(n, 4, generator=g) * 2 - 1,
        "next": {"observation": torch.randn(n, 10, generator=g), "achieved_goal": torch.randn(n, 3, generator=g),
                 "reward": torch.randn(n, 1, generator=g), "terminated": terminated, "done": done},
    }, batch_size=[n])


def losses_and_grads(sac: SAC, sample: TensorDict, seed: int):
    torch.manual_seed(seed)
    out = sac.losses(sample.clone())
    total = out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]
    sac.optimizer.zero_grad()
    total.backward()
    grads = {n: p.grad.clone() for n, p in sac.loss.named_parameters()}
    return {k: v.detach().clone() for k, v in out.items()}, grads


@pytest.mark.parametrize("loc", [None, 8.0], ids=["fresh", "saturated"])
def test_lean_losses_and_gradients_are_sacloss_s(loc):
    """``loc=8``: the actor's mean pushed to where tanh saturates (a policy at its action
    bounds), where scoring the rounded action instead of its pre-tanh sample goes wrong."""
    lean, ref = make_sac(loss_impl="lean"), make_sac(loss_impl="torchrl")  # the same start (seeded)
    # a temperature and targets away from their start, so every term of each loss is exercised
    with torch.no_grad():
        for sac in (lean, ref):
            sac.loss.log_alpha.fill_(-0.7)
            for p in sac.loss.target_qvalue_network_params.values(True, True):
                p.mul_(0.9).add_(0.01)
            if loc is not None:  # the output layer's bias of the mean half: every loc = +-loc
                bias = dict(sac.policy.named_parameters())["module.0.module.0.module.4.bias"]
                bias[:4] = torch.tensor([loc, -loc, loc, -loc])
    sample = transitions(256, seed=1)
    got, got_grads = losses_and_grads(lean, sample, seed=5)
    want, want_grads = losses_and_grads(ref, sample, seed=5)
    assert got.keys() == want.keys()
    for k in want:
        torch.testing.assert_close(got[k], want[k], rtol=1e-5, atol=1e-6, msg=k)
    assert got_grads.keys() == want_grads.keys()
    for name in want_grads:
        assert want_grads[name].abs().sum() > 0, name  # every parameter gets a gradient
        torch.testing.assert_close(got_grads[name], want_grads[name], rtol=1e-4, atol=1e-6, msg=name)
    # another draw of the actions gives other losses: the test compares the same draws
    other, _ = losses_and_grads(lean, sample, seed=6)
    assert not torch.allclose(other["loss_actor"], want["loss_actor"])


def test_a_terminated_transition_has_no_bootstrap_in_both():
    lean, ref = make_sac(loss_impl="lean"), make_sac(loss_impl="torchrl")  # the same start (seeded)
    sample = transitions(64, seed=2)
    ended = sample.clone()
    ended.get(("next", "terminated")).fill_(True)
    for sac in (lean, ref):
        torch.manual_seed(0)
        with torch.no_grad():
            moved = sac.losses(ended.clone())["loss_qvalue"]
            # with every step terminated the target is the reward: the next state is not read
            ended2 = ended.clone()
            ended2.get(("next", "observation")).add_(100.0)
            torch.manual_seed(0)
            assert torch.allclose(sac.losses(ended2)["loss_qvalue"], moved)


def test_lean_training_follows_sacloss_training():
    """Twenty Adam steps and target updates each from the same start on the same samples and
    draws: the weights stay together to float rounding (a wrong sign or a missing detach
    separates them by orders of magnitude more)."""
    lean = make_sac(loss_impl="lean")
    ref = make_sac(loss_impl="torchrl")
    start = {n: p.detach().clone() for n, p in ref.loss.named_parameters()}
    for i in range(20):
        sample = transitions(128, seed=100 + i)
        for sac in (lean, ref):
            torch.manual_seed(i)
            sac.step(sample.clone())
    moved = 0.0
    for (name, p), (_, q) in zip(lean.loss.named_parameters(), ref.loss.named_parameters()):
        torch.testing.assert_close(p, q, rtol=1e-4, atol=1e-5, msg=name)
        moved = max(moved, float((q - start[name]).abs().max()))
    assert moved > 1e-3  # the weights did move
    for p, q in zip(lean.loss.target_qvalue_network_params.values(True, True),
                    ref.loss.target_qvalue_network_params.values(True, True)):
        torch.testing.assert_close(p, q, rtol=1e-4, atol=1e-5)
    assert lean.steps == ref.steps == 20


@pytest.mark.slow  # a tiny SAC run, ~10 s
def test_a_tiny_run_with_lean_losses_trains_on_the_update_threads_and_gives_them_back(make_cfg, tmp_path,
                                                                                       monkeypatch):
    """``algorithm.loss_impl=lean update_threads=2``: the run's SAC steps go through the lean
    losses on two torch threads, and the process has its own count back afterwards."""
    from empower_rl.train import run

    from .conftest import TINY

    seen = []
    lean = SAC.lean_losses

    def recording(self, sample):
        seen.append(torch.get_num_threads())
        return lean(self, sample)

    monkeypatch.setattr(SAC, "lean_losses", recording)
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        cfg = make_cfg(*TINY, "algorithm=sac", "reward=icm", "env=fetch_sphere", "collector.total_frames=300",
                       "algorithm.loss_impl=lean", "update_threads=2")
        metrics = run(cfg, run_dir=tmp_path)
        after = torch.get_num_threads()
    finally:
        torch.set_num_threads(before)
    assert metrics["train/updates"] > 0 and len(seen) > 0 and set(seen) == {2}
    assert after == 1
