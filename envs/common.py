"""Helpers shared by every task of the suite: the extrinsic state and action checks."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import mujoco
import numpy as np
from gymnasium_robotics.utils import mujoco_utils, rotations

#: ``object_state`` width for each rotation representation (``object_rotation=``).
OBJECT_STATE_DIMS = {"euler": 12, "matrix": 15}
#: every task's default: continuous in the rotation, so a turn across +-pi (or through the
#: Euler singularity) is a small change of ``object_state``, never a jump of 2 pi
#: (``docs/results/screen_box.md``); ``"euler"`` is the Fetch observation's XYZ angles
DEFAULT_OBJECT_ROTATION = "matrix"


def check_rotation(rotation: str) -> str:
    """``rotation``, or a one-line error naming ``object_rotation`` and what it accepts."""
    if rotation not in OBJECT_STATE_DIMS:
        raise ValueError(f"object_rotation={rotation!r}: choose one of {', '.join(OBJECT_STATE_DIMS)}")
    return rotation


class BatchedTask(Protocol):
    """What a task class offers the batched backend (``empower_rl.batched``), each written
    against an explicit ``MjData`` so the gymnasium class and the backend share it:

    - ``model``, ``dt``, ``action_space``, ``observation_space``: as the gymnasium env has them;
    - ``make_reader()``: a callable ``(data, out)`` writing one readings row (its ``layout``);
    - ``reset_episode(data, rng)``: reset ``data`` drawing from ``rng`` as the gymnasium
      reset draws from ``np_random``; returns the episode's constants (rest height, goal);
    - ``step_physics(data, action)``: one control step of a clipped action;
    - ``batch_outputs(readings, episode)``: ``(observations, reward, info)`` for ``[N, width]``
      readings and ``[N, ...]`` episode constants, each a dict of ``[N, ...]`` arrays.
    """

    model: mujoco.MjModel
    dt: float

    def make_reader(self) -> Callable[[mujoco.MjData, np.ndarray], None]: ...

    def reset_episode(self, data: mujoco.MjData, rng: np.random.Generator) -> dict[str, np.ndarray]: ...

    def step_physics(self, data: mujoco.MjData, action: np.ndarray) -> None: ...

    def batch_outputs(self, readings: np.ndarray, episode: dict[str, np.ndarray]) -> tuple[dict, np.ndarray, dict]: ...


def steps_batched(env_class: type) -> bool:
    """Whether ``env_class`` has every method of :class:`BatchedTask` (the batched backend
    steps its task)."""
    methods = [k for k, v in vars(BatchedTask).items() if callable(v) and not k.startswith("_")]
    return all(callable(getattr(env_class, m, None)) for m in methods)


class Layout:
    """Named columns of a readings row: what a task reads from an ``MjData`` after a step,
    as one float64 row per env (``fields``: ``(name, width)`` pairs, in order)."""

    def __init__(self, fields: tuple[tuple[str, int], ...]):
        self.fields = fields
        self.slices: dict[str, slice] = {}
        start = 0
        for name, width in fields:
            self.slices[name] = slice(start, start + width)
            start += width
        self.width = start

    def col(self, r: np.ndarray, name: str) -> np.ndarray:
        """The ``name`` columns of readings ``r`` (``[..., width]``)."""
        return r[..., self.slices[name]]


#: the readings every object task has: the object site's position, rotation matrix
#: (row-major) and ``mj_objectVelocity`` ([angular, linear], world frame, per second)
OBJECT_FIELDS = (("object_pos", 3), ("object_mat", 9), ("object_vel6", 6))


def read_object(model: mujoco.MjModel, data: mujoco.MjData, site: int, out: np.ndarray, layout: Layout) -> None:
    """Write the :data:`OBJECT_FIELDS` of site ``site`` into the readings row ``out``."""
    s = layout.slices
    out[s["object_pos"]] = data.site_xpos[site]
    out[s["object_mat"]] = data.site_xmat[site]
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, out[s["object_vel6"]], 0)


def object_state_of(r: np.ndarray, layout: Layout, dt: float, rotation: str = DEFAULT_OBJECT_ROTATION) -> np.ndarray:
    """The paper's extrinsic state s^ex from readings ``r`` (``[..., width]``), ``[..., 15]``
    (``"matrix"``) or ``[..., 12]`` (``"euler"``); :func:`object_state` says what it holds."""
    mat = layout.col(r, "object_mat").reshape(*r.shape[:-1], 3, 3)
    if check_rotation(rotation) == "euler":
        rot = rotations.mat2euler(mat)
    else:
        rot = np.swapaxes(mat[..., :, :2], -1, -2).reshape(*r.shape[:-1], 6)
    vel = layout.col(r, "object_vel6")
    return np.concatenate([layout.col(r, "object_pos"), rot, vel[..., 3:] * dt, vel[..., :3] * dt], axis=-1)


_OBJECT = Layout(OBJECT_FIELDS)


def object_state(model: mujoco.MjModel, data: mujoco.MjData, site: str, dt: float,
                 rotation: str = DEFAULT_OBJECT_ROTATION) -> np.ndarray:
    """The paper's extrinsic state s^ex of one object, in the world frame.

    Layout (15,): position (3, m), the rotation as the first two columns of the rotation
    matrix (6, each column a unit vector; Zhou et al. 2019), linear velocity (3) and angular
    velocity (3), both multiplied by the control step ``dt`` as gymnasium-robotics does for
    Fetch (units m/step and rad/step, which keeps the entries on one scale). Unlike the
    Fetch observation, the velocity is the object's own, never relative to the gripper, so
    robot motion alone never changes it.

    The matrix columns are continuous in the rotation: a turn of θ moves each entry by at
    most θ. ``rotation="euler"`` (12,) carries the XYZ Euler angles instead, as the Fetch
    observation does (the paper's reading); they jump by 2π where an angle crosses ±π (a
    2e-6 rad turn is then an ICM error of 19.7) and are singular at ±90° pitch, where a cube
    resting on a side face has its Euler x and z jump by up to 0.17 rad from step to step
    (measured): a forward model reads both as motion.

    The tasks compute it from their readings rows (:func:`object_state_of`); this reads
    one ``MjData`` the same way.
    """
    r = np.empty(_OBJECT.width)
    read_object(model, data, model.site(site).id, r, _OBJECT)
    return object_state_of(r, _OBJECT, dt, rotation)


#: the info entries that are booleans; every other info entry is a float (both backends'
#: info specs read these two tables: empower_rl.envs for gymnasium, empower_rl.batched)
BOOL_INFO = frozenset({"grasp", "contact", "near", "contact_left", "contact_right"})
#: the info entries that are not scalars, with their shape per env (the others are scalars)
INFO_SHAPES = {"grip_pos": (3,)}  # the end effector's position, world frame (m)


def one_env_info(info: dict[str, np.ndarray]) -> dict[str, Any]:
    """Entry 0 of batched ``info`` arrays, as a gymnasium task's ``info``: numpy scalars (TorchRL's
    info reader reads ``.dtype``; arrays for the entries of INFO_SHAPES), except booleans, which are 0-d bool arrays: gymnasium's
    ``SyncVectorEnv`` stacks those into bool arrays, but ``np.bool_`` scalars into object
    arrays, whose missing entries after a partial reset (``None``) no tensor can hold."""
    return {k: np.asarray(v[0]) if v.dtype == np.bool_ else v[0] for k, v in info.items()}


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
