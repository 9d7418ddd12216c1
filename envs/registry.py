"""The one registry of empower-rl tasks; ``import envs`` registers them with gymnasium.

Each task class declares its gymnasium id and episode length (``TASK_ID``,
``MAX_EPISODE_STEPS``); :data:`TASKS` reads them from the classes listed here, and whether
the batched backend can step a task from the class too (:func:`envs.common.steps_batched`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym

from envs.common import steps_batched
from envs.fetch_box import FetchBoxEnv
from envs.fetch_cylinder import FetchCylinderEnv
from envs.fetch_pick_place import FetchPickAndPlaceEnv
from envs.fetch_sphere import FetchSphereEnv
from envs.pr2_box import PR2BoxEnv


@dataclass(frozen=True)
class Task:
    """One task: its gymnasium id, entry point and episode length, and whether the batched
    backend (``empower_rl.batched``) steps it."""

    id: str
    entry_point: str
    max_episode_steps: int
    kwargs: dict = field(default_factory=dict)
    batched: bool = False

    @classmethod
    def of(cls, env_class: type) -> Task:
        """The task that ``env_class`` declares."""
        return cls(env_class.TASK_ID, f"{env_class.__module__}:{env_class.__qualname__}",
                   env_class.MAX_EPISODE_STEPS, batched=steps_batched(env_class))

    def env_class(self) -> type:
        """The class behind :attr:`entry_point`."""
        import importlib

        module, name = self.entry_point.split(":")
        return getattr(importlib.import_module(module), name)


TASKS: dict[str, Task] = {
    t.id: t
    for t in map(Task.of, [FetchPickAndPlaceEnv, FetchBoxEnv, FetchCylinderEnv, FetchSphereEnv, PR2BoxEnv])
}


def register_tasks() -> None:
    """Register every task (and gymnasium-robotics' own) with gymnasium; idempotent."""
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    for task in TASKS.values():
        if task.id not in gym.registry:
            gym.register(
                task.id,
                entry_point=task.entry_point,
                max_episode_steps=task.max_episode_steps,
                kwargs=task.kwargs,
            )


def make(task_id: str, **kwargs) -> gym.Env:
    """``gymnasium.make`` for a task of the suite, with a one-line error for unknown ids."""
    if task_id not in TASKS:
        raise ValueError(f"unknown task {task_id!r}; choose one of {', '.join(sorted(TASKS))}")
    register_tasks()
    return gym.make(task_id, **kwargs)
