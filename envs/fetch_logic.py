"""The Fetch tasks as array functions of the simulator state: one definition for both backends.

Each Fetch task (box, cylinder, sphere lifting; pick-and-place) reads the same few numbers
from an ``MjData`` after a step: a :class:`Reader` writes them into one row of a float64
array (:data:`FETCH` names its columns). Everything a task returns, the 25-D observation,
``object_state``, the lift reward, contacts, tilt, success, is then computed from those rows
by vectorized functions, for one env (the gymnasium classes, a ``[1, R]`` array) or for N
(the batched backend, ``[N, R]``), so the two backends share one definition and agree to
the last bit. The physics writes (an action, a reset) are methods of the task classes
that take an ``MjData`` for the same reason; :class:`envs.common.BatchedTask` lists them.
"""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium_robotics.utils import rotations

from empower_rl.keys import EXTRINSIC_REWARD
from envs.common import DEFAULT_OBJECT_ROTATION, OBJECT_FIELDS, Layout, object_state_of, one_env_info, read_object, settle_fetch_object  # noqa: F401

#: a Fetch task's readings row; velocities are world-frame, per second
FETCH = Layout(
    (
        ("grip_pos", 3),  # site robot0:grip
        ("grip_velp", 3),  # its linear velocity (site Jacobian times qvel)
        *OBJECT_FIELDS,  # site object0: position, rotation matrix, mj_objectVelocity
        ("object_velp", 3),  # its linear velocity (site Jacobian times qvel)
        ("object_velr", 3),  # its angular velocity (site Jacobian times qvel)
        ("finger_qpos", 2),  # the two finger joints
        ("finger_qvel", 2),
        ("touching", 1),  # how many finger bodies touch the object (0, 1, 2)
    )
)
col = FETCH.col


class Reader:
    """Reads a Fetch model's readings row from an ``MjData``; the ids are found once."""

    layout = FETCH

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        robot = [j for j in range(model.njnt) if model.joint(j).name.startswith("robot")]
        fingers = robot[-2:]  # gymnasium-robotics takes the last two robot joints: the fingers
        self.grip = model.site("robot0:grip").id
        self.obj = model.site("object0").id
        self.finger_qpos = np.array([model.jnt_qposadr[j] for j in fingers])
        self.finger_dofs = np.array([model.jnt_dofadr[j] for j in fingers])
        finger_bodies = [model.body("robot0:r_gripper_finger_link").id, model.body("robot0:l_gripper_finger_link").id]
        self.is_finger_geom = np.isin(model.geom_bodyid, finger_bodies)
        self.obj_body = model.body("object0").id
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def __call__(self, data: mujoco.MjData, out: np.ndarray) -> None:
        """Write ``data``'s readings into ``out`` (a ``[R]`` float64 row). Not thread-safe:
        give each thread its own reader."""
        m, s = self.model, FETCH.slices
        jacp, jacr = self._jacp, self._jacr
        out[s["grip_pos"]] = data.site_xpos[self.grip]
        mujoco.mj_jacSite(m, data, jacp, None, self.grip)
        out[s["grip_velp"]] = jacp @ data.qvel
        read_object(m, data, self.obj, out, FETCH)
        mujoco.mj_jacSite(m, data, jacp, jacr, self.obj)
        out[s["object_velp"]] = jacp @ data.qvel
        out[s["object_velr"]] = jacr @ data.qvel
        out[s["finger_qpos"]] = data.qpos[self.finger_qpos]
        out[s["finger_qvel"]] = data.qvel[self.finger_dofs]
        out[s["touching"]] = touching(data, m.geom_bodyid, self.is_finger_geom, self.obj_body)


def touching(data: mujoco.MjData, geom_body: np.ndarray, is_finger_geom: np.ndarray, obj_body: int) -> int:
    """How many finger bodies are in contact with the object body (0, 1 or 2)."""
    if data.ncon == 0:
        return 0
    g = data.contact.geom  # [ncon, 2]
    bodies = geom_body[g]
    hit1 = is_finger_geom[g[:, 0]] & (bodies[:, 1] == obj_body)
    hit2 = is_finger_geom[g[:, 1]] & (bodies[:, 0] == obj_body)
    return len(set(bodies[hit1, 0].tolist()) | set(bodies[hit2, 1].tolist()))


def read(reader, data: mujoco.MjData) -> np.ndarray:
    """One env's readings as a ``[1, width]`` array (the gymnasium classes' batch of one)."""
    out = np.empty((1, reader.layout.width))
    reader(data, out[0])
    return out


