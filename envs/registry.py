"""The one registry of empower-rl tasks; ``import envs`` registers them with gymnasium."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym


@dataclass(frozen=True)
class Task:
    """One task: its gymnasium id, entry point and episode length."""

    id: str
    entry_point: str
    max_episode_steps: int
    kwargs: dict = field(default_factory=dict)


TASKS: dict[str, Task] = {
    t.id: t
    for t in [
        Task("EmpowerRL/FetchPickAndPlace-v0", "envs.fetch_pick_place:FetchPickAndPlaceEnv", 50),
        Task("EmpowerRL/FetchBox-v0", "envs.fetch_box:FetchBoxEnv", 50),
        Task("EmpowerRL/FetchCylinder-v0", "envs.fetch_cylinder:FetchCylinderEnv", 50),
        Task("EmpowerRL/FetchSphere-v0", "envs.fetch_sphere:FetchSphereEnv", 50),
        Task("EmpowerRL/PR2Box-v0", "envs.pr2_box:PR2BoxEnv", 100),
    ]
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
