"""Fetch pick-and-place with the paper's 0/1 sparse reward and an extrinsic ``object_state``.

Builds on gymnasium-robotics' ``FetchPickAndPlace-v4`` (same model, action, 25-D
observation, goal sampling); what changes:

- reward: 1 when the object is within ``distance_threshold`` (0.05 m) of the goal, else 0
  (the paper's "Extrinsic Task Rewards"; gymnasium-robotics gives -1/0). ``compute_reward``
  follows, so HER relabelling gets the same reward for a substituted goal.
- observation dict gains ``object_state`` (15,), see :func:`envs.common.object_state`.
- ``info`` carries ``is_success``, ``object_height`` (m above its resting height),
  ``contact`` (a finger touches the object), ``grasp`` (both do) and ``grip_pos`` (3,), the
  gripper centre in the world frame (m).
- resets let the object settle on the table (``settle_substeps`` physics steps with the
  robot held still): upstream, the object still moves by ~1e-4 over the first steps, so
  robot motion alone would seem to change ``object_state``.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium_robotics.envs.fetch.pick_and_place import MujocoFetchPickAndPlaceEnv

from empower_rl.keys import ACHIEVED_GOAL, DESIRED_GOAL, OBJECT_STATE, OBSERVATION
from envs import fetch_logic
from envs.common import DEFAULT_OBJECT_ROTATION, OBJECT_STATE_DIMS, check_action, check_rotation
from envs.fetch_logic import FetchTaskMixin

class FetchPickAndPlaceEnv(FetchTaskMixin, MujocoFetchPickAndPlaceEnv):
    """FetchPickAndPlace-v4 with the paper's reward and the empower-rl key contract."""

    TASK_ID = "EmpowerRL/FetchPickAndPlace-v0"
    MAX_EPISODE_STEPS = 50

    def __init__(self, distance_threshold: float = 0.05, settle_substeps: int = 20,
                 object_rotation: str = DEFAULT_OBJECT_ROTATION, **kwargs):
        self.settle_substeps = settle_substeps
        self.object_rotation = check_rotation(object_rotation)
        super().__init__(reward_type="sparse", **kwargs)
        self.distance_threshold = distance_threshold
        self.observation_space = spaces.Dict(
            {
                **self.observation_space.spaces,
                OBJECT_STATE: spaces.Box(-np.inf, np.inf, (OBJECT_STATE_DIMS[self.object_rotation],), np.float64),
            }
        )

    def compute_reward(self, achieved_goal, goal, info):
        return fetch_logic.goal_reward(achieved_goal, goal, self.distance_threshold)

    def step(self, action):
        action = check_action(self.TASK_ID, action, self.action_space.shape)
        obs, reward, terminated, truncated, info = super().step(action)
        info.update(self._diagnostics())
        # compute_reward gives numpy float32 (arrays for HER); step returns a Python float,
        # as gymnasium's API and stable-baselines3's checker ask, and the lifting tasks do.
        return obs, float(reward), terminated, truncated, info

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        info.update(self._diagnostics())
        return obs, info

    # -- the batched-task methods (envs.common.BatchedTask) -------------------------------
    def reset_episode(self, data, rng) -> dict[str, np.ndarray]:
        """Reset ``data``, then draw the goal (in gymnasium-robotics' order of draws)."""
        self.reset_physics(data, rng)
        return {"goal": self.sample_goal(rng)}

    def batch_outputs(self, r: np.ndarray, episode: dict[str, np.ndarray]):
        """Observations (goal keys too), 0/1 reward and ``info`` for readings ``[N, width]``."""
        achieved, goal = fetch_logic.col(r, "object_pos").copy(), episode["goal"]
        obs = {
            OBSERVATION: fetch_logic.observation(r, self.dt),
            ACHIEVED_GOAL: achieved,
            DESIRED_GOAL: goal.copy(),
            OBJECT_STATE: fetch_logic.object_state(r, self.dt, self.object_rotation),
        }
        info = fetch_logic.pick_place_info(r, goal, self.height_offset, self.distance_threshold)
        return obs, fetch_logic.goal_reward(achieved, goal, self.distance_threshold), info

    # -- gymnasium-robotics' hooks, through the same methods -------------------------------
    def _get_obs(self):
        # upstream's constructor observes once before any goal is drawn (self.goal is empty)
        goal = self.goal if self.goal.size else np.zeros(3)
        obs, _, self._info = self.batch_outputs(self.readings(), {"goal": goal[None]})
        return {k: v[0] for k, v in obs.items()} | {DESIRED_GOAL: self.goal.copy()}

    def _diagnostics(self) -> dict:
        # the info of the observation just made (step and reset end with _get_obs)
        return fetch_logic.one_env_info(self._info)