# -- what the tasks compute from readings (all vectorized over the leading dims) -----------
def observation(r: np.ndarray, dt: float) -> np.ndarray:
    """Fetch's 25-D observation (gymnasium-robotics' layout), ``[..., 25]``: gripper position,
    object position, object minus gripper, finger positions, object XYZ Euler angles, object
    linear velocity relative to the gripper's, object angular velocity, gripper velocity and
    finger velocities, each velocity times ``dt`` (per control step)."""
    grip_pos, object_pos = col(r, "grip_pos"), col(r, "object_pos")
    grip_velp = col(r, "grip_velp") * dt
    object_rot = rotations.mat2euler(col(r, "object_mat").reshape(*r.shape[:-1], 3, 3))
    return np.concatenate(
        [
            grip_pos,
            object_pos,
            object_pos - grip_pos,
            col(r, "finger_qpos"),
            object_rot,
            col(r, "object_velp") * dt - grip_velp,
            col(r, "object_velr") * dt,
            grip_velp,
            col(r, "finger_qvel") * dt,
        ],
        axis=-1,
    )


def object_state(r: np.ndarray, dt: float, rotation: str = DEFAULT_OBJECT_ROTATION) -> np.ndarray:
    """The paper's extrinsic state s^ex of the object (:func:`envs.common.object_state`)."""
    return object_state_of(r, FETCH, dt, rotation)


def lift_reward(height, grip_distance, *, reward_scale: float, height_threshold: float, grasp_distance: float):
    """The paper's sparse lift reward: ``reward_scale * (h - height_threshold)``, clipped at 0,
    while the gripper centre is within ``grasp_distance`` of the object's centre; else 0."""
    height, grip_distance = np.asarray(height, dtype=np.float64), np.asarray(grip_distance, dtype=np.float64)
    return np.where(grip_distance < grasp_distance, np.maximum(0.0, reward_scale * (height - height_threshold)), 0.0)


def lift_info(r: np.ndarray, rest_height, *, reward_scale: float, height_threshold: float,
              grasp_distance: float) -> dict[str, np.ndarray]:
    """A lifting task's ``info`` entries from readings ``[..., R]`` and the object's resting
    centre height (``[...]``, m); see :class:`envs.fetch_lift.FetchLiftEnv` for their meaning."""
    obj, grip = col(r, "object_pos"), col(r, "grip_pos")
    height = obj[..., 2] - rest_height
    grip_distance = np.linalg.norm(grip - obj, axis=-1)
    reward = lift_reward(height, grip_distance, reward_scale=reward_scale,
                         height_threshold=height_threshold, grasp_distance=grasp_distance)
    n = col(r, "touching")[..., 0]
    return {
        "object_height": height.astype(np.float32),
        "grip_distance": grip_distance.astype(np.float32),
        "near": grip_distance < grasp_distance,
        "contact": n > 0,
        "grasp": n == 2,
        EXTRINSIC_REWARD: reward.astype(np.float32),
        "is_success": (reward > 0.0).astype(np.float32),
        "tilt": np.arccos(np.clip(col(r, "object_mat")[..., 8], -1.0, 1.0)).astype(np.float32),
        "grip_pos": grip.astype(np.float32),
    }


def goal_reward(achieved_goal, goal, distance_threshold: float) -> np.ndarray:
    """Pick-and-place's 0/1 reward: 1 within ``distance_threshold`` (inclusive) of the goal."""
    d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(goal), axis=-1)
    return (d <= distance_threshold).astype(np.float32)


def goal_success(achieved_goal, goal, distance_threshold: float) -> np.ndarray:
    """gymnasium-robotics' ``is_success``: strictly within ``distance_threshold`` of the goal."""
    d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(goal), axis=-1)
    return (d < distance_threshold).astype(np.float32)


def pick_place_info(r: np.ndarray, goal: np.ndarray, height_offset: float, distance_threshold: float) -> dict:
    """Pick-and-place's ``info`` entries from readings and the goals ``[..., 3]``."""
    return {
        "is_success": goal_success(col(r, "object_pos"), goal, distance_threshold),
        "object_height": (col(r, "object_pos")[..., 2] - height_offset).astype(np.float32),
        "contact": col(r, "touching")[..., 0] > 0,
        "grasp": col(r, "touching")[..., 0] == 2,
        "grip_pos": col(r, "grip_pos").astype(np.float32),
    }


# -- the physics writes shared by the Fetch tasks -------------------------------------------
def fetch_action(model: mujoco.MjModel, data: mujoco.MjData, action: np.ndarray, weld_body: int,
                 actuator_qposadr: np.ndarray, block_gripper: bool = False) -> None:
    """gymnasium-robotics' Fetch ``_set_action`` on one ``MjData``: the mocap moves to the
    welded gripper body plus ``0.05 * action[:3]`` (its quaternion gains ``[1, 0, 1, 0]``, as
    upstream does), and each finger's position servo targets its joint plus ``action[3]``.
    ``action`` is already clipped to [-1, 1]."""
    grip = 0.0 if block_gripper else action[3]
    data.mocap_pos[0] = data.xpos[weld_body] + action[:3] * 0.05
    data.mocap_quat[0] = data.xquat[weld_body] + np.array([1.0, 0.0, 1.0, 0.0])
    data.ctrl[:] = data.qpos[actuator_qposadr] + grip


