"""The intrinsic-reward contract (DESIGN.md, "The intrinsic-reward contract").

Every intrinsic reward is an :class:`IntrinsicReward`: a TorchRL ``Transform`` that computes
its per-step value in one method, :meth:`IntrinsicReward.compute`, and serves both data paths
with it:

- ``forward(td)`` on a batch of transitions ``[*B]`` holding ``observation``-level keys and a
  ``"next"`` sub-TensorDict (each collected batch, and each replay-buffer sample, so an
  off-policy learner recomputes stale rewards with the current networks);
- ``_step(td, next_td)`` when attached to an env (put reward transforms last in the chain).

It writes ``("next", "intrinsic", <name>)`` (float32, shape ``[*B]``) and declares it in the
env's observation spec; :meth:`loss` trains its networks and returns named losses;
:meth:`update` trains on a batch (``epochs`` passes of ``minibatch_size`` steps). Optimizer state travels with the module's
``state_dict`` (``get_extra_state``), so a checkpoint of the reward restores training exactly.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

from empower_rl.algorithms.base import StepMeans
from empower_rl.guards import NonFiniteError
from empower_rl.keys import INTRINSIC


class RewardError(NonFiniteError):
    """An intrinsic reward or its loss went non-finite; training must not go on."""


class MissingKeyError(KeyError):
    """The env does not emit a key an intrinsic reward reads."""

    def __str__(self) -> str:
        return str(self.args[0])


def require_key(observation_spec: Composite, key: str, reward: str):
    """The spec of ``key``, or a one-line error naming the reward and the missing key."""
    if observation_spec is None or key not in observation_spec.keys(True):
        have = sorted(str(k) for k in (observation_spec.keys() if observation_spec is not None else []))
        raise MissingKeyError(f"reward {reward} reads {key!r}, which the env does not emit (it has {have})")
    return observation_spec[key]


class IntrinsicReward(Transform, abc.ABC):
    """Base class of every intrinsic reward; subclasses implement ``compute`` and ``loss``."""

    #: the name under ``("next", "intrinsic")`` and in logged metrics
    name: str = "intrinsic"
    #: whether it reads the MI bound chosen with ``bound=`` (its config passes ``bound: ${bound}``):
    #: a run names the bound in its W&B group only when a component reads it
    reads_bound: ClassVar[bool] = False
    #: whether it reads the episode's ``skill`` (DIAYN): the env then carries the skill primer and
    #: the policy reads ``skill`` (``empower_rl.rewards.diayn.with_skills`` adds both)
    reads_skill: ClassVar[bool] = False

    def __init__(
        self, *, name: str | None = None, lr: float = 1e-3, epochs: int = 1, minibatch_size: int | None = None,
        replay_frames: int = 0,
    ) -> None:
        super().__init__(in_keys=[], out_keys=[])
        if name is not None:
            self.name = name
        self.lr, self.epochs, self.minibatch_size = lr, epochs, minibatch_size
        self.replay_frames = int(replay_frames)
        self._optimizer: torch.optim.Optimizer | None = None
        self._replay = None  # the last replay_frames transitions it was updated on (made at the first update)

    @property
    def out_key(self) -> tuple[str, str]:
        return (INTRINSIC, self.name)

    # -- the one reward computation ---------------------------------------------------
    @abc.abstractmethod
    def compute(self, td: TensorDictBase) -> torch.Tensor:
        """The raw reward of each transition of ``td`` (``[*B]``, with ``td["next"]``)."""

    @abc.abstractmethod
    def loss(self, td: TensorDictBase) -> TensorDict:
        """Named scalar losses (``loss_<name>`` keys) of its networks on a batch."""

    # -- the two data paths -----------------------------------------------------------
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        with torch.no_grad():
            value = self.compute(tensordict)
        tensordict.set(("next", *self.out_key), value.float())
        return tensordict

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        td = tensordict.empty()
        td.update(tensordict.exclude("next"))
        td.set("next", next_tensordict)
        with torch.no_grad():
            value = self.compute(td)
        next_tensordict.set(self.out_key, value.float())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # an observation entry exists at reset too: no transition yet, so no reward
        tensordict_reset.set(self.out_key, torch.zeros(tensordict_reset.shape, device=tensordict_reset.device))
        return tensordict_reset

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.out_key] = Unbounded(
            observation_spec.shape, dtype=torch.float32, device=observation_spec.device
        )
        return observation_spec

    # -- training ---------------------------------------------------------------------
    def optimizer(self) -> torch.optim.Optimizer:
        if self._optimizer is None:
            # foreach: the per-tensor loop's arithmetic (bitwise equal weights), fewer calls
            self._optimizer = torch.optim.Adam(self.parameters(), lr=self.lr, foreach=True)
        return self._optimizer

    def _minibatches(self, flat: TensorDictBase, size: int):
        """``epochs`` passes of minibatches of ``size``: over ``flat`` itself, or (``replay_frames``)
        as many minibatches drawn from the last ``replay_frames`` transitions, ``flat`` included."""
        if not self.replay_frames:
            for _ in range(self.epochs):
                for idx in torch.randperm(flat.numel(), device=flat.device).split(size):
                    yield flat[idx]
            return
        if self._replay is None:
            from torchrl.data import LazyTensorStorage, ReplayBuffer

            self._replay = ReplayBuffer(storage=LazyTensorStorage(self.replay_frames, device=flat.device or "cpu"),
                                        batch_size=size)
        self._replay.extend(flat.exclude(("next", INTRINSIC)))
        for _ in range(self.epochs * -(-flat.numel() // size)):
            yield self._replay.sample()

    def update(self, td: TensorDictBase, *, frames: int = 0) -> dict[str, float]:
        """``epochs`` passes of minibatch steps over ``td`` (flattened); mean losses as floats.
        With ``replay_frames``, the same number of steps on minibatches drawn from the last
        ``replay_frames`` transitions (more interacting transitions for the same compute; the
        buffer is not checkpointed: a resumed run refills it).

        A non-finite loss raises :class:`RewardError` before its optimizer step.
        """
        flat = td.reshape(-1)
        size = self.minibatch_size or flat.numel()
        steps = StepMeans()
        for minibatch in self._minibatches(flat, size):
            losses = self.loss(minibatch)
            total = sum(losses.values())
            if not torch.isfinite(total):
                raise RewardError(f"reward {self.name}: loss is {float(total)} at frame {frames}")
            opt = self.optimizer()
            opt.zero_grad()
            total.backward()
            opt.step()
            steps.add({key: float(value.detach()) for key, value in losses.items()})
        return steps.means()

    def get_extra_state(self) -> dict:
        return {"optimizer": None if self._optimizer is None else self._optimizer.state_dict()}

    def set_extra_state(self, state: dict) -> None:
        if state.get("optimizer") is not None:
            self.optimizer().load_state_dict(state["optimizer"])
