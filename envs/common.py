"""Helpers shared by every task of the suite: the extrinsic state and action checks."""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium_robotics.utils import mujoco_utils, rotations

OBJECT_STATE_DIM = 12
#: ``object_state`` width for each rotation representation (``object_rotation=``).
OBJECT_STATE_DIMS = {"euler": 12, "matrix": 15}


def object_state(model: mujoco.MjModel, data: mujoco.MjData, site: str, dt: float,
                 rotation: str = "euler") -> np.ndarray:
    """The paper's extrinsic state s^ex of one object, in the world frame.

    Layout (12,): position (3, m), XYZ Euler rotation (3, rad), linear velocity (3) and
    angular velocity (3), both multiplied by the control step ``dt`` as gymnasium-robotics
    does for Fetch (units m/step and rad/step, which keeps all twelve entries on one scale).
    Unlike the Fetch observation, the velocity is the object's own, never relative to the
    gripper, so robot motion alone never changes it.

    ``rotation="matrix"`` (15,) replaces the Euler angles by the first two columns of the
    rotation matrix (6 numbers, continuous in the rotation; Zhou et al. 2019). Euler angles
    are what the Fetch observation carries, but they are singular at ±90° pitch: a cube
    tipped onto a side face rests exactly there, and its resting Euler x and z then jump by up
    to 0.17 rad from step to step (measured), which a forward model reads as motion.
    """
    site_id = model.site(site).id
    vel = np.zeros(6)  # [angular, linear], world frame (flg_local=0)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site_id, vel, 0)
    pos = data.site_xpos[site_id]
    mat = data.site_xmat[site_id].reshape(3, 3)
    if rotation == "euler":
        rot = rotations.mat2euler(mat)
    elif rotation == "matrix":
        rot = mat[:, :2].T.reshape(-1)
    else:
        raise ValueError(f"object_rotation={rotation!r}: choose one of {', '.join(OBJECT_STATE_DIMS)}")
    return np.concatenate([pos, rot, vel[3:] * dt, vel[:3] * dt])


def check_action(task: str, action: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``action`` as a float array, or raise a one-line error naming the task.

    Nothing non-finite, and nothing of the wrong shape, reaches the simulator.
    """
    action = np.asarray(action, dtype=np.float64)
    if action.shape != tuple(shape):
        raise ValueError(f"{task}: action has shape {action.shape}; expected {tuple(shape)}")
    if not np.all(np.isfinite(action)):
        raise ValueError(f"{task}: action {action.tolist()} has NaN or inf; expected finite values, shape {tuple(shape)}")
    return action


def settle_fetch_object(model: mujoco.MjModel, data: mujoco.MjData, substeps: int) -> None:
    """Let a Fetch task's object come to rest on the table at reset, the robot held still.

    ``mj_resetData`` moved the mocap to its model default: put it back on the gripper first,
    or the settling steps would drag the arm away. Afterwards the object's velocity is
    zeroed, so the first ``object_state`` is the object at rest and robot motion alone
    leaves it unchanged from step 0.
    """
    mujoco_utils.reset_mocap2body_xpos(model, data)
    mujoco.mj_step(model, data, nstep=substeps)
    data.qvel[model.joint("object0:joint").dofadr[0] :][:6] = 0.0
    mujoco.mj_forward(model, data)
