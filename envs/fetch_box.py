"""Fetch lifting a box: the paper's Figure 2(a) task, ``EmpowerRL/FetchBox-v0``.

The object is a cube with 0.05 m edges; the extrinsic reward (paper, "Extrinsic Task
Rewards") is ``r = 50 (h - 0.01)`` while the gripper centre is less than 0.01 m from the
cube's centre, else 0. See :class:`envs.fetch_lift.FetchLiftEnv` for the rest.
"""

from __future__ import annotations

from typing import Any

import mujoco

from envs.fetch_lift import FetchLiftEnv

EDGE = 0.05  # m


class FetchBoxEnv(FetchLiftEnv):
    """Fetch lifting a 0.05 m cube; reward 50 (h - 0.01) within 0.01 m of its centre."""

    TASK_ID = "EmpowerRL/FetchBox-v0"
    MAX_EPISODE_STEPS = 50
    OBJECT_TYPE = mujoco.mjtGeom.mjGEOM_BOX
    OBJECT_SIZE = (EDGE / 2, EDGE / 2, EDGE / 2)
    REST_HALF_HEIGHT = EDGE / 2

    def __init__(self, *, reward_scale: float = 50.0, **kwargs: Any):
        super().__init__(reward_scale=reward_scale, **kwargs)
