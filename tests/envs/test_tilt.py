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


def test_matrix_rotation_moves_as_little_as_the_box_where_euler_angles_jump():
    """Euler XYZ angles are singular at pitch -90 deg, where a cube tipped onto a side face
    rests: turn a box lying there (pitch -89.5 deg) by 1 mrad about the world z axis and
    compare how far each representation's entries move (measured in training runs: resting
    tipped boxes' Euler x and z jumped by up to 0.17 rad per step)."""
    from envs.common import object_state

    env = gym.make("EmpowerRL/FetchBox-v0").unwrapped
    try:
        env.reset(seed=0)
        adr = env.model.joint("object0:joint").qposadr[0]

        def state(yaw: float, rotation: str) -> np.ndarray:
            pitch = math.radians(-89.5)
            qy = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
            qz = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
            quat = np.zeros(4)
            mujoco.mju_mulQuat(quat, np.asarray(qz), np.asarray(qy))
            env.data.qpos[adr + 3 : adr + 7] = quat
            mujoco.mj_forward(env.model, env.data)
            return object_state(env.model, env.data, "object0", env.dt, rotation)

        moved = {}
        for rotation, width in (("euler", 3), ("matrix", 6)):
            a, b = state(0.0, rotation), state(1e-3, rotation)
            assert a.shape == ({"euler": (12,), "matrix": (15,)}[rotation])
            moved[rotation] = float(np.abs(b[3 : 3 + width] - a[3 : 3 + width]).max())
    finally:
        env.close()
    assert moved["matrix"] <= 1.1e-3, moved  # a rotation matrix entry moves at most the angle
    assert moved["euler"] > 0.05, moved  # ~0.11 rad for a 1 mrad turn


def test_unknown_object_rotation_is_refused_with_the_key():
    import pytest

    with pytest.raises(ValueError, match="object_rotation='quat': choose one of euler, matrix"):
        gym.make("EmpowerRL/FetchBox-v0", object_rotation="quat")
