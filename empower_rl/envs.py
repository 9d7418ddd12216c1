"""TorchRL environments of the empower-rl task suite.

``make_env(env_cfg, num_envs=...)`` returns a batched TorchRL env of ``num_envs`` copies of a
gymnasium task, with float32 specs, the task's ``info`` diagnostics as TensorDict entries and
the extrinsic episode return (``episode_reward``). Build functions are module-level so worker
processes can pickle them (TORCHRL_NOTES: a lambda builds a throw-away env in the parent).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import torch
from hydra.utils import instantiate
from torchrl.data import Composite
from torchrl.envs import (
    Compose,
    DoubleToFloat,
    EnvBase,
    GymEnv,
    GymWrapper,
    RewardSum,
    StepCounter,
    TransformedEnv,
)
from torchrl.envs.gym_like import default_info_dict_reader

from empower_rl.batched import info_spec
from empower_rl.guards import FiniteSteps
from empower_rl.spaces import action_bounds  # noqa: F401  (its old home: kept importable)


def make_task(task: str, *, info_keys: Sequence[str] = (), kwargs: Mapping[str, Any] | None = None) -> GymEnv:
    """One TorchRL ``GymEnv`` of a registered task; ``info_keys`` become TensorDict entries."""
    import envs  # noqa: F401  (registers the suite in this process, workers included)

    env = GymEnv(task, **dict(kwargs or {}))
    if info_keys:
        spec = Composite({k: info_spec(k) for k in info_keys})
        env.set_info_dict_reader(default_info_dict_reader(list(info_keys), spec=spec))
    return env


def _gymnasium_env(env_cfg: Mapping[str, Any], num_envs: int, info_keys: list[str], device,
                   stagger: bool = False) -> GymWrapper:
    """``num_envs`` gymnasium envs of the task in one ``SyncVectorEnv``, wrapped once
    (``stagger``: never, :func:`check_backend` refuses it)."""
    # One gymnasium SyncVectorEnv wrapped once: a single TensorDict per step for all envs,
    # ~25% more frames/s than a SerialEnv of GymEnvs here. Autoreset is DISABLED, the mode
    # TorchRL prefers: it resets the finished sub-envs itself, keeping "next" the true
    # last observation of each episode.
    # max_episode_steps: gymnasium's TimeLimit (None: the task's registered length)
    make_one = functools.partial(gym.make, env_cfg["task"], max_episode_steps=env_cfg.get("max_episode_steps"),
                                 **dict(env_cfg.get("kwargs", {}) or {}))
    vector = gym.vector.SyncVectorEnv([make_one] * num_envs, autoreset_mode=gym.vector.AutoresetMode.DISABLED)
    base = GymWrapper(vector, device=device)
    if info_keys:
        spec = Composite(
            {k: info_spec(k, (num_envs,)) for k in info_keys},
            shape=(num_envs,),
        )
        base.set_info_dict_reader(default_info_dict_reader(info_keys, spec=spec))
    return base


def _batched_env(env_cfg: Mapping[str, Any], num_envs: int, info_keys: list[str], device,
                 stagger: bool = False, *, episode_seeds: bool = False, steps_done: int = 0) -> EnvBase:
    """``num_envs`` MjData of the task's one MjModel behind one ``EnvBase`` (empower_rl.batched)."""
    from empower_rl.batched import BatchedEnv

    return BatchedEnv(env_cfg["task"], num_envs, kwargs=env_cfg.get("kwargs") or {},
                      max_episode_steps=env_cfg.get("max_episode_steps"), info_keys=info_keys,
                      threads=env_cfg.get("threads", 1), stagger=stagger, episode_seeds=episode_seeds,
                      steps_done=steps_done, device=device)


#: what ``env.backend`` accepts, and the function that builds each
BACKENDS = {"gymnasium": _gymnasium_env, "batched": _batched_env}


def check_backend(env_cfg: Mapping[str, Any], *, stagger: bool = False, episode_seeds: bool = False) -> None:
    """A one-line ``ValueError`` for an ``env.backend`` that does not exist, ``stagger`` or
    ``episode_seeds`` (``collector.exact_resume``) on a backend without them, or a task that
    the batched backend does not step."""
    backend = env_cfg.get("backend", "gymnasium")
    if backend not in BACKENDS:
        raise ValueError(f"env.backend={backend}: choose one of {', '.join(BACKENDS)}")
    for key, wanted in (("collector.stagger", stagger), ("collector.exact_resume", episode_seeds)):
        if wanted and backend != "batched":
            raise ValueError(f"{key}=true: needs env.backend=batched (env.backend={backend})")
    if backend == "batched":
        from empower_rl.batched import check_task

        check_task(env_cfg["task"], name=env_cfg.get("name"))


