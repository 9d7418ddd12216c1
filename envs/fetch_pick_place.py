"""Fetch pick-and-place with the paper's 0/1 sparse reward and an extrinsic ``object_state``.

Builds on gymnasium-robotics' ``FetchPickAndPlace-v4`` (same model, action, 25-D
observation, goal sampling); what changes:

- reward: 1 when the object is within ``distance_threshold`` (0.05 m) of the goal, else 0
  (the paper's "Extrinsic Task Rewards"; gymnasium-robotics gives -1/0). ``compute_reward``
  follows, so HER relabelling gets the same reward for a substituted goal.
- observation dict gains ``object_state`` (12,), see :func:`envs.common.object_state`.
- ``info`` carries ``is_success``, ``object_height`` (m above its resting height) and
  ``grasp`` (both fingers touch the object).
- resets let the object settle on the table (``settle_substeps`` physics steps with the
  robot held still): upstream, the object still moves by ~1e-4 over the first steps, so
  robot motion alone would seem to change ``object_state``.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium_robotics.envs.fetch.pick_and_place import MujocoFetchPickAndPlaceEnv

from envs.common import OBJECT_STATE_DIM, check_action, object_state, settle_fetch_object
from envs.fetch_obs import FastFetchObservations

TASK_ID = "EmpowerRL/FetchPickAndPlace-v0"
MAX_EPISODE_STEPS = 50


class FetchPickAndPlaceEnv(FastFetchObservations, MujocoFetchPickAndPlaceEnv):
    """FetchPickAndPlace-v4 with the paper's reward and the empower-rl key contract."""

    def __init__(self, distance_threshold: float = 0.05, settle_substeps: int = 20, **kwargs):
        self.settle_substeps = settle_substeps
        super().__init__(reward_type="sparse", **kwargs)
        self.distance_threshold = distance_threshold
        self.observation_space = spaces.Dict(
            {
                **self.observation_space.spaces,
                "object_state": spaces.Box(-np.inf, np.inf, (OBJECT_STATE_DIM,), np.float64),
            }
        )
        self._finger_geoms = None

    def compute_reward(self, achieved_goal, goal, info):
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(goal), axis=-1)
        return (d <= self.distance_threshold).astype(np.float32)

    def step(self, action):
        action = check_action(TASK_ID, action, self.action_space.shape)
        obs, reward, terminated, truncated, info = super().step(action)
        info.update(self._diagnostics())
        # compute_reward gives numpy float32 (arrays for HER); step returns a Python float,
        # as gymnasium's API and stable-baselines3's checker ask, and the lifting tasks do.
        return obs, float(reward), terminated, truncated, info

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        info["is_success"] = np.float32(self._is_success(obs["achieved_goal"], self.goal))
        info.update(self._diagnostics())
        return obs, info

    def _reset_sim(self):
        super()._reset_sim()
        settle_fetch_object(self, self.settle_substeps)
        return True

    def _get_obs(self):
        obs = super()._get_obs()
        obs["object_state"] = object_state(self.model, self.data, "object0", self.dt)
        return obs

    def _diagnostics(self) -> dict:
        # numpy scalars, not Python ones: TorchRL's info reader reads ``.dtype``.
        height = np.float32(self.data.site("object0").xpos[2] - self.height_offset)
        return {"object_height": height, "grasp": np.bool_(self._grasp())}

    def _grasp(self) -> bool:
        """Both finger bodies touch the object (contact pairs read as arrays: this runs
        every step, and a Python loop over ``data.contact`` cost more than the obs)."""
        if self._finger_geoms is None:
            body = self.model.body
            fingers = [body("robot0:r_gripper_finger_link").id, body("robot0:l_gripper_finger_link").id]
            self._finger_geoms = (np.asarray(fingers), self.model.body("object0").id)
        fingers, obj = self._finger_geoms
        if self.data.ncon == 0:
            return False
        pairs = self.model.geom_bodyid[self.data.contact.geom[: self.data.ncon]]  # [ncon, 2] bodies
        partners = pairs[:, ::-1][pairs == obj]  # the body on the other side of each object contact
        return bool((partners == fingers[0]).any() and (partners == fingers[1]).any())
