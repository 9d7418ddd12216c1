"""A task that fails on purpose, for the survival tests: Fetch box lifting whose env dies
after ``fail_after`` steps, by raising in ``step`` or by SIGKILL to its own process (a collector
worker killed from outside looks the same to the trainer).

Used as ``env.task=tests.faulty:FaultyFetchBox-v0 env.backend=gymnasium +env.kwargs.fail_after=N +env.kwargs.how=kill``:
gymnasium imports this module (in each worker process too) before making the task.
"""

from __future__ import annotations

import os
import signal

import gymnasium as gym

import envs  # noqa: F401  (registers EmpowerRL/FetchBox-v0)



class Faulty(gym.Wrapper):
    def __init__(self, env: gym.Env, fail_after: int, how: str) -> None:
        super().__init__(env)
        self.fail_after, self.how, self.steps = fail_after, how, 0

    def step(self, action):
        self.steps += 1
        in_worker = __import__("multiprocessing").parent_process() is not None
        if self.steps > self.fail_after and in_worker:  # the trainer's own probe/eval envs never fail
            if self.how == "kill":
                os.kill(os.getpid(), signal.SIGKILL)
            raise RuntimeError(f"faulty env: step {self.steps} fails on purpose")
        return self.env.step(action)


def make_faulty(fail_after: int = 10**9, how: str = "raise", **kwargs) -> gym.Env:
    return Faulty(gym.make("EmpowerRL/FetchBox-v0", **kwargs).unwrapped, fail_after, how)


if "FaultyFetchBox-v0" not in gym.registry:
    gym.register("FaultyFetchBox-v0", entry_point=make_faulty, max_episode_steps=50)
