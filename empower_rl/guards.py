"""Non-finite guards: stop a run where a NaN or inf first appears, naming the key and frame.

A NaN in an observation, an action or a loss spreads into every weight within one optimizer
step, and from there into every later batch; the first place it shows up is the only one
that says where it came from. Three places check:

- :class:`FiniteSteps`, the first transform of every env (``envs.make_env``): each step's
  and reset's output, before the policy reads it. A simulator that blows up mid-episode
  would otherwise surface one step later as the env refusing a NaN *action*, which points
  at the policy.
- :func:`check_finite` on each collected batch (policy outputs included: ``action``,
  ``loc``, ``scale``, ``action_log_prob``) before any reward or loss reads it, and on each
  update's ``loss/`` metrics (``train.update``);
- the intrinsic rewards, on their own values and losses (``RewardModule.apply``;
  :class:`RewardError` is a :class:`NonFiniteError`).

The cost is one ``torch.isfinite(x).all()`` per key per env step or batch: ~1 ms for a
3,000-frame batch of the Fetch keys, against seconds of collection and training.

The command line (``app.main``) prints the error as one line and exits with :data:`EXIT_STATUS`; the run
never saves a checkpoint after it, so the last good checkpoint stays the last one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import torch
from tensordict import TensorDictBase
from torchrl.envs import Transform

from empower_rl.errors import EndsRun

EXIT_STATUS = 3  # the command line's exit status for a run stopped by a non-finite value (2: bad input)


class NonFiniteError(RuntimeError, EndsRun):
    """A NaN or inf in a batch, an action or a loss; training must not go on from it."""

    exit_code = EXIT_STATUS


def check_finite(values: TensorDictBase | Mapping[str, object], *, where: str, frames: int,
                 prefix: str = "", under: tuple[str, ...] = ()) -> None:
    """Raise :class:`NonFiniteError` naming the first key of ``values`` (a TensorDict's
    floating-point leaves, nested keys included, or a dict's numbers and tensors whose key
    starts with ``prefix``) that holds a NaN or inf.

    ``where`` says what ``values`` is (``"collected batch"``, ``"losses"``); ``frames`` is
    the run's frame counter when they were met: the frames trained on before this batch,
    as the rewards' errors and the algorithms count them (the last good checkpoint is at
    or before it). ``under`` is prepended to the keys named (``("next",)`` for a step's output).
    """
    if isinstance(values, TensorDictBase):
        items = values.items(include_nested=True, leaves_only=True)
    else:
        items = ((k, v) for k, v in values.items() if str(k).startswith(prefix))
    for key, value in items:
        if isinstance(value, torch.Tensor):
            if value.is_floating_point() and not bool(torch.isfinite(value).all()):
                raise NonFiniteError(f"non-finite value in {_name(key, under)} at frame {frames} "
                                     f"({where}: {_count(value)})")
        elif isinstance(value, float) and not math.isfinite(value):
            raise NonFiniteError(f"non-finite value in {_name(key, under)} at frame {frames} ({where}: {value})")


class FiniteSteps(Transform):
    """Raise :class:`NonFiniteError` when an env's step or reset returns a NaN or inf
    (any floating-point entry: observations, ``object_state``, goals, reward, info), naming
    the key and the frames this env copy has stepped (its own count: a worker does not know
    the run's).

    It lives where the env does, so in a collector worker the error ends that worker (its
    traceback names the key); with ``collector.num_workers=1`` it reaches the command line
    (``app.main``), which prints it as one line.
    """

    def __init__(self, task: str) -> None:
        super().__init__()
        self.task, self.frames = task, 0

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        self.frames += max(1, next_tensordict.numel())
        check_finite(next_tensordict, where=f"returned by {self.task}'s step; frames of this env copy",
                     frames=self.frames, under=("next",))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        check_finite(tensordict_reset, where=f"returned by {self.task}'s reset; frames of this env copy",
                     frames=self.frames)
        return tensordict_reset


def _name(key: str | tuple[str, ...], under: tuple[str, ...] = ()) -> str:
    key = (key,) if isinstance(key, str) else tuple(key)
    return key[0] if not under and len(key) == 1 else repr((*under, *key))


def _count(value: torch.Tensor) -> str:
    nan, inf = int(torch.isnan(value).sum()), int(torch.isinf(value).sum())
    return f"{nan} NaN and {inf} inf of {value.numel()} values"
