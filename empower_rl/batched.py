"""The batched MuJoCo backend: N ``MjData`` of one ``MjModel`` behind one TorchRL ``EnvBase``.

``env.backend: batched`` steps a task's N copies in this process without gymnasium around
each of them: one action tensor in, one physics call per env (MuJoCo releases the GIL, so
``threads`` > 1 steps envs side by side), one readings row per env, then the task's
observation, ``object_state``, reward and ``info`` entries computed for all N at once by the
same array functions the gymnasium classes use (:class:`envs.common.BatchedTask`). Resets, actions
and readings are the task class's own methods applied to each ``MjData``, so the two
backends agree step for step through resets (``tests/test_batched.py``); each env draws
from its own generator, seeded ``seed + i`` as gymnasium's ``SyncVectorEnv`` seeds its envs
(with ``episode_seeds``, one generator per episode instead: :class:`BatchedEnv`).

The task class is built once, as a template: its model (compiled as the gymnasium class
compiles it), its constants (initial state, reward settings) and its methods.
"""

from __future__ import annotations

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

from empower_rl.keys import ACTION, REWARD
from envs.registry import TASKS

#: the tasks the batched backend steps: those whose class is a BatchedTask (the others run on
#: ``backend: gymnasium``)
BATCHED_TASKS = tuple(task.id for task in TASKS.values() if task.batched)


def info_spec(key: str, batch: tuple[int, ...] = (), device=None) -> Unbounded:
    """The spec of info entry ``key`` with ``batch`` leading dims, on both backends (the
    gymnasium one's info reader too): bool for envs.common.BOOL_INFO, else float32; a scalar
    per env unless envs.common.INFO_SHAPES gives a shape."""
    from envs.common import BOOL_INFO, INFO_SHAPES

    return Unbounded((*batch, *INFO_SHAPES.get(key, ())), dtype=torch.bool if key in BOOL_INFO else torch.float32,
                     device=device)


def check_task(task: str, *, name: str | None = None) -> None:
    """Refuse, in one line, a task the batched backend does not step (``name``: its env's)."""
    if task not in BATCHED_TASKS:
        raise ValueError(
            f"env.backend=batched: {f'{name} ({task})' if name else task} is not supported by the batched "
            f"backend; use env.backend=gymnasium for it (it steps {', '.join(BATCHED_TASKS)})"
        )


def _template(task: str, kwargs: Mapping[str, Any]):
    return TASKS[task].env_class()(**dict(kwargs))


