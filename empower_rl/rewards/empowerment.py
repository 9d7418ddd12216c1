"""The empowerment reward: I(a_t; s^ex_{t+1} | s_t) from a mutual-information bound.

The paper's contribution (sections III-IV, appendix "Empowerment Implementation"): one-step
empowerment of the behaviour policy ω over the extrinsic (object) state only,

    E(s_t) ≈ I^ω(a_t; s^ex_{t+1} | s_t),

estimated pointwise by one of the bounds of :mod:`empower_rl.bounds` with x = a_t,
y = s^ex_{t+1}, z = s_t (``bound=vlb|kld|jsd``):

- VLB: log q(a_t | s^ex_{t+1}, s_t) − log π(a_t | s_t), with log π recorded by the behaviour
  policy at collection (``action_log_prob``);
- JSD / KLD: read from the critic T(a_t, s_t, s^ex_{t+1}); its negatives ã_t ~ π(· | s_t) are
  drawn from the policy's recorded distribution (``loc``, ``scale``: a TanhNormal bounded
  by the action spec), so the reward never needs the policy itself.

Transitions that carry no policy distribution (random actions: ``check_env_specs``, random
warm-up frames) were drawn uniformly over the action box, and are treated as such.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Composite, TensorSpec
from torchrl.modules import TanhNormal

from empower_rl.constraints import NonNegativeInt, Positive, PositiveInt
from empower_rl.keys import ACTION, ACTION_LOG_PROB, LOC, OBJECT_STATE, OBSERVATION, SCALE
from empower_rl.rewards.base import IntrinsicReward, require_key
from empower_rl.spaces import action_bounds


class EmpowermentReward(IntrinsicReward):
    """Empowerment of the behaviour policy over ``object_state``, from an MI bound.

    Reads ``action`` [*B, A], the state ``state_keys`` at t [*B, S] (concatenated),
    ``("next", "object_state")`` [*B, S_ex] (and ``object_state`` with ``object_change``) and, when present, ``action_log_prob`` [*B],
    ``loc``/``scale`` [*B, A]; writes ``("next", "intrinsic", "empowerment")`` [*B], the
    bound's pointwise MI estimate.

    Args:
        bound: a partial of an :class:`~empower_rl.bounds.MIBound` class (``conf/bound/``),
            called with ``x_dim``, ``y_dim``, ``z_dim``.
        negatives: policy samples ã per transition for the critic bounds' loss.
        state_keys: what s_t is (default: the full ``observation``).
        object_change: y is the object's change s^ex_{t+1} − s^ex_t instead of s^ex_{t+1}
            (not the paper's). Given s_t, which holds s^ex_t, the two are one-to-one, so the
            MI is the same; the network is handed the difference it would otherwise have to
            learn (and ``object_state``'s rotation need not match the observation's).
        replay_frames: train the critic on minibatches drawn from its last ``replay_frames``
            transitions instead of the current batch alone (not the paper's;
            :meth:`~empower_rl.rewards.base.IntrinsicReward.update`).

    Example:
        >>> from functools import partial  # doctest: +SKIP
        >>> from empower_rl.bounds import JSDBound  # doctest: +SKIP
        >>> emp = EmpowermentReward(observation_spec=env.observation_spec,  # doctest: +SKIP
        ...                         action_spec=env.action_spec, bound=partial(JSDBound))
        >>> emp(batch)["next", "intrinsic", "empowerment"].shape == batch.shape  # doctest: +SKIP
    """

    name = "empowerment"
    reads_bound = True

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec,
        bound: Callable[..., torch.nn.Module],
        negatives: PositiveInt = 1,
        state_keys: Sequence[str] = (OBSERVATION,),
        object_change: bool = False,
        lr: Positive = 1e-4,
        epochs: PositiveInt = 1,
        minibatch_size: PositiveInt | None = None,
        replay_frames: NonNegativeInt = 0,
        name: str | None = None,
    ) -> None:
        super().__init__(name=name, lr=lr, epochs=epochs, minibatch_size=minibatch_size, replay_frames=replay_frames)
        y_dim = require_key(observation_spec, OBJECT_STATE, self.name).shape[-1]
        self.state_keys = list(state_keys)
        z_dim = sum(require_key(observation_spec, k, self.name).shape[-1] for k in self.state_keys)
        self.action_dim = action_spec.shape[-1]
        self.bound = bound(x_dim=self.action_dim, y_dim=y_dim, z_dim=z_dim)
        self.negatives = negatives
        self.object_change = object_change
        low, high = action_bounds(action_spec)
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())

    # (x, y, z) = (a_t, s^ex_{t+1}, s_t), flattened to [N, d]
    def _xyz(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        x = td.get(ACTION).reshape(-1, self.action_dim)
        y = td.get(("next", OBJECT_STATE))
        if self.object_change:
            y = y - td.get(OBJECT_STATE)
        z = torch.cat([td.get(k) for k in self.state_keys], -1)
        return x, y.reshape(-1, y.shape[-1]), z.reshape(-1, z.shape[-1])

    def _log_pi(self, td: TensorDictBase) -> torch.Tensor:
        if ACTION_LOG_PROB in td.keys():
            return td.get(ACTION_LOG_PROB).reshape(-1)
        uniform = -torch.log(self.high - self.low).sum()
        return uniform.expand(td.numel())

    def _policy_samples(self, td: TensorDictBase) -> torch.Tensor:
        """ã ~ π(· | s_t): ``[negatives, N, A]``."""
        n = td.numel()
        if LOC in td.keys() and SCALE in td.keys():
            dist = TanhNormal(td.get(LOC).reshape(n, -1), td.get(SCALE).reshape(n, -1),
                              low=self.low, high=self.high)
            return dist.sample((self.negatives,))
        u = torch.rand(self.negatives, n, self.action_dim, device=self.low.device)
        return self.low + u * (self.high - self.low)

    def compute(self, td: TensorDictBase) -> torch.Tensor:
        x, y, z = self._xyz(td)
        kwargs = {"log_px": self._log_pi(td)} if getattr(self.bound, "needs_log_px", False) else {}
        return self.bound.pointwise(x, y, z, **kwargs).reshape(td.shape)

    def loss(self, td: TensorDictBase) -> TensorDict:
        x, y, z = self._xyz(td)
        self.bound.update_normalizer(x, y, z)
        kwargs = {}
        if getattr(self.bound, "needs_log_px", False):
            kwargs["log_px"] = self._log_pi(td)
        if getattr(self.bound, "needs_x_neg", False):
            kwargs["x_neg"] = self._policy_samples(td)
        return TensorDict({f"loss_{self.name}": self.bound.loss(x, y, z, **kwargs)}, [])

