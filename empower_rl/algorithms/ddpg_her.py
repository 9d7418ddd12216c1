"""DDPG with hindsight experience replay: the paper's HER baseline on pick-and-place.

DDPG (Lillicrap et al. 2016) trained from TorchRL's ``HERReplayBuffer`` with the "future"
strategy (Andrychowicz et al. 2017): for a fraction ``1 - 1/(1 + replay_k)`` of each sampled
batch the desired goal is replaced by a goal the same episode achieved later, and the reward
is recomputed for it by the task's own ``compute_reward`` (:class:`TaskGoalReward`). The
defaults are OpenAI baselines' HER settings: replay_k 4, actor and critic MLPs 3 x 256 ReLU,
Adam 1e-3, polyak 0.95 once every 40 optimizer steps, batch 256, gamma 0.98, action L2 1.0,
Gaussian noise 0.2 x max_u plus 30 % uniformly random actions while collecting, inputs
normalized by running statistics clipped to ±5.

Rewards: HER relabels ``("next", "extrinsic_reward")`` (the task reward r^e) and the reward
pipeline then re-mixes each sample with the current networks, ``reward = r^e + β r^i``
(``reward=none``: ``reward = r^e``, the paper's HER baseline). The intrinsic bonus is thus
never added before relabelling, and it is recomputed, not stale.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.data import Composite, HERReplayBuffer, LazyTensorStorage, TensorSpec
from torchrl.envs.utils import ExplorationType, exploration_type
from torchrl.modules import MLP
from torchrl.objectives import DDPGLoss, SoftUpdate
from torchrl.objectives.value import TD0Estimator

from empower_rl.algorithms.base import loss_metrics
from empower_rl.algorithms.replay import FilledRows, ReplayLearner, RewardTrain, check_whole_episodes, storable
from empower_rl.constraints import Discount, Fraction, Layers, NonNegative, NonNegativeInt, Positive, PositiveInt
from empower_rl.errors import ConfigError
from empower_rl.keys import ACHIEVED_GOAL, ACTION, DESIRED_GOAL, EXTRINSIC_REWARD, OBSERVATION, REWARD
from empower_rl.nets import ActionBox, InputNorm, in_features
from empower_rl.spaces import action_bounds


class TaskGoalReward:
    """The task's reward for a (possibly substituted) goal: ``compute_reward`` of one
    gymnasium instance of ``task``, on the goal achieved *after* the step (what the env's
    own ``step`` rewards).

    ``__call__(td)`` reads ``("next", "achieved_goal")`` and ``desired_goal`` ``[N, G]`` and
    returns ``[N, 1]`` float32 (the 0/1 reward of the empower-rl Fetch tasks).
    """

    def __init__(self, task: str, kwargs: Mapping[str, Any] | None = None) -> None:
        self.task, self.kwargs = task, dict(kwargs or {})
        self._env = None  # built on first use: building a MuJoCo task costs ~0.1 s

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        if self._env is None:
            import gymnasium as gym

            import envs  # noqa: F401  (registers the task suite)

            self._env = gym.make(self.task, **self.kwargs)
        return np.asarray(self._env.unwrapped.compute_reward(achieved_goal, desired_goal, None))

    def __call__(self, td: TensorDictBase) -> torch.Tensor:
        achieved = td.get(("next", ACHIEVED_GOAL))
        reward = self.compute_reward(achieved.detach().cpu().numpy(), td.get(DESIRED_GOAL).detach().cpu().numpy())
        return torch.as_tensor(reward, dtype=torch.float32, device=achieved.device).reshape(*achieved.shape[:-1], 1)

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_env": None}  # a MuJoCo env does not pickle


class ClippedTD0(TD0Estimator):
    """TD(0) whose target r + γ Q'(s', μ'(s')) is clipped to ``[-clip, clip]``: baselines'
    ``clip_return`` (Andrychowicz et al. 2017's implementation), which keeps the critic from
    running away when most relabelled rewards are 1."""

    def __init__(self, *, clip: float, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.clip = clip

    @classmethod
    def like(cls, estimator: TD0Estimator, *, gamma: float, clip: float) -> "ClippedTD0":
        """A clipped copy of ``estimator`` (same value network and tensordict keys)."""
        clipped = cls(gamma=gamma, value_network=estimator.value_network, clip=clip)
        keys = estimator.tensor_keys
        clipped.set_keys(value=keys.value, reward=keys.reward, done=keys.done, terminated=keys.terminated)
        return clipped

    def value_estimate(self, tensordict, *args: Any, **kwargs: Any) -> torch.Tensor:
        return super().value_estimate(tensordict, *args, **kwargs).clamp(-self.clip, self.clip)


class HERExploration(TensorDictModuleBase):
    """Baselines' HER exploration on a deterministic action: Gaussian noise of std
    ``noise_eps * max_u``, clipped to the action bounds, and with probability ``random_eps``
    a uniformly random action instead. Acts only when exploring (``ExplorationType.RANDOM``
    or unset, as in a collector); the deterministic evaluation gets the actor's action.

    Shapes: ``action`` ``[*B, A]`` in, ``[*B, A]`` out.
    """

    def __init__(self, low: torch.Tensor, high: torch.Tensor, *, noise_eps: float, random_eps: float) -> None:
        super().__init__()
        self.in_keys, self.out_keys = [ACTION], [ACTION]
        self.register_buffer("low", low.clone().float())
        self.register_buffer("high", high.clone().float())
        self.noise_eps, self.random_eps = noise_eps, random_eps

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if exploration_type() not in (ExplorationType.RANDOM, None):
            return tensordict
        action = tensordict.get(ACTION)
        max_u = (self.high - self.low) / 2
        noisy = (action + self.noise_eps * max_u * torch.randn_like(action)).clamp(self.low, self.high)
        uniform = self.low + (self.high - self.low) * torch.rand_like(action)
        pick = torch.rand(action.shape[:-1] + (1,), device=action.device) < self.random_eps
        tensordict.set(ACTION, torch.where(pick, uniform, noisy))
        return tensordict


# metric name -> DDPGLoss output key
_LOGGED = {"loss/actor": "loss_actor", "loss/critic": "loss_value", "train/td_error": "td_error",
           "train/q_target": "target_value", "train/q_pred": "pred_value"}


class DDPGHER(ReplayLearner):
    """DDPG (Lillicrap et al. 2016) + HER (Andrychowicz et al. 2017) with baselines' defaults.

    Args:
        observation_spec, action_spec: the env's specs (shapes are read from them); the env
            must emit ``desired_goal`` and ``achieved_goal``.
        policy_keys: observation entries the actor and critic read (``desired_goal`` is
            added when missing).
        reward, env: the algorithm contract's (algorithms/base.py); ``env["task"]`` and
            ``env["kwargs"]`` name the gymnasium task whose ``compute_reward`` relabels rewards.
        hidden, lr, gamma, polyak, batch_size, buffer_size, replay_k, action_l2, noise_eps,
            random_eps, clip_obs: baselines' HER settings (module docstring).
        clip_return: TD targets clipped to ``[-clip_return, clip_return]`` (baselines:
            1/(1 - gamma), the largest return of a 0/1 reward); None: unclipped.
        updates_per_frame: optimizer steps per collected frame (baselines: 40 per 2
            episodes of 50 steps per worker, 0.4).
        target_update_every: optimizer steps between polyak updates of the targets.
        warmup_frames: frames stored before the first update.
        reward_update_every: with an intrinsic reward, train its networks on every k-th sample.
        reward_train: when they train: ``"sample"`` (on replay samples) or ``"batch"`` (once
            on each collected batch) (:class:`~empower_rl.algorithms.replay.ReplayLearner`).

    Example:
        >>> algo = DDPGHER(observation_spec=env.observation_spec, action_spec=env.action_spec,
        ...                policy_keys=["observation", "desired_goal"], reward=reward,
        ...                env={"task": "EmpowerRL/FetchPickAndPlace-v0"})  # doctest: +SKIP
        >>> algo.update(reward.apply(collected))  # doctest: +SKIP
    """

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        policy_keys: Sequence[str] = (OBSERVATION, DESIRED_GOAL),
        reward=None,
        env: Mapping[str, Any] | None = None,
        hidden: Layers = (256, 256, 256),
        lr: Positive = 1e-3,
        gamma: Discount = 0.98,
        polyak: Fraction = 0.95,
        batch_size: PositiveInt = 256,
        buffer_size: PositiveInt = 1_000_000,
        replay_k: NonNegativeInt = 4,
        action_l2: NonNegative = 1.0,
        noise_eps: NonNegative = 0.2,
        random_eps: Fraction = 0.3,
        clip_obs: Positive = 5.0,
        clip_return: Positive | None = 50.0,
        updates_per_frame: Positive = 0.4,
        target_update_every: PositiveInt = 40,
        warmup_frames: NonNegativeInt = 0,
        reward_update_every: PositiveInt = 1,
        reward_train: RewardTrain = "sample",
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(reward=reward, env=env, batch_size=batch_size, updates_per_frame=updates_per_frame,
                         warmup_frames=warmup_frames, reward_update_every=reward_update_every,
                         reward_train=reward_train, device=device)
        have = set(observation_spec.keys(True))
        if DESIRED_GOAL not in have or ACHIEVED_GOAL not in have:
            raise ConfigError(
                f"algorithm=ddpg_her needs a goal-conditioned env; env={self.env.get('name', '?')} has no "
                f"{DESIRED_GOAL}/{ACHIEVED_GOAL} (choose env=fetch_pick_place)"
            )
        if "task" not in self.env:
            raise ConfigError("algorithm=ddpg_her relabels goals with the task's compute_reward: pass "
                              "env={'task': <gymnasium id>, 'kwargs': {...}} (train.py passes the env config)")
        # goal-conditioned networks: they read the (relabelled) goal whatever policy_keys says
        keys = list(policy_keys) + ([DESIRED_GOAL] if DESIRED_GOAL not in policy_keys else [])
        dims = in_features(observation_spec, keys)
        n_act = action_spec.shape[-1]
        low, high = action_bounds(action_spec)
        self.action_l2, self.target_update_every = action_l2, target_update_every
        self.buffer_size, self.replay_k = buffer_size, replay_k

        # one normalizer serves actor and critic: both read the same (relabelled) inputs
        self.input_norm = InputNorm(dims, clip=clip_obs)
        normed = self.input_norm.out_keys
        self.actor = TensorDictSequential(
            self.input_norm,
            TensorDictModule(
                ActionBox(MLP(in_features=sum(dims.values()), out_features=n_act, num_cells=list(hidden),
                              activation_class=nn.ReLU), low, high, squash=True),
                in_keys=normed, out_keys=[ACTION],
            ),
        ).to(device)
        self.critic = TensorDictSequential(
            self.input_norm,
            TensorDictModule(
                ActionBox(MLP(in_features=sum(dims.values()) + n_act, out_features=1,
                              num_cells=list(hidden), activation_class=nn.ReLU), low, high, squash=False),
                in_keys=[*normed, ACTION], out_keys=["state_action_value"],
            ),
        ).to(device)
        #: what collector workers and evaluation run: the actor, plus noise when exploring
        self.policy = TensorDictSequential(
            self.actor, HERExploration(low, high, noise_eps=noise_eps, random_eps=random_eps)
        ).to(device)
        self.loss = DDPGLoss(self.actor, self.critic, loss_function="l2", delay_actor=True, delay_value=True)
        self.loss.make_value_estimator(gamma=gamma)
        if clip_return is not None:
            # baselines clips the TD target to the range a return can take; without it our
            # 260k-frame run's Q values diverged to ~1e12 (docs/offpolicy.md)
            self.loss._value_estimator = ClippedTD0.like(self.loss.value_estimator, gamma=gamma,
                                                         clip=clip_return)
        self.target_updater = SoftUpdate(self.loss, eps=polyak)
        self.optimizer = torch.optim.Adam(self.loss.parameters(), lr=lr)
        self.task_reward = TaskGoalReward(self.env["task"], self.env.get("kwargs"))
        self.buffer = self.make_buffer()

    def make_buffer(self) -> HERReplayBuffer:
        return HERReplayBuffer(
            self.task_reward,
            her_ratio=1 - 1 / (1 + self.replay_k),
            strategy="future",
            goal_key=DESIRED_GOAL,
            # the goal achieved after acting: baselines' "future" semantics (TORCHRL_NOTES)
            achieved_goal_key=("next", ACHIEVED_GOAL),
            # relabel r^e; the mix re-adds the intrinsic bonus after relabelling
            reward_key=("next", EXTRINSIC_REWARD),
            storage=LazyTensorStorage(self.buffer_size, device=self.device),
            batch_size=self.batch_size,
            checkpointer=FilledRows(),
        )

    @torch.no_grad()
    def sync_target_buffers(self) -> None:
        """Copy the online networks' buffers (the input normalizer's statistics) into the
        target networks. TorchRL's ``SoftUpdate`` moves parameters only, so without this the
        targets kept the normalizer they were built with (never updated: raw inputs clipped
        to ±5) and TD targets ignored the next state, which is why the first
        HER runs did not learn even FetchReach. Baselines' targets share the normalizer."""
        for name in ("actor_network_params", "value_network_params"):
            source, target = getattr(self.loss, name), getattr(self.loss, f"target_{name}")
            for key, value in source.items(True, True):
                if not value.requires_grad:
                    target.get(key).copy_(value)

    def store(self, batch: TensorDictBase) -> TensorDictBase:
        """Whole episodes per env row; the inputs (and the achieved goals HER substitutes for
        the desired ones) folded into the normalizer, which the targets then copy."""
        check_whole_episodes(batch)
        if ("next", EXTRINSIC_REWARD) not in batch.keys(True):  # no reward pipeline ran on it
            batch.set(("next", EXTRINSIC_REWARD), batch.get(("next", REWARD)).clone())
        flat = storable(batch)
        self.input_norm.update(flat, extra={DESIRED_GOAL: [("next", ACHIEVED_GOAL)]})
        self.sync_target_buffers()
        return flat

    def step(self, sample: TensorDictBase) -> dict[str, float]:
        """One DDPG step on ``sample`` ``[batch_size]``: critic TD(0) loss on
        ``("next", "reward")``, actor loss -Q(s, μ(s)) + action_l2 ‖μ(s)/max_u‖²."""
        losses = self.loss(sample)
        max_u = self.policy[-1].high
        action = self.actor(sample.select(*self.actor.in_keys).clone()).get(ACTION)
        l2 = self.action_l2 * (action / max_u).pow(2).mean()
        total = losses["loss_actor"] + l2 + losses["loss_value"]
        self.optimizer.zero_grad()
        total.backward()
        self.optimizer.step()
        self.steps += 1
        if self.steps % self.target_update_every == 0:
            self.target_updater.step()
        out = loss_metrics(losses, _LOGGED)
        out["loss/action_l2"] = float(l2.detach())
        return out

