"""The batched MuJoCo backend: N ``MjData`` of one ``MjModel`` behind one TorchRL ``EnvBase``.

``env.backend: batched`` steps a task's N copies in this process without gymnasium around
each of them: one action tensor in, one physics call per env (MuJoCo releases the GIL, so
``threads`` > 1 steps envs side by side), one readings row per env, then the task's
observation, ``object_state``, reward and ``info`` entries computed for all N at once by the
same array functions the gymnasium classes use (:mod:`envs.fetch_logic`). Resets, actions
and readings are the task class's own methods applied to each ``MjData``, so the two
backends agree step for step through resets (``tests/test_batched.py``); each env draws
from its own generator, seeded ``seed + i`` as gymnasium's ``SyncVectorEnv`` seeds its envs.

The task class is built once, as a template: its model (compiled as the gymnasium class
compiles it), its constants (initial state, reward settings) and its methods.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np
import torch
from gymnasium.utils import seeding
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from envs import fetch_logic

#: the tasks the batched backend steps (the others run on ``backend: gymnasium``)
BATCHED_TASKS = (
    "EmpowerRL/FetchBox-v0",
    "EmpowerRL/FetchCylinder-v0",
    "EmpowerRL/FetchSphere-v0",
    "EmpowerRL/FetchPickAndPlace-v0",
)
_INFO_DTYPES = {"grasp": torch.bool, "contact": torch.bool, "near": torch.bool}


def check_task(task: str) -> None:
    """Refuse, in one line, a task the batched backend does not step."""
    if task not in BATCHED_TASKS:
        raise ValueError(
            f"env.backend=batched: task {task!r} is not supported by the batched backend "
            f"(it steps {', '.join(BATCHED_TASKS)}); use env.backend=gymnasium for it"
        )


def _template(task: str, kwargs: Mapping[str, Any]):
    from envs.registry import TASKS

    module, name = TASKS[task].entry_point.split(":")
    return getattr(importlib.import_module(module), name)(**dict(kwargs))


class BatchedFetchEnv(EnvBase):
    """``num_envs`` copies of a Fetch task (lifting or pick-and-place) as one TorchRL env.

    Keys and specs are those of ``GymWrapper`` around the gymnasium task (observations
    float64 before ``DoubleToFloat``; ``info_keys`` as entries of the env's batch shape;
    ``truncated`` after ``max_episode_steps``, as gymnasium's ``TimeLimit``).
    """

    def __init__(
        self,
        task: str,
        num_envs: int,
        *,
        kwargs: Mapping[str, Any] | None = None,
        max_episode_steps: int | None = None,
        info_keys: Sequence[str] = (),
        threads: int = 1,
        device: str | torch.device = "cpu",
    ):
        check_task(task)
        from envs.registry import TASKS

        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.task = task
        self.num_envs = num_envs
        self.tmpl = _template(task, kwargs or {})
        self.goal_task = task == "EmpowerRL/FetchPickAndPlace-v0"
        self.max_episode_steps = int(max_episode_steps or TASKS[task].max_episode_steps)
        self.model = self.tmpl.model
        self.datas = [mujoco.MjData(self.model) for _ in range(num_envs)]
        self.rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self.readings = np.zeros((num_envs, fetch_logic.WIDTH))
        self.rest_height = np.zeros(num_envs)
        self.goal = np.zeros((num_envs, 3))
        self.elapsed = np.zeros(num_envs, dtype=np.int64)
        self.dt = self.tmpl.dt
        self.rotation = getattr(self.tmpl, "object_rotation", "euler")
        self.info_keys = list(info_keys)
        self.threads = max(1, int(threads))
        # contiguous chunks of envs, one per thread, each with its own reader (Jacobian buffers)
        self._chunks = [c for c in np.array_split(np.arange(num_envs), self.threads) if len(c)]
        self._readers = [fetch_logic.Reader(self.model) for _ in self._chunks]
        self._pool = ThreadPoolExecutor(len(self._chunks)) if len(self._chunks) > 1 else None
        self._make_specs()

    # -- specs -------------------------------------------------------------------------
    def _make_specs(self) -> None:
        n, f64 = self.num_envs, torch.float64
        space = self.tmpl.observation_space
        obs = {k: Unbounded((n, *space[k].shape), dtype=f64, device=self.device) for k in space.spaces}
        for k in self.info_keys:
            if k not in self._info(np.zeros((1, fetch_logic.WIDTH)), np.zeros(1), np.zeros((1, 3))):
                raise ValueError(f"env.info_keys: {k!r} is not an info entry of {self.task}")
            obs[k] = Unbounded((n,), dtype=_INFO_DTYPES.get(k, torch.float32), device=self.device)
        self.observation_spec = Composite(obs, shape=(n,), device=self.device)
        low = torch.as_tensor(self.tmpl.action_space.low, dtype=torch.float32).expand(n, -1)
        high = torch.as_tensor(self.tmpl.action_space.high, dtype=torch.float32).expand(n, -1)
        self.action_spec = Bounded(low=low, high=high, shape=low.shape, dtype=torch.float32, device=self.device)
        self.reward_spec = Unbounded((n, 1), dtype=torch.float32, device=self.device)
        self.done_spec = Composite(
            {k: Categorical(2, (n, 1), dtype=torch.bool, device=self.device) for k in ("done", "terminated", "truncated")},
            shape=(n,), device=self.device,
        )
        self._low = self.tmpl.action_space.low
        self._high = self.tmpl.action_space.high

    # -- what the task computes from readings, for all envs at once ----------------------
    def _info(self, r: np.ndarray, rest: np.ndarray, goal: np.ndarray) -> dict[str, np.ndarray]:
        t = self.tmpl
        if self.goal_task:
            return fetch_logic.pick_place_info(r, goal, t.height_offset, t.distance_threshold)
        return fetch_logic.lift_info(r, rest, **t.reward_params)

    def _outputs(self, info: dict[str, np.ndarray]) -> TensorDict:
        r = self.readings
        out = {
            "observation": fetch_logic.observation(r, self.dt),
            "object_state": fetch_logic.object_state(r, self.dt, self.rotation),
        }
        if self.goal_task:
            out["achieved_goal"] = fetch_logic.col(r, "object_pos").copy()
            out["desired_goal"] = self.goal.copy()
        for k in self.info_keys:
            out[k] = info[k]
        return TensorDict({k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in out.items()},
                          batch_size=self.batch_size, device=self.device)

    # -- physics, per env, in chunks (one per thread) -------------------------------------
    def _run(self, fn, envs: np.ndarray, *args) -> None:
        if self._pool is None:
            fn(envs, self._readers[0], *args)
            return
        parts = [np.intersect1d(c, envs) for c in self._chunks]
        jobs = [self._pool.submit(fn, p, rd, *args) for p, rd in zip(parts, self._readers) if len(p)]
        for j in jobs:
            j.result()

    def _step_chunk(self, envs, reader, action: np.ndarray) -> None:
        step, datas, r = self.tmpl.step_physics, self.datas, self.readings
        for i in envs:
            step(datas[i], action[i])
            reader(datas[i], r[i])

    def _reset_chunk(self, envs, reader) -> None:
        t, datas, r = self.tmpl, self.datas, self.readings
        for i in envs:
            t.reset_physics(datas[i], self.rngs[i])
            if self.goal_task:
                self.goal[i] = t.sample_goal(self.rngs[i])
            reader(datas[i], r[i])

    # -- EnvBase -------------------------------------------------------------------------
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        envs = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask.reshape(-1).cpu().numpy())
        self._run(self._reset_chunk, envs)
        self.rest_height[envs] = fetch_logic.col(self.readings, "object_pos")[envs, 2]
        self.elapsed[envs] = 0
        out = self._outputs(self._info(self.readings, self.rest_height, self.goal))
        zeros = torch.zeros((self.num_envs, 1), dtype=torch.bool, device=self.device)
        out.update({"done": zeros, "terminated": zeros.clone(), "truncated": zeros.clone()})
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        if action.shape != (self.num_envs, *self._low.shape) or not np.all(np.isfinite(action)):
            raise ValueError(f"{self.task}: action has shape {action.shape} or non-finite values; "
                             f"expected finite values, shape {(self.num_envs, *self._low.shape)}")
        action = np.clip(action, self._low, self._high)
        self._run(self._step_chunk, np.arange(self.num_envs), action)
        self.elapsed += 1
        info = self._info(self.readings, self.rest_height, self.goal)
        if self.goal_task:
            reward = fetch_logic.goal_reward(fetch_logic.col(self.readings, "object_pos"), self.goal,
                                             self.tmpl.distance_threshold)
        else:
            reward = info["extrinsic_reward"]
        out = self._outputs(info)
        truncated = torch.from_numpy(self.elapsed >= self.max_episode_steps).reshape(-1, 1)
        out.update({
            "reward": torch.from_numpy(np.asarray(reward, dtype=np.float32)).reshape(-1, 1),
            "done": truncated.clone(),
            "terminated": torch.zeros_like(truncated),
            "truncated": truncated,
        })
        return out

    def _set_seed(self, seed: int | None) -> None:
        # as GymWrapper over a SyncVectorEnv: env i gets seed + i, and seeding resets every env
        self.rngs = [seeding.np_random(None if seed is None else seed + i)[0] for i in range(self.num_envs)]
        self.reset()

    def close(self, *, raise_if_closed: bool = True) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None
        super().close(raise_if_closed=raise_if_closed)