def episode_steps(env_cfg: Mapping[str, Any]) -> int:
    """The length of the task's episodes: ``env.max_episode_steps``, or (null) the length its
    task class declares (``MAX_EPISODE_STEPS``, registered with gymnasium by envs/registry.py)."""
    import importlib

    import envs  # noqa: F401  (registers the suite)

    steps = env_cfg.get("max_episode_steps")
    if steps is not None:
        return int(steps)
    module, _, task = str(env_cfg["task"]).rpartition(":")  # "module:id" as gymnasium.make takes it
    if module:
        importlib.import_module(module)
    steps = gym.spec(task).max_episode_steps
    if steps is None:
        raise ValueError(f"env.max_episode_steps=null: {task} has no registered episode length; give one")
    return int(steps)


def make_env(
    env_cfg: Mapping[str, Any],
    *,
    num_envs: int,
    device: str | torch.device = "cpu",
    seed: int | None = None,
    stagger: bool = False,
    episode_seeds: bool = False,
    steps_done: int = 0,
) -> TransformedEnv:
    """``num_envs`` copies of ``env_cfg.task`` stepped in this process (one vector env).

    Worker processes of a multi-process collector each call this with their share of the
    envs. Emits the keys of the DESIGN.md contract (``observation``, ``object_state``, goal
    keys for goal tasks), ``step_count`` and ``episode_reward`` (the extrinsic return: the
    env's own reward, before any intrinsic bonus, which is added in the trainer process).

    ``seed`` seeds the envs and this process's torch RNG: a collector worker builds its envs
    with it, so the policy's action sampling in that worker is reproducible too.
    ``stagger`` starts the envs' episode clocks apart (the batched backend's ``stagger``);
    ``episode_seeds`` and ``steps_done``: each episode seeded by its index (the batched
    backend's, ``collector.exact_resume``).
    """
    if seed is not None:
        torch.manual_seed(seed)
    import envs  # noqa: F401  (registers the suite in this process, workers included)

    check_backend(env_cfg, stagger=stagger, episode_seeds=episode_seeds)
    build = BACKENDS[env_cfg.get("backend", "gymnasium")]
    seeded = {"episode_seeds": True, "steps_done": steps_done} if episode_seeds else {}  # the batched backend's
    base = build(env_cfg, num_envs, list(env_cfg.get("info_keys", ())), device, stagger, **seeded)
    # FiniteSteps first: a NaN from the simulator stops the run at the step it appears (guards.py)
    env = TransformedEnv(base, Compose(FiniteSteps(env_cfg["task"]), DoubleToFloat(), StepCounter(), RewardSum()))
    for node in env_cfg.get("transforms") or ():  # env.transforms: the config's own, in order
        env.append_transform(instantiate(node))
    if seed is not None:
        env.set_seed(seed)
    return env


def make_collector(
    env_cfg: Mapping[str, Any],
    policy,
    *,
    num_envs: int,
    num_workers: int,
    frames_per_batch: int,
    total_frames: int,
    seed: int,
    device: str | torch.device = "cpu",
    stagger: bool = False,
    episode_seeds: bool = False,
    steps_done: int = 0,
):
    """The collector layout measured fastest on 2 cores: one worker process per core.

    ``num_workers > 1``: a ``MultiSyncCollector`` of ``num_workers`` processes, each stepping
    ``num_envs / num_workers`` envs (one vector env each, :func:`make_env`); batches come back as
    ``[num_envs, frames_per_batch / num_envs]`` (envs first, then time). ``num_workers == 1``:
    a plain ``Collector`` stepping all envs in this process. ``stagger``: the envs' episode
    clocks start apart (:func:`make_env`); ``episode_seeds``, ``steps_done``: each episode
    seeded by its index, ``steps_done`` steps per env already taken (:func:`make_env`).
    """
    seeded = {"episode_seeds": True, "steps_done": steps_done} if episode_seeds else {}
    from torchrl.collectors import Collector, MultiSyncCollector
    from torchrl.weight_update import SharedMemWeightSyncScheme

    per_worker = num_envs // num_workers
    if num_workers == 1:
        return Collector(
            make_env(env_cfg, num_envs=num_envs, seed=seed, stagger=stagger, **seeded),
            policy,
            frames_per_batch=frames_per_batch,
            total_frames=total_frames,
            device=device,
            storing_device="cpu",
        )
    return MultiSyncCollector(
        [functools.partial(make_env, dict(env_cfg), num_envs=per_worker, stagger=stagger, **seeded)] * num_workers,
        policy,
        create_env_kwargs=[{"seed": seed + 1000 * i} for i in range(num_workers)],
        frames_per_batch=frames_per_batch,
        total_frames=total_frames,
        cat_results=0,
        use_buffers=True,  # what TorchRL infers for our static specs, said so it need not warn each run
        # workers copy the weights at update_policy_weights_(), never mid-update
        weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
        device=device,
        storing_device="cpu",
    )


def probe_specs(env_cfg: Mapping[str, Any]) -> EnvBase:
    """A one-env copy whose specs are those of the batched env (less the batch dim)."""
    return make_env(env_cfg, num_envs=1)
