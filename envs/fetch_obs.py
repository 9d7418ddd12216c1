"""Fetch's 25-D observation, computed from cached indices instead of name look-ups.

gymnasium-robotics rebuilds the Fetch observation each step by looking up all 15 robot
joints by name (``robot_get_obs``) and four site velocities by separate Jacobians: about
0.3 ms a step, a third of a FetchBox step. This mixin returns the same arrays, in the same
layout (``tests/envs/test_fetch_obs.py`` checks equality), from indices found once.
"""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium_robotics.utils import rotations


class FastFetchObservations:
    """Mixin for a ``MujocoFetchEnv`` subclass with an object; list it before the env."""

    _obs_index: tuple | None = None

    def _site_velocity(self, site: int) -> tuple[np.ndarray, np.ndarray]:
        jacp = np.zeros((3, self.model.nv))
        jacr = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jacp, jacr, site)
        return jacp @ self.data.qvel, jacr @ self.data.qvel

    def generate_mujoco_observations(self):
        if self._obs_index is None:
            m = self.model
            robot = [j for j in range(m.njnt) if m.joint(j).name.startswith("robot")]
            fingers = robot[-2:]  # upstream takes the last two robot joints: the fingers
            self._obs_index = (
                m.site("robot0:grip").id,
                m.site("object0").id,
                np.array([m.jnt_qposadr[j] for j in fingers]),
                np.array([m.jnt_dofadr[j] for j in fingers]),
            )
        grip, obj, finger_qpos, finger_dofs = self._obs_index
        d, dt = self.data, self.n_substeps * self.model.opt.timestep
        grip_pos = d.site_xpos[grip].copy()
        grip_velp = self._site_velocity(grip)[0] * dt
        object_pos = d.site_xpos[obj].copy()
        object_rot = rotations.mat2euler(d.site_xmat[obj].reshape(3, 3))
        velp, velr = self._site_velocity(obj)
        object_velp = velp * dt - grip_velp
        object_velr = velr * dt
        return (
            grip_pos,
            object_pos,
            object_pos - grip_pos,
            d.qpos[finger_qpos].copy(),
            object_rot,
            object_velp,
            object_velr,
            grip_velp,
            d.qvel[finger_dofs] * dt,
        )
