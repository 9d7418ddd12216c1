"""The algorithm contract: what ``empower_rl.train`` calls, and nothing else.

An algorithm is an ``nn.Module`` (its ``state_dict`` is the checkpoint's ``"algorithm"``
entry: networks, optimizers through ``get_extra_state``, counters) built from keywords::

    Algorithm(observation_spec=..., action_spec=..., policy_keys=[...], reward=<RewardModule
              or None>, env=<the resolved env config>, device="cpu", **its own settings)

and offering

- ``policy``: the ``TensorDictModule`` that collector workers run (sampling) and that
  evaluation runs deterministically;
- ``update(batch, *, frames) -> metrics``: one call per collected batch ``[num_envs, T]``,
  which already carries the trainer's rewards (``reward.apply``: the DESIGN.md keys); its
  ``perf/<phase>_s`` metrics say where its time went (empower_rl/timing.py);
- ``buffer``: the replay buffer that checkpoints keep beside the weights, or None.

Who trains the intrinsic-reward networks, and on what, is the algorithm's one declared
answer, :attr:`Algorithm.reward_data`:

- ``"batch"`` (on-policy, PPO): on each collected batch, once: after the policy update, beside
  the next batch's collection (``algorithm.overlap_reward_train``, train.py's default: the
  algorithm hands the trainer that training as :meth:`Algorithm.take_deferred`), or before
  the policy update (``overlap_reward_train=false``, and the class's default for a direct
  ``update`` call);
- ``"replay"`` (:class:`empower_rl.algorithms.replay.ReplayLearner`: SAC, DDPG+HER): every
  replay sample's rewards are recomputed by the current networks; the networks train on the
  samples (``reward_train="sample"``) or once on each collected batch (``"batch"``).

The trainer never trains the reward itself. An algorithm that does not meet the contract
fails at construction, naming what is missing.

Every optimizer loop (PPO's epochs, a replay learner's steps, a reward's ``update``) reports
its metrics as means over its steps through :class:`StepMeans` and :func:`loss_metrics`.
"""

from __future__ import annotations

import abc
import functools
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Literal

from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn

REWARD_DATA = ("batch", "replay")


class StepMeans:
    """Running means of named float metrics over the optimizer steps of one update: ``add``
    each step's metrics; ``means()`` gives each name's mean over the steps that reported it."""

    def __init__(self) -> None:
        self.sums: dict[str, float] = {}
        self.counts: dict[str, int] = {}

    def add(self, metrics: Mapping[str, float]) -> None:
        for key, value in metrics.items():
            self.sums[key] = self.sums.get(key, 0.0) + value
            self.counts[key] = self.counts.get(key, 0) + 1

    def means(self) -> dict[str, float]:
        return {key: value / self.counts[key] for key, value in self.sums.items()}


def loss_metrics(losses: TensorDictBase, names: Mapping[str, str]) -> dict[str, float]:
    """One step's metrics from a TorchRL loss's output: ``names`` maps a metric name to an
    output key (``{"loss/actor": "loss_actor"}``); each present entry as a float (its mean)."""
    return {name: float(losses[key].detach().mean()) for name, key in names.items() if key in losses.keys()}


def _check(algorithm: "Algorithm") -> None:
    """The members an algorithm's ``__init__`` must set, checked once it has run."""
    problems = []
    if not isinstance(getattr(algorithm, "policy", None), TensorDictModuleBase):
        problems.append("policy (a TensorDictModule the collector runs)")
    if getattr(algorithm, "reward_data", None) not in REWARD_DATA:
        problems.append(f"reward_data (one of {', '.join(REWARD_DATA)})")
    if problems:
        raise TypeError(f"{type(algorithm).__name__} does not meet the algorithm contract "
                        f"(empower_rl.algorithms.base): it sets no {'; no '.join(problems)}")


class Algorithm(nn.Module, abc.ABC):
    """Base class of every algorithm (module docstring: the contract).

    Args:
        reward: the trainer's reward pipeline (``empower_rl.rewards.RewardModule``), or None
            (the batch's ``("next", "reward")`` as it is). Held as a plain reference, not a
            submodule: its weights are the checkpoint's ``"reward"`` entry, not the algorithm's.
        env: the resolved env config (task, kwargs, name, ...), for algorithms that need the
            task itself (HER relabels with the task's ``compute_reward``).
    """

    #: who trains the reward networks, on what data (module docstring)
    reward_data: ClassVar[Literal["batch", "replay"]]
    #: the replay buffer checkpoints keep (``checkpoint.save_replay``); None: no buffer
    buffer = None
    policy: TensorDictModuleBase

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Each subclass's ``__init__`` checks the contract when it is the outermost one
        (``functools.wraps`` keeps its signature, which config validation reads)."""
        super().__init_subclass__(**kwargs)
        if "__init__" not in cls.__dict__:
            return
        init = cls.__init__

        @functools.wraps(init)
        def checked(self, *args: Any, **kw: Any) -> None:
            init(self, *args, **kw)
            if type(self).__init__ is checked:  # not a base class's __init__ run by super()
                _check(self)

        cls.__init__ = checked

    def __init__(self, *, reward=None, env: Mapping[str, Any] | None = None) -> None:
        super().__init__()
        self.__dict__["reward"] = reward  # bypasses nn.Module.__setattr__: no submodule
        self.env = dict(env or {})

    @abc.abstractmethod
    def update(self, batch: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        """Learn from one collected batch ``[num_envs, T]``; return named float metrics."""

    def take_deferred(self) -> Callable[[], dict[str, float]] | None:
        """The part of the last :meth:`update` that it left for later (PPO's reward training
        with ``overlap_reward_train``), once: a call that does it and returns its metrics.
        The trainer runs it beside the next batch's collection, and before any checkpoint,
        so the networks a checkpoint holds have trained on every batch it counts."""
        job, self.__dict__["_deferred"] = self.__dict__.get("_deferred"), None
        return job

    def has_deferred(self) -> bool:
        """Whether the last :meth:`update` left work for :meth:`take_deferred`."""
        return self.__dict__.get("_deferred") is not None

    def defer(self, job: Callable[[], dict[str, float]]) -> None:
        """Leave ``job`` for :meth:`take_deferred` (one at a time: an untaken one is an error)."""
        if self.__dict__.get("_deferred") is not None:
            raise RuntimeError(f"{type(self).__name__}: update called again before its deferred work "
                               "was taken (Algorithm.take_deferred)")
        self.__dict__["_deferred"] = job

    def update_reward(self, data: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        """Train the reward networks on ``data`` (a batch or a replay sample); ``loss/*``
        metrics. Nothing to train (no reward, or ``reward=none``): no metrics."""
        if self.reward is None or not self.reward.components:
            return {}
        return self.reward.update(data, frames=frames)
