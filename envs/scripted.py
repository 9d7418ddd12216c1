"""Scripted grasp-and-lift controllers: proof that each lifting task is solvable.

Each controller runs the same five phases (move above the object, open, descend, close,
lift) and is a callable ``obs -> action`` holding its phase for one episode; make a new one
per episode with :func:`scripted_policy`. The tests use them to show that the sparse
reward is reachable, and ``python -m envs.render --policy scripted`` to show a grasp.
They read privileged simulator state where a real controller would (the PR2 controller
solves inverse kinematics on the task's model); they are references, not learners.
"""

from __future__ import annotations

from typing import Protocol

import gymnasium as gym
import numpy as np

from empower_rl.keys import OBJECT_STATE, OBSERVATION
from envs.fetch_lift import FetchLiftEnv
from envs.pr2_box import GRIP_DOWN, PR2BoxEnv, ik_step


class Policy(Protocol):
    """What a controller is: the task's observation dict in, one action out."""

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray: ...


class FetchLiftController:
    """Grasp-and-lift for the Fetch lifting tasks, from the 25-D observation alone.

    Fetch's action moves the gripper by ``0.05 * a[:3]`` m and its fingers by ``a[3]``
    (positive opens). Observation layout (gymnasium-robotics): gripper position [0:3],
    object position [3:6].
    """

    def __init__(self, *, hover: float = 0.08, lift: float = 0.15, gain: float = 12.0):
        self.hover, self.lift, self.gain = hover, lift, gain
        self.phase = "above"
        self.timer = 0
        self.lift_target: np.ndarray | None = None

    def _move(self, grip: np.ndarray, target: np.ndarray, fingers: float) -> np.ndarray:
        return np.append(np.clip(self.gain * (target - grip), -1.0, 1.0), fingers)

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        o = obs[OBSERVATION]
        grip, obj = o[0:3], o[3:6]
        if self.phase == "above":
            target = obj + [0.0, 0.0, self.hover]
            if np.linalg.norm(target - grip) < 0.01:
                self.phase = "descend"
            return self._move(grip, target, 1.0)
        if self.phase == "descend":
            if np.linalg.norm(obj - grip) < 0.004:
                self.phase, self.timer = "close", 0
            return self._move(grip, obj, 1.0)
        if self.phase == "close":
            self.timer += 1
            if self.timer >= 4:
                self.phase = "lift"
                self.lift_target = obj + [0.0, 0.0, self.lift]
            return self._move(grip, obj, -1.0)
        return self._move(grip, self.lift_target, -1.0)


class PR2LiftController:
    """Grasp-and-lift for the PR2 box task: joint displacements from inverse kinematics.

    Each step solves one damped-least-squares IK step (:func:`envs.pr2_box.ik_step`) on the
    task's own model and state for the grip site's next waypoint, top-down. ``data``: the
    ``MjData`` to read, if not the env's own (one env of the batched backend).
    """

    def __init__(self, env: PR2BoxEnv, *, hover: float = 0.1, lift: float = 0.12, data=None):
        self.env, self.hover, self.lift = env, hover, lift
        self.data = env.data if data is None else data
        self.phase = "above"
        self.timer = self.squeezed = 0
        self.lift_target: np.ndarray | None = None

    def _move(self, target: np.ndarray, fingers: float) -> np.ndarray:
        env = self.env
        dq = ik_step(env.model, self.data, env.grip_site, env.arm_dofs, target, GRIP_DOWN)
        return np.append(np.clip(dq / env.joint_step, -1.0, 1.0), fingers)

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        env = self.env
        grip = self.data.site_xpos[env.grip_site]
        obj = obs[OBJECT_STATE][:3]
        if self.phase == "above":
            target = obj + [0.0, 0.0, self.hover]
            if np.linalg.norm(target - grip) < 0.01:
                self.phase = "descend"
            return self._move(target, 1.0)
        if self.phase == "descend":
            if np.linalg.norm(obj - grip) < 0.006:
                self.phase, self.timer = "close", 0
            return self._move(obj, 1.0)
        if self.phase == "close":
            # Squeeze until both fingers touch the box, and a little longer.
            self.timer += 1
            if all(env.finger_contacts(self.data)):
                self.squeezed += 1
            if self.squeezed >= 3 or self.timer >= 20:
                self.phase = "lift"
                self.lift_target = obj + [0.0, 0.0, self.lift]
            return self._move(obj, -1.0)
        return self._move(self.lift_target, -1.0)


def has_scripted_policy(env: gym.Env) -> bool:
    """Whether :func:`scripted_policy` has a controller for ``env`` (the lifting tasks)."""
    return isinstance(env.unwrapped, (FetchLiftEnv, PR2BoxEnv))


def scripted_policy(env: gym.Env) -> Policy:
    """A fresh grasp-and-lift controller for ``env`` (any wrapper of a lifting task)."""
    base = env.unwrapped
    if isinstance(base, FetchLiftEnv):
        return FetchLiftController()
    if isinstance(base, PR2BoxEnv):
        return PR2LiftController(base)
    raise ValueError(f"{base.spec.id if base.spec else type(base).__name__}: no scripted controller; "
                     "expected a lifting task (FetchBox, FetchCylinder, FetchSphere, PR2Box)")
