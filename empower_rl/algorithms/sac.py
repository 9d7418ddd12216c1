"""Soft actor-critic whose intrinsic rewards are recomputed every time the buffer is sampled.

SAC (Haarnoja et al. 2018) from TorchRL's ``SACLoss``: a ``TanhNormal`` actor, two Q networks
with Polyak-averaged targets (``SoftUpdate``) and a learned temperature. Collected batches
``[num_envs, T]`` are flattened into a 1-D ``LazyTensorStorage`` buffer. The replay loop, the
replay-time rewards (the paper's off-policy section, Figure 4) and the reward networks'
training on the samples are :class:`empower_rl.algorithms.replay.ReplayLearner`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import Composite, LazyTensorStorage, TensorDictReplayBuffer, TensorSpec
from torchrl.modules import MLP, ValueOperator
from torchrl.objectives import SACLoss, SoftUpdate

from empower_rl.algorithms.base import loss_metrics
from empower_rl.algorithms.replay import FilledRows, ReplayLearner, RewardTrain
from empower_rl.constraints import NUMBER, Discount, Layers, NonNegativeInt, Positive, PositiveInt, Rule
from empower_rl.keys import ACTION, OBSERVATION
from empower_rl.nets import in_features, tanh_normal_actor

#: the entropy the temperature steers towards: a number, or auto (-dim(action))
TargetEntropy = Annotated[float | str, Rule("auto or a finite number", lambda v: v == "auto" or NUMBER.accepts(v))]

# metric name -> SACLoss output key
_LOGGED = {"loss/actor": "loss_actor", "loss/qvalue": "loss_qvalue", "loss/alpha": "loss_alpha",
           "train/alpha": "alpha", "train/entropy": "entropy"}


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
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(reward=reward, env=env, batch_size=batch_size, updates_per_frame=updates_per_frame,
                         warmup_frames=warmup_frames, reward_update_every=reward_update_every,
                         reward_train=reward_train, device=device)
        keys = list(policy_keys)
        n_in = sum(in_features(observation_spec, keys).values())
        n_act = action_spec.shape[-1]
        self.buffer_size = buffer_size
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

    def step(self, sample: TensorDictBase) -> dict[str, float]:
        """One SAC step on ``sample`` ``[batch_size]``: Q, actor and temperature losses, one
        Adam step on their sum (SACLoss detaches what each loss must not move), then the
        Polyak update of the target Q networks."""
        losses = self.loss(sample)
        total = losses["loss_actor"] + losses["loss_qvalue"] + losses["loss_alpha"]
        self.optimizer.zero_grad()
        total.backward()
        self.optimizer.step()
        self.target_updater.step()
        self.steps += 1
        return loss_metrics(losses, _LOGGED)
