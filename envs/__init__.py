"""empower-rl's MuJoCo task suite; importing this package registers every task with gymnasium."""

from envs.registry import TASKS, Task, make, register_tasks

register_tasks()

__all__ = ["TASKS", "Task", "make", "register_tasks"]
