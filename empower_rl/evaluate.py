"""Evaluation with the deterministic policy: extrinsic return and success, nothing else.

The policy acts by its mode (``ExplorationType.DETERMINISTIC``: the TanhNormal's mean for
PPO/SAC, no exploration noise for DDPG) for one episode in each of ``episodes`` envs stepped
in this process; the reported return is the task's own reward, never an intrinsic bonus.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.envs import make_env


class Evaluator:
    """Runs ``episodes`` deterministic episodes on its own envs (built once, reseeded per call)."""

    def __init__(self, env_cfg: Mapping[str, Any], *, episodes: int, seed: int) -> None:
        self.env_cfg, self.episodes, self.seed = dict(env_cfg), episodes, seed
        self._env: EnvBase | None = None
        self.calls = 0

    def __call__(self, policy) -> dict[str, float]:
        if self._env is None:
            self._env = make_env(self.env_cfg, num_envs=self.episodes)
        self._env.set_seed(self.seed + 10_000 * self.calls)  # fresh but reproducible episodes
        self.calls += 1
        steps = int(self.env_cfg["max_episode_steps"])
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            rollout = self._env.rollout(steps, policy, break_when_any_done=False)
        nxt = rollout.get("next")
        done = nxt.get("done").squeeze(-1)  # [episodes, steps]
        first = done.float().cumsum(-1).eq(1) & done  # each env's first episode end
        metrics = {"eval/episode_return": float(nxt.get("episode_reward").squeeze(-1)[first].mean())}
        success_key = self.env_cfg.get("success_key")
        if success_key:
            metrics["eval/success_rate"] = float(nxt.get(success_key)[first].float().mean())
        return metrics

    def close(self) -> None:
        if self._env is not None:
            self._env.close(raise_if_closed=False)
