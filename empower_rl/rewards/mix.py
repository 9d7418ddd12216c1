"""``RewardMix``: the one place rewards are normalized, weighted and added (DESIGN.md).

Reads the task reward r^e from ``("next", "reward")`` (or ``("next", "extrinsic_reward")``
when the batch has been through a mix before, so applying it twice is harmless) and each
component's raw value from ``("next", "intrinsic", <name>)``; writes

- ``("next", "extrinsic_reward")`` = r^e, the only reward evaluation reports;
- ``("next", "intrinsic", <name>_norm)`` = the normalized value of each component;
- ``("next", "intrinsic_reward")`` = r^i = Σ_k w_k · norm_k(r_k);
- ``("next", "intrinsic", "w_icm")`` with the adaptive weighting, the ICM weight per step.
- ``("next", "reward")`` = r^e + β r^i, what the algorithm optimizes (β = 0.01 in the paper).

With no components (``reward=none``) r^i = 0 and ``reward`` equals the extrinsic reward.

Weights are constant, or the paper's adaptive Empowerment+ICM weights (appendix,
"Empowerment Implementation"):

    w_icm = 0.5 (1 − tanh(slope (r̄_icm − threshold))),   w_emp = 1 − w_icm,

slope 200 and threshold 0.12, where r̄_icm is the *raw* ICM reward averaged over all parallel
envs at that time step: over every batch dim but the last (time) of a collected
``[num_envs, T]`` batch, over the batch of an env step ``[num_envs]``, and over the whole
sample of a flat replay batch ``[N]`` (there the envs and steps are mixed).

``adaptive.calibrate: N`` (not the paper's) sets the threshold from the run itself instead of
the constant: ``factor`` x the mean raw ICM of collected batches ``N // 2 + 1`` to ``N`` (the
first half is skipped: its forward model is still untrained), with w_icm = 1 (ICM alone) until
then; the threshold is kept in the state dict, so a resumed run keeps it. The constant 0.12 is
a per-task number in the paper's units (``docs/results/screen_box.md``).

``adaptive.average: batch`` (not the paper's) averages r̄_icm over the whole collected batch,
every env and time step, instead: the phase switch the paper describes ("after the average ICM
reward reaches a certain threshold"), without the per-time-step switching that synchronized
envs produce (``docs/results/diagnosis.md`` section 5: at the time steps when some envs move
the object, every env of that step is paid the empowerment reward). It differs from ``step``
on collected ``[num_envs, T]`` batches only.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Literal, TypedDict

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

from empower_rl.constraints import AtLeast, Finite, NonNegative, Positive, check_arguments
from empower_rl.keys import EXTRINSIC_REWARD, INTRINSIC, INTRINSIC_REWARD, NORM, REWARD, W_ICM
from empower_rl.moments import RunningMoments

#: ``norm_window``: how many values the running moments pool at most
NormWindow = Annotated[int, AtLeast(2, "values")]


class Adaptive(TypedDict, total=False):
    """The paper's adaptive ICM/empowerment weights (``reward.adaptive``; the module docstring)."""

    icm: str  # the components' names
    empowerment: str
    threshold: Finite
    slope: Positive
    average: Literal["step", "batch"]  # over the envs of each time step (the paper), or the batch
    calibrate: Annotated[int, AtLeast(2, "batches")] | None
    factor: Positive


