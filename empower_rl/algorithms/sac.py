"""Soft actor-critic whose intrinsic rewards are recomputed every time the buffer is sampled.

SAC (Haarnoja et al. 2018) from TorchRL's ``SACLoss``: a ``TanhNormal`` actor, two Q networks
with Polyak-averaged targets (``SoftUpdate``) and a learned temperature. Collected batches
``[num_envs, T]`` are flattened into a 1-D ``LazyTensorStorage`` buffer.

Replay-time rewards (the paper's off-policy section, Figure 4): the reward pipeline
(``Compose(<intrinsic rewards>, RewardMix)``, empower_rl.rewards) is attached to the replay
buffer as its transform, so every sample runs the contract's ``forward`` path with the
networks of that moment and carries fresh ``("next", "intrinsic", <name>)`` values and a
re-mixed ``("next", "reward")`` = r^e + β r^i (``RewardMix`` reads the stored
``("next", "extrinsic_reward")``, so re-mixing is idempotent, and leaves its running
statistics alone: they update only on collected batches, in ``RewardModule.apply``). The
reward networks train on the same samples, every ``reward_update_every`` SAC steps.
The pipeline is owned by the trainer, never by an env, so the buffer may hold it
(TORCHRL_NOTES: a transform belongs to one env or buffer).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Composite, LazyTensorStorage, TensorDictReplayBuffer, TensorSpec
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import SACLoss, SoftUpdate

from empower_rl.envs import action_bounds
from empower_rl.algorithms.replay import Mean, in_features, storable

# metric name -> SACLoss output key
_LOGGED = {"loss/actor": "loss_actor", "loss/qvalue": "loss_qvalue", "loss/alpha": "loss_alpha",
           "train/alpha": "alpha", "train/entropy": "entropy"}


class SAC(nn.Module):
    """SAC (Haarnoja et al. 2018) with a replay buffer that recomputes intrinsic rewards.

    Args:
        observation_spec, action_spec: the env's specs (shapes are read from them).
        policy_keys: observation entries the actor and Q networks read.
        hidden: hidden units of the actor and each Q network (ReLU).
        lr: Adam step size of actor, Q networks and temperature.
        gamma, tau: discount and target Polyak rate (target <- (1 - tau) target + tau online).
        alpha_init, target_entropy: temperature start and target ("auto": -dim(A)).
        batch_size, buffer_size: sample size and buffer capacity (transitions).
        utd: optimizer steps per collected frame (update-to-data ratio).
        warmup_frames: frames stored before the first update.
        reward_update_every: train the intrinsic-reward networks on every k-th sample.

    Example:
        >>> sac = SAC(observation_spec=env.observation_spec, action_spec=env.action_spec,
        ...           policy_keys=["observation"])  # doctest: +SKIP
        >>> sac.update(reward.apply(collected), reward=reward)  # doctest: +SKIP
    """

    #: off-policy: stores batches and recomputes intrinsic rewards on every sample
    replay = True

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        policy_keys: Sequence[str] = ("observation",),
        hidden: Sequence[int] = (256, 256),
        lr: float = 3e-4,
        gamma: float = 0.99,
        tau: float = 0.005,
        alpha_init: float = 1.0,
        target_entropy: float | str = "auto",
        batch_size: int = 256,
        buffer_size: int = 1_000_000,
        utd: float = 0.25,
        warmup_frames: int = 10_000,
        reward_update_every: int = 1,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__()
        keys = list(policy_keys)
        n_in = sum(in_features(observation_spec, keys).values())
        n_act = action_spec.shape[-1]
        low, high = action_bounds(action_spec)
        self.batch_size, self.utd, self.warmup_frames = batch_size, utd, warmup_frames
        self.reward_update_every = reward_update_every
        self.device = torch.device(device)

        actor_net = TensorDictSequential(
            TensorDictModule(MLP(in_features=n_in, out_features=2 * n_act, num_cells=list(hidden),
                                 activation_class=nn.ReLU), in_keys=keys, out_keys=["policy_params"]),
            TensorDictModule(NormalParamExtractor(), in_keys=["policy_params"], out_keys=["loc", "scale"]),
        )
        #: what collector workers (sampling) and evaluation (the mode) run; it records
        #: ``action_log_prob``, ``loc`` and ``scale``, which the empowerment bounds read
        self.policy = ProbabilisticActor(
            actor_net, in_keys=["loc", "scale"], spec=action_spec, distribution_class=TanhNormal,
            distribution_kwargs={"low": low.to(device), "high": high.to(device)}, return_log_prob=True,
        ).to(device)
        self.qvalue = ValueOperator(
            MLP(in_features=n_in + n_act, out_features=1, num_cells=list(hidden), activation_class=nn.ReLU),
            in_keys=[*keys, "action"],
        ).to(device)
        self.loss = SACLoss(self.policy, self.qvalue, num_qvalue_nets=2, loss_function="l2",
                            alpha_init=alpha_init, target_entropy=target_entropy, action_spec=action_spec)
        self.loss.make_value_estimator(gamma=gamma)
        # SACLoss registers this buffer lazily, at its first loss: do it now, so a fresh SAC
        # and a trained one have the same state_dict keys (checkpoints load into fresh ones)
        _ = self.loss.target_entropy
        self.target_updater = SoftUpdate(self.loss, tau=tau)
        self.optimizer = torch.optim.Adam(self.loss.parameters(), lr=lr)
        self.buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(buffer_size, device=device),
                                             batch_size=batch_size)
        self._reward = None  # the pipeline attached to the buffer, at the first update
        self.steps = 0
        self._credit = 0.0  # fractional optimizer steps carried to the next batch

    def get_extra_state(self) -> dict:
        # the replay buffer is saved beside the checkpoint (checkpoint.save_replay)
        return {"optimizer": self.optimizer.state_dict(), "steps": self.steps}

    def set_extra_state(self, state: dict) -> None:
        self.optimizer.load_state_dict(state["optimizer"])
        self.steps = int(state["steps"])

    def attach(self, reward) -> None:
        """Make ``reward`` (a ``RewardModule``) the buffer's transform: every sample then
        carries rewards from its current networks. Once per run: one pipeline per buffer."""
        if self._reward is reward:
            return
        if self._reward is not None:
            raise RuntimeError("SAC.update: the replay buffer already holds another reward pipeline")
        self.buffer.append_transform(reward)
        # a plain reference, not a submodule: the pipeline's weights belong to the trainer's
        # checkpoint entry "reward"; as a submodule they would also enter SAC's state_dict,
        # which a fresh (not yet attached) SAC then refuses on resume
        self.__dict__["_reward"] = reward

    def update(self, batch: TensorDictBase, *, reward=None, frames: int = 0) -> dict[str, float]:
        """Store ``batch`` ``[num_envs, T]``; then ``utd * batch.numel()`` SAC steps, each on a
        sample ``[batch_size]`` whose rewards ``reward`` recomputes with its current networks
        and on which ``reward``'s networks train."""
        if reward is not None:
            self.attach(reward)
        self.buffer.extend(storable(batch))
        if len(self.buffer) < max(self.warmup_frames, self.batch_size):
            return {"train/buffer_size": float(len(self.buffer))}
        self._credit += self.utd * batch.numel()
        n_updates, self._credit = int(self._credit), self._credit - int(self._credit)
        algo, rewards = Mean(), Mean()
        trains_rewards = reward is not None and bool(reward.components)
        for i in range(n_updates):
            sample = self.buffer.sample().to(self.device)  # rewards recomputed by the transform
            if trains_rewards and i % self.reward_update_every == 0:
                rewards.add(reward.update(sample, frames=frames))
            algo.add(self.step(sample))
        return {**algo.means(), **rewards.means(),
                "train/buffer_size": float(len(self.buffer)), "train/updates": float(n_updates)}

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
        return {name: float(losses[key].detach().mean()) for name, key in _LOGGED.items() if key in losses.keys()}