class BatchedEnv(EnvBase):
    """``num_envs`` copies of a task (any :class:`envs.common.BatchedTask`) as one TorchRL env.

    Keys and specs are those of ``GymWrapper`` around the gymnasium task (observations
    float64 before ``DoubleToFloat``; ``info_keys`` as entries of the env's batch shape;
    ``truncated`` after ``max_episode_steps``, as gymnasium's ``TimeLimit``).

    ``stagger``: at a full reset (the collector's first), env i's episode clock starts at a
    random step in ``[0, max_episode_steps)`` (drawn from a generator of the env's seed), so
    its first episode is shorter and the N episode clocks stay apart from then on, instead
    of every env resetting at the same step (issue 26: with synchronized envs the paper's
    per-time-step ICM average flips inside every episode, for all envs at once).

    ``episode_seeds`` (``collector.exact_resume``): env i's start state of its k-th episode is
    drawn from a generator seeded by (the env's seed, 0, i, k), k counted from the steps it has
    taken (``steps_done`` before this env was built, for a resumed run), and when every env
    resets together this process's torch RNG (a collector worker's action sampling) is seeded
    by (the seed, 1, k). In a collector worker, what a batch collects then depends on the seed
    and its episode index only: a run resumed at a batch boundary collects what the
    uninterrupted run does (an in-process collector would reseed the trainer: refused, in
    validation.check_exact_resume). Episodes of fixed length, ended by ``max_episode_steps``.
    Off: one generator per env for the whole run.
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
        stagger: bool = False,
        episode_seeds: bool = False,
        steps_done: int = 0,
        device: str | torch.device = "cpu",
    ):
        check_task(task)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.task = task
        self.num_envs = num_envs
        self.tmpl = _template(task, kwargs or {})
        self.max_episode_steps = int(max_episode_steps or TASKS[task].max_episode_steps)
        self.model = self.tmpl.model
        self.datas = [mujoco.MjData(self.model) for _ in range(num_envs)]
        self.rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self.threads = max(1, int(threads))
        # contiguous chunks of envs, one per thread, each with its own reader (it has buffers)
        self._chunks = [c for c in np.array_split(np.arange(num_envs), self.threads) if len(c)]
        self._readers = [self.tmpl.make_reader() for _ in self._chunks]
        self.readings = np.zeros((num_envs, self._readers[0].layout.width))
        self._pool = ThreadPoolExecutor(len(self._chunks)) if len(self._chunks) > 1 else None
        self.elapsed = np.zeros(num_envs, dtype=np.int64)
        self.stagger = bool(stagger)
        self.episode_seeds = bool(episode_seeds)
        self.steps_total = np.full(num_envs, int(steps_done), dtype=np.int64)  # each env's steps, the run's
        self._seed: int | None = None
        self._clock_rng = np.random.default_rng()
        # the episode constants (rest height, goal), [N, ...], from a first reset of each env
        self.episode: dict[str, np.ndarray] = {}
        self._run(self._reset_chunk, np.arange(num_envs))
        self.info_keys = list(info_keys)
        self._make_specs()

    # -- specs -------------------------------------------------------------------------
    def _make_specs(self) -> None:
        n, f64 = self.num_envs, torch.float64
        space = self.tmpl.observation_space
        obs = {k: Unbounded((n, *space[k].shape), dtype=f64, device=self.device) for k in space.spaces}
        _, _, info = self.tmpl.batch_outputs(self.readings, self.episode)
        for k in self.info_keys:
            if k not in info:
                raise ValueError(f"env.info_keys: {k!r} is not an info entry of {self.task}; it has {', '.join(info)}")
            obs[k] = info_spec(k, (n,), device=self.device)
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

    def _outputs(self) -> tuple[TensorDict, np.ndarray]:
        obs, reward, info = self.tmpl.batch_outputs(self.readings, self.episode)
        out = dict(obs)
        for k in self.info_keys:
            out[k] = info[k]
        td = TensorDict({k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in out.items()},
                        batch_size=self.batch_size, device=self.device)
        return td, reward

    # -- physics, per env, in chunks (one per thread) -------------------------------------
    def _run(self, fn, envs: np.ndarray, *args) -> None:
        if self._pool is None:
            fn(envs, self._readers[0], *args)
            return
        # every env (a step): the chunks as they are; a partial reset: each chunk's share
        parts = self._chunks if len(envs) == self.num_envs else [np.intersect1d(c, envs) for c in self._chunks]
        jobs = [self._pool.submit(fn, p, rd, *args) for p, rd in zip(parts, self._readers) if len(p)]
        for j in jobs:
            j.result()

    def _step_chunk(self, envs, reader, action: np.ndarray) -> None:
        step, datas, r = self.tmpl.step_physics, self.datas, self.readings
        for i in envs:
            step(datas[i], action[i])
            reader(datas[i], r[i])

    def _reset_chunk(self, envs, reader) -> None:
        tmpl, datas, r = self.tmpl, self.datas, self.readings
        for i in envs:
            constants = tmpl.reset_episode(datas[i], self._episode_rng(i) if self.episode_seeds else self.rngs[i])
            for k, v in constants.items():
                if k not in self.episode:
                    self.episode[k] = np.zeros((self.num_envs, *np.shape(v)))
                self.episode[k][i] = v
            reader(datas[i], r[i])

    # -- EnvBase -------------------------------------------------------------------------
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        envs = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask.reshape(-1).cpu().numpy())
        self._run(self._reset_chunk, envs)
        self.elapsed[envs] = 0
        if self.episode_seeds and len(envs) == self.num_envs and self._seed is not None:
            # the actions of the batch that starts here: drawn from a stream of (seed, episode)
            torch.manual_seed(int(np.random.SeedSequence([self._seed, 1, self._episode(0)]).generate_state(1)[0]))
        if self.stagger and mask is None:  # the first reset: episode clocks start apart
            self.elapsed[:] = self._clock_rng.integers(0, self.max_episode_steps, self.num_envs)
        out, _ = self._outputs()
        zeros = torch.zeros((self.num_envs, 1), dtype=torch.bool, device=self.device)
        out.update({"done": zeros, "terminated": zeros.clone(), "truncated": zeros.clone()})
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(ACTION).detach().cpu().numpy().astype(np.float64)
        if action.shape != (self.num_envs, *self._low.shape) or not np.all(np.isfinite(action)):
            raise ValueError(f"{self.task}: action has shape {action.shape} or non-finite values; "
                             f"expected finite values, shape {(self.num_envs, *self._low.shape)}")
        action = np.clip(action, self._low, self._high)
        self._run(self._step_chunk, np.arange(self.num_envs), action)
        self.elapsed += 1
        self.steps_total += 1
        out, reward = self._outputs()
        truncated = torch.from_numpy(self.elapsed >= self.max_episode_steps).reshape(-1, 1)
        out.update({
            REWARD: torch.from_numpy(np.asarray(reward, dtype=np.float32)).reshape(-1, 1),
            "done": truncated.clone(),
            "terminated": torch.zeros_like(truncated),
            "truncated": truncated,
        })
        return out

    def _episode(self, i: int) -> int:
        """Env i's episode index (``episode_seeds``): its steps so far over the episode length."""
        return int(self.steps_total[i] // self.max_episode_steps)

    def _episode_rng(self, i: int) -> np.random.Generator:
        """The start-state generator of env i's current episode (``episode_seeds``)."""
        entropy = None if self._seed is None else [self._seed, 0, i, self._episode(i)]
        return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy)))

    def _set_seed(self, seed: int | None) -> None:
        # as GymWrapper over a SyncVectorEnv: env i gets seed + i, and seeding resets every env
        self._seed = seed
        self.rngs = [seeding.np_random(None if seed is None else seed + i)[0] for i in range(self.num_envs)]
        self._clock_rng = np.random.default_rng(None if seed is None else [seed, 1])
        self.reset()

    def close(self, *, raise_if_closed: bool = True) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None
        super().close(raise_if_closed=raise_if_closed)