class RewardMix(Transform):
    """Normalize, weight and add intrinsic rewards to the extrinsic one.

    Args:
        names: the intrinsic components to mix, by their ``name``.
        beta: scale of the intrinsic reward in ``reward = r^e + beta * r^i``.
        weights: constant weight per component (default 1 each).
        normalize: divide each component by its running std (pooled over every step and
            env of the collected batches; the mean is not subtracted, so a positive reward
            stays positive and keeps its ordering: ``RunningMoments(center=False, unbiased=True)``).
            ``False``: each component's raw value.
        norm_center: also subtract the running mean (not the paper's).
        norm_window: the running moments forget, pooling at most this many values
            (:class:`~empower_rl.moments.RunningMoments` ``window``: an exponential moving
            average with a memory of ``norm_window / (steps per batch)`` batches); ``None``
            never forgets (the paper's "running average", as read here).
        adaptive: ``{"icm": <name>, "empowerment": <name>, "threshold": 0.12, "slope": 200,
            "average": "step", "calibrate": None, "factor": 4.0}`` for the paper's adaptive
            weights (the two names' constant weights are ignored); ``average: batch`` averages
            ICM over the whole batch; ``calibrate: N`` sets the threshold from the run's own ICM.

    Example:
        >>> from tensordict import TensorDict
        >>> td = TensorDict({"next": {"reward": torch.ones(4, 1)}}, [4])
        >>> RewardMix()(td)["next", "reward"].shape
        torch.Size([4, 1])
    """

    def __init__(
        self,
        names: tuple[str, ...] = (),
        *,
        beta: NonNegative = 0.01,
        weights: Mapping[str, NonNegative] | None = None,
        normalize: bool = True,
        norm_center: bool = False,
        norm_window: NormWindow | None = None,
        adaptive: Adaptive | None = None,
    ) -> None:
        super().__init__(in_keys=[], out_keys=[])
        if adaptive is not None:
            missing = [adaptive[k] for k in ("icm", "empowerment") if adaptive.get(k) not in names]
            if missing:
                raise ValueError(f"reward.adaptive names {missing}, which are not among the components {list(names)}")
            check_arguments(RewardMix, adaptive=adaptive)
        self.adaptive = dict(adaptive) if adaptive is not None else None
        self.names = tuple(names)
        self.beta = beta
        self.weights = {n: float((weights or {}).get(n, 1.0)) for n in self.names}
        self.normalize = normalize
        self.norms = nn.ModuleDict({n: RunningMoments(center=norm_center, unbiased=True, window=norm_window)
                                    for n in self.names})
        self.calibrate = int(self.adaptive.get("calibrate") or 0) if self.adaptive else 0
        if self.calibrate:
            # batches seen, the sum of their mean raw ICM, and the threshold (-1 until set; a
            # checkpoint refuses non-finite state): buffers, so a checkpoint carries a
            # calibration that is done or under way
            self.register_buffer("calib", torch.tensor([0.0, 0.0, -1.0], dtype=torch.float64))
        #: set by the trainer: fold each batch into the running statistics
        self.update_stats = False

    def _mix(self, next_td: TensorDictBase) -> TensorDictBase:
        if EXTRINSIC_REWARD in next_td.keys():
            extrinsic = next_td.get(EXTRINSIC_REWARD)
        else:
            extrinsic = next_td.get(REWARD)
            next_td.set(EXTRINSIC_REWARD, extrinsic.clone())
        intrinsic = torch.zeros_like(extrinsic)
        weights = self._weights(next_td, extrinsic.shape)
        for name in self.names:
            raw = next_td.get((INTRINSIC, name)).reshape(extrinsic.shape)
            if self.update_stats:
                self.norms[name].update(raw)
            value = self.norms[name](raw) if self.normalize else raw
            next_td.set((INTRINSIC, name + NORM), value.reshape(raw.shape[: next_td.ndim]))
            intrinsic = intrinsic + weights[name] * value
        next_td.set(INTRINSIC_REWARD, intrinsic)
        next_td.set(REWARD, extrinsic + self.beta * intrinsic)
        return next_td

    def _weights(self, next_td: TensorDictBase, shape: torch.Size) -> dict[str, torch.Tensor | float]:
        if self.adaptive is None:
            return self.weights
        icm, emp = self.adaptive["icm"], self.adaptive["empowerment"]
        raw = next_td.get((INTRINSIC, icm))
        per_step = self.adaptive.get("average", "step") == "step"
        dims = tuple(range(raw.ndim - 1)) if raw.ndim >= 2 and per_step else tuple(range(raw.ndim))
        mean_icm = raw.mean(dim=dims, keepdim=True).expand_as(raw) if dims else raw
        threshold = self._threshold(raw)
        if threshold is None:  # calibrating: ICM alone
            w_icm = torch.ones_like(raw)
        else:
            w_icm = 0.5 * (1 - torch.tanh(self.adaptive.get("slope", 200.0) * (mean_icm - threshold)))
        next_td.set((INTRINSIC, W_ICM), w_icm)
        return {**self.weights, icm: w_icm.reshape(shape), emp: (1 - w_icm).reshape(shape)}

    def _threshold(self, raw_icm: torch.Tensor) -> float | None:
        """The switch's threshold: the constant, or (``calibrate``) the run's own, None while
        it is being measured; a collected batch (``update_stats``) counts towards it."""
        if not self.calibrate:
            return float(self.adaptive.get("threshold", 0.12))
        seen = int(self.calib[0])
        if self.update_stats and seen < self.calibrate:
            if seen >= self.calibrate // 2:
                self.calib[1] += float(raw_icm.double().mean())
            self.calib[0] += 1
            if seen + 1 == self.calibrate:
                used = self.calibrate - self.calibrate // 2
                self.calib[2] = float(self.adaptive.get("factor", 4.0)) * float(self.calib[1]) / used
        return None if self.calib[2] < 0 else float(self.calib[2])

    @property
    def threshold(self) -> float | None:
        """The threshold in use (None: no adaptive weights, or still calibrating)."""
        if not self.adaptive:
            return None
        if not self.calibrate:
            return float(self.adaptive.get("threshold", 0.12))
        return None if self.calib[2] < 0 else float(self.calib[2])

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        self._mix(tensordict.get("next"))
        return tensordict

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._mix(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # observation entries exist at reset too, before any transition: zeros
        shape, device = tensordict_reset.shape, tensordict_reset.device
        for key in (EXTRINSIC_REWARD, INTRINSIC_REWARD):
            tensordict_reset.set(key, torch.zeros((*shape, 1), device=device))
        for key in self._per_step_keys():
            tensordict_reset.set((INTRINSIC, key), torch.zeros(shape, device=device))
        return tensordict_reset

    def _per_step_keys(self) -> list[str]:
        return [n + NORM for n in self.names] + ([W_ICM] if self.adaptive else [])

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        # observation entries, not reward entries: a second reward key would make
        # ``env.reward_key`` ambiguous (TORCHRL_NOTES, RNDTransform)
        shape, device = observation_spec.shape, observation_spec.device
        for key in (EXTRINSIC_REWARD, INTRINSIC_REWARD):
            observation_spec[key] = Unbounded((*shape, 1), dtype=torch.float32, device=device)
        for name in self._per_step_keys():
            observation_spec[(INTRINSIC, name)] = Unbounded(
                observation_spec.shape, dtype=torch.float32, device=observation_spec.device
            )
        return observation_spec
