"""PPO with the paper's settings, from TorchRL pieces.

Policy and value networks are MLPs with (128, 64, 32) hidden units; gamma 0.99, GAE lambda
0.95, Adam lr 2e-4, clipped objective (appendix "Experiment Details"). The policy is a
``ProbabilisticActor`` over a ``TanhNormal`` bounded by the action spec; it records
``action_log_prob``, ``loc`` and ``scale`` at collection time (the empowerment bounds read them).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.data import Composite, TensorSpec
from torchrl.modules import MLP, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from empower_rl.algorithms.base import Algorithm, StepMeans, loss_metrics
from empower_rl.constraints import Discount, Fraction, Layers, NonNegative, OpenFraction, Positive, PositiveInt
from empower_rl.keys import ACTION, OBSERVATION, SCALE
from empower_rl.nets import InputNorm, Scale, in_features, tanh_normal_actor
from empower_rl.timing import Timer


# metric name -> ClipPPOLoss output key
_LOGGED = {
    "loss/policy": "loss_objective",
    "loss/value": "loss_critic",
    "loss/entropy": "loss_entropy",
    "train/entropy": "entropy",
    "train/kl_approx": "kl_approx",
    "train/clip_fraction": "clip_fraction",
}


class PPO(Algorithm):
    """Clipped PPO (Schulman et al. 2017) over batches ``[num_envs, T]`` from a collector.

    Args:
        observation_spec, action_spec: the env's specs (shapes are read from them).
        policy_keys: observation entries concatenated as the actor's and critic's input.
        reward, env: the algorithm contract's (algorithms/base.py); PPO trains the reward
            networks on each collected batch, before its own epochs (``reward_data="batch"``).
        hidden: hidden units of both MLPs.
        lr, gamma, lmbda, clip_epsilon: the paper's PPO settings.
        epochs, minibatch_size: passes over each batch and SGD minibatch size.
        entropy_coeff, critic_coeff, max_grad_norm: usual PPO knobs.
        scale: how the policy's TanhNormal scale is made (the paper does not say):
            ``"state"``, a second head of the policy network (mapped by a biased softplus),
            or ``"param"``, one learned log-std per action dimension shared by every state,
            as stable-baselines3 and CleanRL do.
        scale_init: the scale of the untrained policy (``"param"``).
        policy_head_gain: orthogonal init gain of the policy's output layer (bias 0), as
            stable-baselines3 (0.01) and CleanRL do: the untrained policy's mean action is then
            ~0 in every state. ``None``: PyTorch's default init, whose mean action is a random
            function of the state of order 0.1-1 (it drives the Fetch gripper away from the
            object before anything is learned: docs/results/diagnosis.md).
        overlap_reward_train: train the reward networks on each batch after PPO's epochs, in a
            thread beside the collection of the next batch (which does not depend on them),
            instead of before the epochs with both cores' workers waiting. The same data and
            steps; only the order of the random draws changes (PPO's minibatches, then the
            reward's), so a run is deterministic but not bitwise today's. The trainer does it
            at once, not in a thread, before a checkpoint and when the collector runs in this
            process (``collector.num_workers=1``, where the policy's sampling would share the
            random generator). Its losses are logged at their batch's step, once done. False
            here, so that a direct ``update`` call trains everything; true in
            conf/algorithm/ppo.yaml, the app's default. A run resumed across the change of
            this setting goes on in the new order (the same data and steps).
        obs_norm: standardize the policy's and critic's inputs with running moments
            (clipped at ±5), folded in from each batch after its update, so the log-probs
            that a batch was collected with stay valid during its epochs.

    Example:
        >>> from empower_rl.envs import make_env  # doctest: +SKIP
        >>> env = make_env(cfg.env, num_envs=2)  # doctest: +SKIP
        >>> ppo = PPO(observation_spec=env.observation_spec, action_spec=env.action_spec,
        ...           policy_keys=["observation"])  # doctest: +SKIP
        >>> ppo.update(env.rollout(50, ppo.policy))  # doctest: +SKIP
    """

    #: on-policy: the reward networks train on each collected batch as the trainer mixed it
    reward_data = "batch"

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        policy_keys: Sequence[str] = (OBSERVATION,),
        reward=None,
        env: Mapping[str, Any] | None = None,
        hidden: Layers = (128, 64, 32),
        lr: Positive = 2e-4,
        gamma: Discount = 0.99,
        lmbda: Fraction = 0.95,
        clip_epsilon: OpenFraction = 0.2,
        epochs: PositiveInt = 10,
        minibatch_size: PositiveInt = 1000,
        entropy_coeff: NonNegative = 1e-3,
        critic_coeff: NonNegative = 0.5,
        max_grad_norm: Positive = 1.0,
        scale: Scale = "state",
        scale_init: Positive = 1.0,
        obs_norm: bool = False,
        overlap_reward_train: bool = False,
        policy_head_gain: NonNegative | None = None,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(reward=reward, env=env)
        keys = list(policy_keys)
        n_in = sum(in_features(observation_spec, keys).values())
        self.epochs, self.minibatch_size, self.max_grad_norm = epochs, minibatch_size, max_grad_norm
        self.overlap_reward_train = overlap_reward_train
        self.input_norm = InputNorm(in_features(observation_spec, keys)) if obs_norm else None
        net_keys = self.input_norm.out_keys if obs_norm else keys
        # torchrl's MLP concatenates its inputs, so several policy keys need no glue
        self.policy = tanh_normal_actor(
            in_keys=net_keys, n_in=n_in, action_spec=action_spec, hidden=hidden, scale=scale,
            scale_init=scale_init, head_gain=policy_head_gain, first=[self.input_norm] if obs_norm else [],
            device=device,
        )
        critic = ValueOperator(MLP(in_features=n_in, out_features=1, num_cells=list(hidden)), in_keys=net_keys)
        # the critic reads the same normalizer (one set of statistics, synced with the policy)
        self.critic = (TensorDictSequential(self.input_norm, critic) if obs_norm else critic).to(device)
        self.advantage = GAE(gamma=gamma, lmbda=lmbda, value_network=self.critic, average_gae=False)
        self.loss = ClipPPOLoss(
            self.policy,
            self.critic,
            clip_epsilon=clip_epsilon,
            entropy_coeff=entropy_coeff,
            critic_coeff=critic_coeff,
            loss_critic_type="l2",
            normalize_advantage=True,
        )
        self.optimizer = torch.optim.Adam(self.loss.parameters(), lr=lr)

    def get_extra_state(self) -> dict:
        return {"optimizer": self.optimizer.state_dict()}

    def set_extra_state(self, state: dict) -> None:
        self.optimizer.load_state_dict(state["optimizer"])

    def update(self, batch: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        """The reward networks' update on ``batch`` ``[num_envs, T]`` (its rewards already
        mixed by the trainer), then PPO epochs over it; returns mean losses. With
        ``overlap_reward_train`` the epochs come first and the reward's update is left to the
        trainer (:meth:`take_deferred`)."""
        timer = Timer()  # perf/reward_train_s, perf/policy_update_s (empower_rl/timing.py)
        out: dict[str, float] = {}
        if not self.overlap_reward_train:
            with timer("reward_train"):
                out.update(self.update_reward(batch, frames=frames))
        with timer("policy_update"):
            out.update(self._epochs(batch).means())
        if self.overlap_reward_train:
            # a shallow copy: the trainer's later reads of the batch's keys never race the job's
            self.defer(functools.partial(self.update_reward, batch.copy(), frames=frames))
        out["train/action_scale"] = float(batch.get(SCALE).mean()) if SCALE in batch.keys() else float("nan")
        # actions pinned at the bounds: a TanhNormal entropy estimate far below zero means this
        out["train/action_saturated"] = float((batch.get(ACTION).abs() > 0.99).float().mean())
        return {**out, **timer.metrics()}

    def _epochs(self, batch: TensorDictBase) -> StepMeans:
        """GAE on ``batch`` ``[num_envs, T]``, then the epochs of clipped-PPO minibatch steps;
        their metrics."""
        with torch.no_grad():
            self.advantage(batch)
        flat = batch.reshape(-1)
        steps = StepMeans()
        for _ in range(self.epochs):
            for idx in torch.randperm(flat.numel()).split(self.minibatch_size):
                losses = self.loss(flat[idx])
                total = losses["loss_objective"] + losses["loss_critic"] + losses["loss_entropy"]
                self.optimizer.zero_grad()
                total.backward()
                grad_norm = nn.utils.clip_grad_norm_(self.loss.parameters(), self.max_grad_norm)
                self.optimizer.step()
                steps.add({**loss_metrics(losses, _LOGGED), "train/grad_norm": float(grad_norm)})
        if self.input_norm is not None:
            self.input_norm.update(flat)  # for the next batch's collection and update
        return steps
