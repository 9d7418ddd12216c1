"""Fetch lifting a cylinder: the paper's Figure 2(b) task, ``EmpowerRL/FetchCylinder-v0``.

The object is a standing cylinder 0.1 m high with radius 0.03 m; the extrinsic reward
(paper, "Extrinsic Task Rewards") is ``r = 500 (h - 0.01)`` while the gripper centre is less
than 0.01 m from the cylinder's centre, else 0. See :class:`envs.fetch_lift.FetchLiftEnv`.
"""

from __future__ import annotations

from typing import Any

import mujoco

from envs.fetch_lift import FetchLiftEnv

RADIUS = 0.03  # m
HEIGHT = 0.1  # m


class FetchCylinderEnv(FetchLiftEnv):
    """Fetch lifting a standing cylinder (r 0.03 m, 0.1 m high); reward 500 (h - 0.01)."""

    TASK_ID = "EmpowerRL/FetchCylinder-v0"
    MAX_EPISODE_STEPS = 50
    OBJECT_TYPE = mujoco.mjtGeom.mjGEOM_CYLINDER
    OBJECT_SIZE = (RADIUS, HEIGHT / 2, 0.0)  # MuJoCo cylinder: radius, half-length
    REST_HALF_HEIGHT = HEIGHT / 2

    def __init__(self, *, reward_scale: float = 500.0, **kwargs: Any):
        super().__init__(reward_scale=reward_scale, **kwargs)
