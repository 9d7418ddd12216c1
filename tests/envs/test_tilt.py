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


def _turned(backend: str, yaws: tuple[float, ...], rotation: str) -> list[np.ndarray]:
    """``object_state`` of one fetch_box env with its box turned to each of ``yaws`` about the
    world z axis in turn, read through ``backend``'s own path (the gymnasium class's
    observation, or the batched backend's readings and outputs)."""
    if backend == "gymnasium":
        env = gym.make("EmpowerRL/FetchBox-v0", object_rotation=rotation).unwrapped
        env.reset(seed=0)
        data = env.data
    else:
        from empower_rl.batched import BatchedEnv

        env = BatchedEnv("EmpowerRL/FetchBox-v0", 1, kwargs={"object_rotation": rotation})
        data = env.datas[0]
    states = []
    try:
        adr = env.model.joint("object0:joint").qposadr[0]
        for yaw in yaws:
            data.qpos[adr + 3 : adr + 7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
            mujoco.mj_forward(env.model, data)
            if backend == "gymnasium":
                states.append(env._observe()["object_state"])
            else:
                env._readers[0](data, env.readings[0])
                states.append(env._outputs()[0]["object_state"][0].numpy())
    finally:
        env.close()
    return states


import pytest  # noqa: E402


@pytest.mark.parametrize("backend", ["gymnasium", "batched"])
def test_a_turn_across_pi_is_a_tiny_icm_error_with_the_default_rotation(backend):
    """The Euler wrap-around (issue 26): a 1e-6 rad turn of the box across yaw = ±π. With the
    default rotation matrix columns, the untrained ICM forward model ("the object stays put",
    zero_init) errs by < 1e-6; with the Euler angles (the paper's reading) by ~2π²."""
    import torch
    from tensordict import TensorDict
    from torchrl.data import Bounded, Composite, Unbounded

    from empower_rl.rewards.icm import ICMReward

    def icm_error(rotation: str) -> float:
        before, after = _turned(backend, (math.pi - 5e-7, math.pi + 5e-7), rotation)
        spec = Composite(object_state=Unbounded(before.shape))
        icm = ICMReward(observation_spec=spec, action_spec=Bounded(-1, 1, (4,)), zero_init=True)
        td = TensorDict({"object_state": torch.as_tensor(before, dtype=torch.float32)[None],
                         "action": torch.zeros(1, 4),
                         "next": {"object_state": torch.as_tensor(after, dtype=torch.float32)[None]}}, [1])
        return float(icm(td)["next", "intrinsic", "icm"])

    assert icm_error("matrix") < 1e-6
    assert icm_error("euler") > 19.0  # ½ (2π)²: the jump the fix removes
    assert _turned(backend, (0.0,), "matrix")[0].shape == (15,)
