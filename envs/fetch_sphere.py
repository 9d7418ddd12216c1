"""Fetch lifting a sphere: the paper's Figure 2(c) task, ``EmpowerRL/FetchSphere-v0``.

The object is a sphere of radius 0.04 m; the extrinsic reward (paper, "Extrinsic Task
Rewards") is ``r = 50 (h - 0.01)`` while the gripper centre is less than 0.01 m from the
sphere's centre, else 0. See :class:`envs.fetch_lift.FetchLiftEnv` for the rest.
"""

from __future__ import annotations

from typing import Any

import mujoco

from envs.fetch_lift import FetchLiftEnv

RADIUS = 0.04  # m


class FetchSphereEnv(FetchLiftEnv):
    """Fetch lifting a sphere of radius 0.04 m; reward 50 (h - 0.01) near its centre."""

    TASK_ID = "EmpowerRL/FetchSphere-v0"
    MAX_EPISODE_STEPS = 50
    OBJECT_TYPE = mujoco.mjtGeom.mjGEOM_SPHERE
    OBJECT_SIZE = (RADIUS, 0.0, 0.0)
    REST_HALF_HEIGHT = RADIUS

    def __init__(self, *, reward_scale: float = 50.0, **kwargs: Any):
        super().__init__(reward_scale=reward_scale, **kwargs)
