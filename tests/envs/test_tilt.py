"""The ``tilt`` diagnostic of the Fetch lifting tasks: upright at rest, about pi/2 knocked over."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np

import envs  # noqa: F401  (registers the suite)


def test_cylinder_tilt_reads_upright_at_reset_and_pi_over_2_lying_down():
    env = gym.make("EmpowerRL/FetchCylinder-v0").unwrapped
    try:
        _, info = env.reset(seed=0)
        assert info["tilt"] < 0.05
        # lay the cylinder on its side: a quarter turn about the world x axis
        adr = env.model.joint("object0:joint").qposadr[0]
        env.data.qpos[adr + 3 : adr + 7] = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]
        mujoco.mj_forward(env.model, env.data)
        _, _, _, _, info = env.step(np.zeros(4))
        assert abs(info["tilt"] - math.pi / 2) < 0.1
    finally:
        env.close()
