"""Soft actor-critic whose intrinsic rewards are recomputed every time the buffer is sampled.

SAC (Haarnoja et al. 2018) from TorchRL's ``SACLoss``: a ``TanhNormal`` actor, two Q networks
with Polyak-averaged targets (``SoftUpdate``) and a learned temperature. Collected batches
``[num_envs, T]`` are flattened into a 1-D ``LazyTensorStorage`` buffer. The replay loop, the
replay-time rewards (the paper's off-policy section, Figure 4) and the reward networks'
training on the samples are :class:`empower_rl.algorithms.replay.ReplayLearner`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import Composite, LazyTensorStorage, TensorDictReplayBuffer, TensorSpec
from torchrl.modules import MLP, ValueOperator
from torchrl.objectives import SACLoss, SoftUpdate
from torchrl.objectives.sac import compute_rsample_log_prob

from empower_rl.algorithms.base import loss_metrics
from empower_rl.algorithms.replay import FilledRows, ReplayLearner, RewardTrain
from empower_rl.constraints import NUMBER, Discount, Layers, NonNegativeInt, Positive, PositiveInt, Rule
from empower_rl.keys import ACTION, OBSERVATION, REWARD
from empower_rl.nets import in_features, tanh_normal_actor

#: the entropy the temperature steers towards: a number, or auto (-dim(action))
TargetEntropy = Annotated[float | str, Rule("auto or a finite number", lambda v: v == "auto" or NUMBER.accepts(v))]

# metric name -> SACLoss output key
_LOGGED = {"loss/actor": "loss_actor", "loss/qvalue": "loss_qvalue", "loss/alpha": "loss_alpha",
           "train/alpha": "alpha", "train/entropy": "entropy"}

#: who computes SAC's losses: "torchrl" (``SACLoss`` itself) or "lean" (the same losses on the
#: same parameters, with plain tensors and both Q networks in one batched matmul)
LossImpl = Literal["torchrl", "lean"]


class SAC(ReplayLearner):
    """SAC (Haarnoja et al. 2018) with a replay buffer that recomputes intrinsic rewards.

    Args:
        observation_spec, action_spec: the env's specs (shapes are read from them).
        policy_keys: observation entries the actor and Q networks read.
        reward, env: the algorithm contract's (algorithms/base.py).
        hidden: hidden units of the actor and each Q network (ReLU).
        lr: Adam step size of actor, Q networks and temperature.
        gamma, tau: discount and target Polyak rate (target <- (1 - tau) target + tau online).
        alpha_init, target_entropy: temperature start and target ("auto": -dim(A)).
        batch_size, buffer_size: sample size and buffer capacity (transitions).
        updates_per_frame: optimizer steps per collected frame (update-to-data ratio).
        warmup_frames: frames stored before the first update.
        reward_update_every: train the intrinsic-reward networks on every k-th sample.
        reward_train: when they train: ``"sample"`` (on replay samples) or ``"batch"`` (once
            on each collected batch); rewards are recomputed on every sample either way
            (:class:`~empower_rl.algorithms.replay.ReplayLearner`).
        draw_ahead, draw_chunk: a batch's samples drawn before its steps, their rewards
            recomputed ``draw_chunk`` samples at a time (``reward_train="batch"`` only;
            :class:`~empower_rl.algorithms.replay.ReplayLearner`).
        loss_impl: ``"torchrl"``: ``SACLoss`` computes the losses; ``"lean"``: :meth:`lean_losses`,
            the same losses of the same parameters and random draws without TorchRL's
            bookkeeping (equal to ``SACLoss`` to float rounding, tests/test_sac_lean.py).

    Example:
        >>> sac = SAC(observation_spec=env.observation_spec, action_spec=env.action_spec,
        ...           policy_keys=["observation"], reward=reward)  # doctest: +SKIP
        >>> sac.update(reward.apply(collected))  # doctest: +SKIP
    """

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        policy_keys: Sequence[str] = (OBSERVATION,),
        reward=None,
        env: Mapping[str, Any] | None = None,
        hidden: Layers = (256, 256),
        lr: Positive = 3e-4,
        gamma: Discount = 0.99,
        tau: Discount = 0.005,
        alpha_init: Positive = 1.0,
        target_entropy: TargetEntropy = "auto",
        batch_size: PositiveInt = 256,
        buffer_size: PositiveInt = 1_000_000,
        updates_per_frame: Positive = 0.25,
        warmup_frames: NonNegativeInt = 10_000,
        reward_update_every: PositiveInt = 1,
        reward_train: RewardTrain = "sample",
        draw_ahead: bool = False,
        draw_chunk: PositiveInt = 8,
        loss_impl: LossImpl = "torchrl",
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(reward=reward, env=env, batch_size=batch_size, updates_per_frame=updates_per_frame,
                         warmup_frames=warmup_frames, reward_update_every=reward_update_every,
                         reward_train=reward_train, draw_ahead=draw_ahead, draw_chunk=draw_chunk, device=device)
        keys = list(policy_keys)
        n_in = sum(in_features(observation_spec, keys).values())
        n_act = action_spec.shape[-1]
        self.buffer_size, self.loss_impl, self.policy_keys = buffer_size, loss_impl, keys
        #: what collector workers (sampling) and evaluation (the mode) run; it records
        #: ``action_log_prob``, ``loc`` and ``scale``, which the empowerment bounds read
        self.policy = tanh_normal_actor(in_keys=keys, n_in=n_in, action_spec=action_spec, hidden=hidden,
                                        activation=nn.ReLU, device=device)
        self.qvalue = ValueOperator(
            MLP(in_features=n_in + n_act, out_features=1, num_cells=list(hidden), activation_class=nn.ReLU),
            in_keys=[*keys, ACTION],
        ).to(device)
        self.loss = SACLoss(self.policy, self.qvalue, num_qvalue_nets=2, loss_function="l2",
                            alpha_init=alpha_init, target_entropy=target_entropy, action_spec=action_spec)
        self.loss.make_value_estimator(gamma=gamma)
        # SACLoss registers this buffer lazily, at its first loss: do it now, so a fresh SAC
        # and a trained one have the same state_dict keys (checkpoints load into fresh ones)
        _ = self.loss.target_entropy
        self.target_updater = SoftUpdate(self.loss, tau=tau)
        # foreach: the same arithmetic as the per-tensor loop PyTorch picks on CPU (bitwise equal
        # weights after 200 updates), 0.87 -> 0.66 ms a step (docs/benchmarks.md, "SAC with intrinsic rewards")
        self.optimizer = torch.optim.Adam(self.loss.parameters(), lr=lr, foreach=True)
        self.buffer = self.make_buffer()

    def make_buffer(self) -> TensorDictReplayBuffer:
        return TensorDictReplayBuffer(storage=LazyTensorStorage(self.buffer_size, device=self.device),
                                      batch_size=self.batch_size, checkpointer=FilledRows())

    def losses(self, sample: TensorDictBase) -> Mapping[str, torch.Tensor]:
        """SAC's losses on ``sample`` (``loss_actor``, ``loss_qvalue``, ``loss_alpha``) and
        the ``alpha`` and ``entropy`` it logs, computed as ``loss_impl`` says."""
        return self.loss(sample) if self.loss_impl == "torchrl" else self.lean_losses(sample)

    def lean_losses(self, sample: TensorDictBase) -> dict[str, torch.Tensor]:
        """``SACLoss``'s losses (version 2, ``l2``, TD(0) target, mean reduction) on the same
        parameters, with the same random draws in the same order (the next state's action
        first, then the actor's), written with plain tensors: both Q networks (stacked, as
        SACLoss keeps them) run as one batched matmul per layer, and nothing is copied into
        tensordicts. ``SACLoss`` spends ~11 ms of a step's forward where its network passes
        take ~4 (docs/benchmarks.md, "SAC with intrinsic rewards")."""
        loss = self.loss
        obs = torch.cat([sample.get(k) for k in self.policy_keys], -1)
        next_obs = torch.cat([sample.get(("next", k)) for k in self.policy_keys], -1)
        alpha = loss._alpha  # exp(log_alpha), no gradient (SACLoss's own property)
        q_params, target_params = loss.qvalue_network_params, loss.target_qvalue_network_params
        with torch.no_grad():
            next_action, next_log_prob = self._draw(next_obs)
            next_q = self._q(target_params, torch.cat([next_obs, next_action], -1))  # [2, B, 1]
            next_value = (next_q - alpha * next_log_prob.unsqueeze(-1)).min(0)[0]
            not_terminated = (~sample.get(("next", "terminated"))).int()
            target = (sample.get(("next", REWARD)) + self.loss.value_estimator.gamma * not_terminated
                      * next_value).squeeze(-1)
        pred = self._q(q_params, torch.cat([obs, sample.get(ACTION)], -1)).squeeze(-1)  # [2, B]
        loss_qvalue = (pred - target.expand_as(pred)).pow(2).sum(0).mean()
        action, log_prob = self._draw(obs)
        q_new = self._q(loss._cached_detached_qvalue_params, torch.cat([obs, action], -1))
        loss_actor = (alpha * log_prob - q_new.min(0)[0].squeeze(-1)).mean()
        log_prob = log_prob.detach()
        loss_alpha = (-loss.log_alpha * (log_prob + loss.target_entropy)).mean()
        return {"loss_actor": loss_actor, "loss_qvalue": loss_qvalue, "loss_alpha": loss_alpha,
                "alpha": alpha, "entropy": -log_prob.mean()}

    def _draw(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterized action of the actor at ``obs`` and its log-probability, drawn and
        scored as ``SACLoss`` does (``compute_rsample_log_prob``: the log-probability of the
        pre-tanh sample itself; ``rsample`` then ``log_prob`` would invert the rounded action,
        which goes wrong once tanh saturates)."""
        net, head = (m.module for m in self.policy.module[0])
        prob = self.policy.module[-1]
        loc, scale = head(net(obs))
        return compute_rsample_log_prob(prob.distribution_class(loc, scale, **prob.distribution_kwargs))

    def _q(self, params: TensorDictBase, x: torch.Tensor) -> torch.Tensor:
        """Both Q networks at ``x`` ``[B, in]``: ``[2, B, 1]``, each linear layer of the MLP as
        one batched matmul over the stacked ``params`` (``[2, out, in]``), the activations as
        the MLP applies them."""
        x = x.expand(params.batch_size[0] if params.batch_size else 2, *x.shape)
        for name, layer in self.qvalue.module.named_children():
            if isinstance(layer, nn.Linear):
                w, b = params.get(("module", name, "weight")), params.get(("module", name, "bias"))
                x = torch.baddbmm(b.unsqueeze(-2), x, w.transpose(-1, -2))
            else:
                x = layer(x)
        return x

    def step(self, sample: TensorDictBase) -> dict[str, float]:
        """One SAC step on ``sample`` ``[batch_size]``: Q, actor and temperature losses, one
        Adam step on their sum (each loss detaches what it must not move), then the Polyak
        update of the target Q networks."""
        losses = self.losses(sample)
        total = losses["loss_actor"] + losses["loss_qvalue"] + losses["loss_alpha"]
        self.optimizer.zero_grad()
        total.backward()
        self.optimizer.step()
        self.target_updater.step()
        self.steps += 1
        return loss_metrics(losses, _LOGGED)