def action_indices(model: mujoco.MjModel) -> tuple[int, np.ndarray]:
    """The body welded to the mocap and the qpos address of each (position) actuator."""
    weld = [i for i in range(model.neq) if model.eq_type[i] == mujoco.mjtEq.mjEQ_WELD]
    (eq,) = weld
    a, b = model.eq_obj1id[eq], model.eq_obj2id[eq]
    body = b if model.body_mocapid[a] != -1 else a
    if not np.all(model.actuator_biastype != 0):
        raise ValueError("fetch_action expects position actuators on the fingers")
    return int(body), model.jnt_qposadr[model.actuator_trnid[:, 0]].copy()


def sample_object_xy(rng: np.random.Generator, gripper_xy: np.ndarray, obj_range: float) -> np.ndarray:
    """gymnasium-robotics' object start: uniform in a square of half-width ``obj_range``
    around the gripper, redrawn while it is within 0.1 m of it."""
    xy = gripper_xy
    while np.linalg.norm(xy - gripper_xy) < 0.1:
        xy = gripper_xy + rng.uniform(-obj_range, obj_range, size=2)
    return xy


class FetchTaskMixin:
    """The physics and readings of a Fetch task, written against an explicit ``MjData``.

    List it before gymnasium-robotics' ``MujocoFetchEnv`` subclass. The gymnasium class
    calls these methods on its own ``self.data`` and ``self.np_random``; the batched backend
    (:mod:`envs.batched`) calls the same methods on each of its ``MjData`` with that env's
    generator, so a reset, an action and a reading have one definition.
    """

    settle_substeps: int = 20
    _reader: Reader | None = None
    _action_index: tuple[int, np.ndarray] | None = None

    @property
    def reader(self) -> Reader:
        if self._reader is None:
            self._reader = self.make_reader()
        return self._reader

    def make_reader(self) -> Reader:
        """A new reader of this task's readings rows (one per thread: it has buffers)."""
        return Reader(self.model)

    def reset_physics(self, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """gymnasium-robotics' Fetch ``_reset_sim`` on ``data``, then let the object settle
        on the table (:func:`envs.common.settle_fetch_object`)."""
        m = self.model
        mujoco.mj_resetData(m, data)
        data.time = self.initial_time
        data.qpos[:] = self.initial_qpos
        data.qvel[:] = self.initial_qvel
        if m.na != 0:
            data.act[:] = None
        xy = sample_object_xy(rng, self.initial_gripper_xpos[:2], self.obj_range)
        adr = m.joint("object0:joint").qposadr[0]
        data.qpos[adr : adr + 2] = xy
        mujoco.mj_forward(m, data)
        settle_fetch_object(m, data, self.settle_substeps)

    def sample_goal(self, rng: np.random.Generator) -> np.ndarray:
        """gymnasium-robotics' Fetch ``_sample_goal`` (with an object) drawing from ``rng``."""
        goal = self.initial_gripper_xpos[:3] + rng.uniform(-self.target_range, self.target_range, size=3)
        goal += self.target_offset
        goal[2] = self.height_offset
        if self.target_in_the_air and rng.uniform() < 0.5:
            goal[2] += rng.uniform(0, 0.45)
        return goal.copy()

    def apply_action(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write a clipped 4-D action into ``data`` (:func:`fetch_action`)."""
        if self._action_index is None:
            self._action_index = action_indices(self.model)
        fetch_action(self.model, data, action, *self._action_index, block_gripper=self.block_gripper)

    def step_physics(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """One control step of ``data``: the action, then ``n_substeps`` physics steps."""
        if self.block_gripper:
            raise NotImplementedError("step_physics: block_gripper tasks are not part of the suite")
        self.apply_action(data, action)
        mujoco.mj_step(self.model, data, nstep=self.n_substeps)

    # -- the gymnasium class's hooks, through the same methods ------------------------------
    def _reset_sim(self) -> bool:
        self.reset_physics(self.data, self.np_random)
        return True

    def _sample_goal(self) -> np.ndarray:
        return self.sample_goal(self.np_random)

    def _set_action(self, action: np.ndarray) -> None:
        self.apply_action(self.data, action)

    def readings(self) -> np.ndarray:
        """This env's readings, ``[1, R]``."""
        return read(self.reader, self.data)

    def generate_mujoco_observations(self):
        """gymnasium-robotics' observation pieces, from the readings (tests compare them)."""
        r, dt = self.readings()[0], self.n_substeps * self.model.opt.timestep
        obs = observation(r, dt)
        return tuple(obs[s] for s in (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 11), slice(11, 14),
                                      slice(14, 17), slice(17, 20), slice(20, 23), slice(23, 25)))
