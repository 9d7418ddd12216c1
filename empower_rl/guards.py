"""Non-finite guards: stop a run where a NaN or inf first appears, naming the key and frame.

A NaN in an observation, an action or a loss spreads into every weight within one optimizer
step, and from there into every later batch; the first place it shows up is the only one
that says where it came from. :func:`check_finite` is called on each collected batch
(before any reward or loss reads it) and on each update's ``loss/`` metrics; the intrinsic
rewards check their own values (``RewardModule.apply``, :class:`RewardError` is a
:class:`NonFiniteError`). The cost is one ``torch.isfinite(x).all()`` per key per batch.

``train.py`` prints the error as one line and exits with :data:`EXIT_STATUS`; the run
never saves a checkpoint after it, so the last good checkpoint stays the last one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import torch
from tensordict import TensorDictBase

EXIT_STATUS = 3  # train.py's exit status for a run stopped by a non-finite value (2: bad input)


class NonFiniteError(RuntimeError):
    """A NaN or inf in a batch, an action or a loss; training must not go on from it."""


def check_finite(values: TensorDictBase | Mapping[str, object], *, where: str, frames: int,
                 prefix: str = "") -> None:
    """Raise :class:`NonFiniteError` naming the first key of ``values`` (a TensorDict's
    floating-point leaves, nested keys included, or a dict's numbers and tensors whose key
    starts with ``prefix``) that holds a NaN or inf.

    ``where`` says what ``values`` is (``"collected batch"``, ``"losses"``); ``frames`` is
    the run's frame counter when they were met: the frames trained on before this batch,
    as the rewards' errors and the algorithms count them (the last good checkpoint is at
    or before it).
    """
    if isinstance(values, TensorDictBase):
        items = values.items(include_nested=True, leaves_only=True)
    else:
        items = ((k, v) for k, v in values.items() if str(k).startswith(prefix))
    for key, value in items:
        if isinstance(value, torch.Tensor):
            if value.is_floating_point() and not bool(torch.isfinite(value).all()):
                raise NonFiniteError(f"non-finite value in {_name(key)} at frame {frames} ({where}: {_count(value)})")
        elif isinstance(value, float) and not math.isfinite(value):
            raise NonFiniteError(f"non-finite value in {_name(key)} at frame {frames} ({where}: {value})")


def _name(key: str | tuple[str, ...]) -> str:
    return str(key) if isinstance(key, str) else repr(tuple(key))


def _count(value: torch.Tensor) -> str:
    nan, inf = int(torch.isnan(value).sum()), int(torch.isinf(value).sum())
    return f"{nan} NaN and {inf} inf of {value.numel()} values"
