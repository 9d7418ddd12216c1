"""PR2 lifting a box: the paper's Figure 2(d) task in MuJoCo, ``EmpowerRL/PR2Box-v0``.

The paper ran this task in Gazebo; this is its MuJoCo counterpart. The scene (floor, table
with its top at 0.635 m, a 0.06 m cube of 0.3 kg drawn at reset from a 0.12 m square in front
of the right shoulder) is ``envs/assets/pr2_box.xml``; the PR2 (its fixed base and torso,
head, right arm) and its two-finger gripper are the models that the PyPI
package ``robosuite-models`` installs (``assets/robots/pr2/robot.xml``,
``assets/grippers/pr2_gripper.xml``), attached at load time with :class:`mujoco.MjSpec`
(no third-party model file is copied here). Changes to those models, and why:

- the left arm is removed and the head made rigid: the task uses one arm;
- the torso is raised 0.2 m (of the PR2's 0.31 m lift; the model ships it at the bottom);
- the fingers' damping and friction are lowered and the fingertips coupled to the fingers
  (an equality constraint standing in for the PR2's linkage);
- the model's torque motors are replaced by joint position servos (``kp`` per joint,
  critically damped) and the robot's bodies are gravity-compensated, so that an action is
  a joint displacement, as the 4-D Fetch action is a gripper displacement;
- the robot's geoms collide with the world (table, box) but not with each other, which
  stands in for the exclusion list of the original and keeps the step cheap.

Action (8,), each in [-1, 1]: displacement of the 7 right-arm joints (shoulder pan, shoulder
lift, upper-arm roll, elbow flex, forearm roll, wrist flex, wrist roll) by
``joint_step * a[:7]`` rad from where they are, and the gripper's four finger joints by
``finger_step * a[7]`` rad (positive opens; the tip joints are coupled to the proximal
ones, as the PR2's linkage does, so the fingertips stay parallel).

Observation (37,), the paper's "poses and velocities of all joints and the object" (the
paper's Gazebo state was 38-D): arm joint positions [0:7] (rad) and velocities [7:14], the
four finger joint positions [14:18] and velocities [18:22], then the object's
``object_state`` [22:37] (:func:`envs.common.object_state`; [22:34] with
``object_rotation="euler"``). Velocities are multiplied by
the control step ``dt`` (rad/step), as gymnasium-robotics does for Fetch.

Reward (paper, "Extrinsic Task Rewards"): ``r = 500 (h - 0.012)`` while both fingers touch
the box and it is at least 0.012 m above its resting height on the table, else 0.

``info`` (numpy scalars): ``object_height`` (h, m), ``grip_distance`` (m), ``contact_left``,
``contact_right``, ``contact`` (either finger touches the box), ``grasp`` (both do),
``extrinsic_reward``, ``is_success`` (1.0 while the reward is positive); and ``grip_pos`` (3,),
the gripper centre in the world frame (m).
"""

from __future__ import annotations

import importlib.util
import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from empower_rl.keys import EXTRINSIC_REWARD, OBJECT_STATE, OBSERVATION
from envs.common import (
    OBJECT_FIELDS,
    DEFAULT_OBJECT_ROTATION,
    OBJECT_STATE_DIMS,
    Layout,
    check_action,
    check_rotation,
    object_state_of,
    one_env_info,
    read_object,
)

#: The scene around the robot, written for this task.
SCENE_XML_PATH = os.path.join(os.path.dirname(__file__), "assets", "pr2_box.xml")

ARM_JOINTS = (
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
)
#: Position-servo stiffness per arm joint (N m / rad): the shoulder carries the arm.
ARM_KP = (3000.0, 3000.0, 1500.0, 1500.0, 500.0, 500.0, 300.0)
FINGER_JOINTS = (
    "gripper_l_finger_joint",
    "gripper_l_finger_tip_joint",
    "gripper_r_finger_joint",
    "gripper_r_finger_tip_joint",
)
FINGER_OPEN = 0.548  # rad, the finger joints' upper limit
LEFT_FINGER_BODIES = ("gripper_l_finger_link", "gripper_l_finger_tip_link")
RIGHT_FINGER_BODIES = ("gripper_r_finger_link", "gripper_r_finger_tip_link")
ROBOT_PREFIX = "robot0:"
GRIPPER_PREFIX = "gripper0_"
#: The point between the fingertips, in the palm's frame (fingers point along +x).
GRIP_SITE_POS = (0.175, 0.0, 0.0)
#: Top-down grasp: gripper x (palm to fingertips) points down, fingers close along world y
#: (gripper y = -world y, the sign that the rolled-over arm of the home pose reaches).
GRIP_DOWN = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])
TORSO_LIFT = 0.2  # m, of the PR2 torso's 0-0.31 m range
TABLE_TOP_Z = 0.635
BOX_EDGE = 0.06
#: Height (m) of the box centre where a reset places it, before it settles on the table.
BOX_DROP_Z = TABLE_TOP_Z + BOX_EDGE / 2
#: Centre of the square that the box's reset position is drawn from (in front of the right
#: shoulder), and the gripper's start above it.
OBJECT_CENTRE = np.array([0.67, -0.19])
HOME_GRIP_POS = np.array([0.64, -0.19, TABLE_TOP_Z + BOX_EDGE / 2 + 0.12])
#: A 3/4 view of robot, table and box, close to the paper's Figure 2(d).
CAMERA_CONFIG = {
    "distance": 2.3,
    "azimuth": 150.0,
    "elevation": -22.0,
    "lookat": np.array([0.4, -0.15, 0.8]),
}


#: the PR2 task's readings row (envs.common.Layout); velocities per second
PR2 = Layout(
    (
        ("arm_qpos", 7),
        ("arm_qvel", 7),
        ("finger_qpos", 4),
        ("finger_qvel", 4),
        *OBJECT_FIELDS,  # site object0: position, rotation matrix, mj_objectVelocity
        ("grip_pos", 3),  # the site between the fingertips
        ("contact_left", 1),  # 1.0 while the left finger touches the box
        ("contact_right", 1),
    )
)


class PR2Reader:
    """Reads the PR2 task's readings row from an ``MjData`` (indices of the task ``env``)."""

    layout = PR2

    def __init__(self, env: PR2BoxEnv):
        self.env = env
        self.obj_site = env.model.site("object0").id

    def __call__(self, data: mujoco.MjData, out: np.ndarray) -> None:
        e, s = self.env, PR2.slices
        out[s["arm_qpos"]] = data.qpos[e.arm_qpos]
        out[s["arm_qvel"]] = data.qvel[e.arm_dofs]
        out[s["finger_qpos"]] = data.qpos[e.finger_qpos]
        out[s["finger_qvel"]] = data.qvel[e.finger_dofs]
        read_object(e.model, data, self.obj_site, out, PR2)
        out[s["grip_pos"]] = data.site_xpos[e.grip_site]
        out[s["contact_left"]], out[s["contact_right"]] = e.finger_contacts(data)


def pr2_reward(height, grasp, *, reward_scale: float, height_threshold: float) -> np.ndarray:
    """The paper's PR2 reward: ``reward_scale * (h - height_threshold)`` while both fingers
    touch the box (``grasp``) and it is at least ``height_threshold`` up; else 0."""
    height, grasp = np.asarray(height, dtype=np.float64), np.asarray(grasp, dtype=bool)
    return np.where(grasp & (height >= height_threshold), reward_scale * (height - height_threshold), 0.0)


def pr2_outputs(r: np.ndarray, rest_height, dt: float, *, reward_scale: float, height_threshold: float,
                rotation: str = DEFAULT_OBJECT_ROTATION):
    """Observations, reward and ``info`` of the PR2 task for readings ``[..., width]``."""
    obj = object_state_of(r, PR2, dt, rotation)
    obs = np.concatenate([PR2.col(r, "arm_qpos"), PR2.col(r, "arm_qvel") * dt, PR2.col(r, "finger_qpos"),
                          PR2.col(r, "finger_qvel") * dt, obj], axis=-1)
    height = PR2.col(r, "object_pos")[..., 2] - rest_height
    left, right = PR2.col(r, "contact_left")[..., 0] > 0, PR2.col(r, "contact_right")[..., 0] > 0
    grasp = left & right
    reward = pr2_reward(height, grasp, reward_scale=reward_scale, height_threshold=height_threshold)
    grip_distance = np.linalg.norm(PR2.col(r, "grip_pos") - PR2.col(r, "object_pos"), axis=-1)
    info = {
        "object_height": height.astype(np.float32),
        "grip_distance": grip_distance.astype(np.float32),
        "contact_left": left,
        "contact_right": right,
        "contact": left | right,
        "grasp": grasp,
        EXTRINSIC_REWARD: reward.astype(np.float32),
        "is_success": (reward > 0.0).astype(np.float32),
        "grip_pos": PR2.col(r, "grip_pos").astype(np.float32),
    }
    return {OBSERVATION: obs, OBJECT_STATE: obj}, reward, info


def robosuite_models_dir() -> str:
    """The installed ``robosuite_models`` package folder (found without importing it,
    because its ``__init__`` imports robosuite)."""
    spec = importlib.util.find_spec("robosuite_models")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"{PR2BoxEnv.TASK_ID}: needs the PR2 model of the package robosuite-models; pip install robosuite-models")
    return list(spec.submodule_search_locations)[0]


def build_model(finger_kp: float = 1000.0, finger_torque: float = 4.0) -> mujoco.MjModel:
    """Compile the scene with the robosuite-models PR2 arm and gripper attached.

    ``finger_torque`` (N m) caps each finger servo: about 40 N of squeeze at the tips,
    plenty for the 0.3 kg box, gentle enough not to crush it out of the grasp.
    """
    root = robosuite_models_dir()
    robot = mujoco.MjSpec.from_file(os.path.join(root, "assets", "robots", "pr2", "robot.xml"))
    gripper = mujoco.MjSpec.from_file(os.path.join(root, "assets", "grippers", "pr2_gripper.xml"))
    scene = mujoco.MjSpec.from_file(SCENE_XML_PATH)

    for actuator in list(robot.actuators):  # torque motors: replaced by servos below
        robot.delete(actuator)
    for exclude in list(robot.excludes):  # robot-robot contacts are off altogether below
        robot.delete(exclude)
    robot.delete(robot.body("left_arm"))
    # The model's torso sits at the bottom of the PR2's 0.31 m lift; raise it as a PR2 does
    # for table work, or the arm (shoulder lift capped at 30 degrees up) cannot reach
    # down onto the table and back up in one elbow configuration.
    robot.body("torso_lift_link").pos[2] += TORSO_LIFT
    for joint in ("head_pan_joint", "head_tilt_joint"):
        robot.delete(robot.joint(joint))
    for sensor in list(gripper.sensors):
        gripper.delete(sensor)
    for site in list(gripper.sites):  # robosuite's markers (one is a 20 m cylinder)
        gripper.delete(site)
    for actuator in list(gripper.actuators):
        if "tip" in actuator.name:
            gripper.delete(actuator)  # the tips follow through the coupling below
        else:
            actuator.forcerange = np.array([-finger_torque, finger_torque])
            actuator.gainprm[0] = finger_kp
            actuator.biasprm[1] = -finger_kp
    for joint in gripper.joints:
        # robosuite's finger damping (30 N m s/rad on links of 1e-5 kg m^2) stalls the
        # fingers and lets no coupling move the tips; these keep them quick and stable.
        joint.damping = 0.1 if "tip" in joint.name else 2.0
        joint.frictionloss = 0.0
        joint.stiffness = 0.0
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE  # its file does not turn limits on
    # The PR2's finger linkage keeps each fingertip parallel to the palm: tip angle equals
    # the finger angle. Driven on their own, the tips curl in once the fingers meet the
    # box and squeeze it out upwards.
    for side in ("l", "r"):
        gripper.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT,
            name1=f"gripper_{side}_finger_tip_joint",
            name2=f"gripper_{side}_finger_joint",
            data=np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]),
            solref=np.array([0.005, 1.0]),
        )
    gripper.body("gripper_palm_link").add_site(
        name="grip", pos=GRIP_SITE_POS, size=[0.008, 0, 0], rgba=[0, 0, 1, 0], group=3
    )
    robot.body("right_hand").add_frame().attach_body(gripper.body("right_gripper"), GRIPPER_PREFIX, "")
    scene.worldbody.add_frame().attach_body(robot.body("base"), ROBOT_PREFIX, "")

    for body in scene.bodies:
        if body.name.startswith(ROBOT_PREFIX):
            body.gravcomp = 1.0  # servo targets are then reached without sagging
    for geom in scene.geoms:
        if geom.name.startswith(ROBOT_PREFIX) and geom.contype:
            # contype 2 / conaffinity 1: touches the world (contype 1), never the robot.
            geom.contype, geom.conaffinity = 2, 1
    for joint, kp in zip(ARM_JOINTS, ARM_KP):
        name = ROBOT_PREFIX + joint
        act = scene.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, dampratio=1.0, inheritrange=True)
    return scene.compile()


def ik_step(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    site: int,
    dofs: np.ndarray,
    target_pos: np.ndarray,
    target_mat: np.ndarray,
    *,
    damping: float = 1e-2,
    max_pos_step: float = 0.03,
) -> np.ndarray:
    """One damped-least-squares step of joint displacement moving ``site`` to a pose.

    Needs ``data`` with kinematics computed (``mj_forward`` or ``mj_kinematics`` +
    ``mj_comPos``). Returns the displacement of the dofs ``dofs`` (rad).
    """
    pos = data.site_xpos[site]
    mat = data.site_xmat[site].reshape(3, 3)
    err_pos = target_pos - pos
    norm = np.linalg.norm(err_pos)
    if norm > max_pos_step:
        err_pos *= max_pos_step / norm
    # Rotation error as 0.5 * sum of axis cross products: small-angle axis-angle vector.
    err_rot = 0.5 * sum(np.cross(mat[:, i], target_mat[:, i]) for i in range(3))
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, site)
    jac = np.vstack([jacp[:, dofs], 0.3 * jacr[:, dofs]])
    err = np.concatenate([err_pos, 0.3 * err_rot])
    return jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), err)


class PR2BoxEnv(gym.Env):
    """PR2 right arm and gripper lifting a 0.06 m cube from a table; reward 500 (h - 0.012)."""

    TASK_ID = "EmpowerRL/PR2Box-v0"
    MAX_EPISODE_STEPS = 100
    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 25}

    def __init__(
        self,
        *,
        reward_scale: float = 500.0,
        height_threshold: float = 0.012,
        joint_step: float = 0.05,
        finger_step: float = 0.1,
        obj_range: float = 0.06,
        n_substeps: int = 20,
        settle_substeps: int = 50,
        object_rotation: str = DEFAULT_OBJECT_ROTATION,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ):
        """Build the task.

        Args:
            reward_scale: the paper's reward slope (500).
            height_threshold: lift above rest (m) from which the reward is given (0.012).
            joint_step: arm joint displacement (rad) of a full action.
            finger_step: finger joint displacement (rad) of a full gripper action.
            obj_range: half-width (m) of the square the box's reset position is drawn from.
            n_substeps: physics steps (0.002 s) per control step (dt = 0.04 s, as Fetch).
            settle_substeps: physics steps at reset so the box rests on the table.
            object_rotation: how ``object_state`` carries the box's rotation, ``"matrix"``
                (15-D) or ``"euler"`` (12-D); see :func:`envs.common.object_state`.
            render_mode: ``None``, ``"rgb_array"`` (offscreen), ``"depth_array"`` or ``"human"``.
            width, height: rendered frame size.
        """
        self.reward_scale = reward_scale
        self.height_threshold = height_threshold
        self.joint_step = joint_step
        self.finger_step = finger_step
        self.obj_range = obj_range
        self.n_substeps = n_substeps
        self.settle_substeps = settle_substeps
        self.object_rotation = check_rotation(object_rotation)
        self.render_mode = render_mode

        self.model = build_model()
        self.model.vis.global_.offwidth = max(width, self.model.vis.global_.offwidth)
        self.model.vis.global_.offheight = max(height, self.model.vis.global_.offheight)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.arm_qpos = np.array([m.joint(ROBOT_PREFIX + j).qposadr[0] for j in ARM_JOINTS])
        self.arm_dofs = np.array([m.joint(ROBOT_PREFIX + j).dofadr[0] for j in ARM_JOINTS])
        finger_names = [ROBOT_PREFIX + GRIPPER_PREFIX + j for j in FINGER_JOINTS]
        self.finger_qpos = np.array([m.joint(j).qposadr[0] for j in finger_names])
        self.finger_dofs = np.array([m.joint(j).dofadr[0] for j in finger_names])
        self.arm_act = np.array([m.actuator(ROBOT_PREFIX + j).id for j in ARM_JOINTS])
        self.finger_act = np.array(  # the two proximal joints; the tips are coupled to them
            [m.actuator(ROBOT_PREFIX + GRIPPER_PREFIX + j.replace("joint", "actuator")).id for j in FINGER_JOINTS[::2]]
        )
        self.grip_site = m.site(ROBOT_PREFIX + GRIPPER_PREFIX + "grip").id
        self.object_qpos = m.joint("object0:joint").qposadr[0]
        self.object_dof = m.joint("object0:joint").dofadr[0]
        self.object_body = m.body("object0").id
        # Per-body masks of each finger, so the per-step contact test is two array look-ups.
        self._left_finger = np.zeros(m.nbody, dtype=bool)
        self._right_finger = np.zeros(m.nbody, dtype=bool)
        for mask, names in ((self._left_finger, LEFT_FINGER_BODIES), (self._right_finger, RIGHT_FINGER_BODIES)):
            mask[[m.body(ROBOT_PREFIX + GRIPPER_PREFIX + b).id for b in names]] = True
        self._reader: PR2Reader | None = None
        self.home_qpos = self._solve_home()
        self.rest_height = BOX_DROP_Z

        self.action_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        obs = self._observe()
        self.observation_space = spaces.Dict(
            {
                OBSERVATION: spaces.Box(-np.inf, np.inf, obs[OBSERVATION].shape, np.float64),
                OBJECT_STATE: spaces.Box(-np.inf, np.inf, (OBJECT_STATE_DIMS[self.object_rotation],), np.float64),
            }
        )
        self._renderer = None
        self._width, self._height = width, height

    @property
    def dt(self) -> float:
        """Control step, s."""
        return self.model.opt.timestep * self.n_substeps

    # -- reset ----------------------------------------------------------------------------
    def _solve_home(self) -> np.ndarray:
        """Arm joint angles with the gripper above the table, pointing down, by IK."""
        data = mujoco.MjData(self.model)
        q = data.qpos
        # Upper arm raised and rolled half a turn, so the elbow and wrist bend downwards.
        q[self.arm_qpos] = [0.0, -0.45, -np.pi, -1.15, 0.0, -0.87, 0.0]
        lo, hi = self.model.jnt_range[[self.model.dof_jntid[d] for d in self.arm_dofs]].T
        for _ in range(300):
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_comPos(self.model, data)
            dq = ik_step(self.model, data, self.grip_site, self.arm_dofs, HOME_GRIP_POS, GRIP_DOWN)
            q[self.arm_qpos] = np.clip(q[self.arm_qpos] + dq, lo, hi)
        return q[self.arm_qpos].copy()

    # -- the batched-task methods (envs.common.BatchedTask), on an explicit MjData --------
    def make_reader(self) -> PR2Reader:
        """A new reader of this task's readings rows."""
        return PR2Reader(self)

    def reset_episode(self, data: mujoco.MjData, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Reset ``data`` (the box drawn from ``rng``); the constant is its resting height."""
        mujoco.mj_resetData(self.model, data)
        data.qpos[self.arm_qpos] = self.home_qpos
        data.qpos[self.finger_qpos] = FINGER_OPEN
        data.ctrl[self.arm_act] = self.home_qpos
        data.ctrl[self.finger_act] = FINGER_OPEN
        xy = OBJECT_CENTRE + rng.uniform(-self.obj_range, self.obj_range, size=2)
        # Placed at a constant height, never at the last episode's settled one
        # (``rest_height``): a reset with a seed must not depend on the env's history.
        data.qpos[self.object_qpos : self.object_qpos + 7] = [*xy, BOX_DROP_Z, 1.0, 0.0, 0.0, 0.0]
        # Let contacts settle, then zero the box's residual velocity, so the first
        # object_state is the box at rest and robot motion alone leaves it unchanged.
        mujoco.mj_step(self.model, data, nstep=self.settle_substeps)
        data.qvel[self.object_dof : self.object_dof + 6] = 0.0
        mujoco.mj_forward(self.model, data)
        return {"rest_height": np.asarray(data.site("object0").xpos[2])}

    def step_physics(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """One control step of a clipped action: joint targets displaced from where the joints
        are (not from the last target, so a blocked joint never winds up)."""
        data.ctrl[self.arm_act] = data.qpos[self.arm_qpos] + self.joint_step * action[:7]
        data.ctrl[self.finger_act] = data.qpos[self.finger_qpos[[0, 2]]] + self.finger_step * action[7]
        lo, hi = self.model.actuator_ctrlrange.T
        np.clip(data.ctrl, lo, hi, out=data.ctrl)
        mujoco.mj_step(self.model, data, nstep=self.n_substeps)

    def batch_outputs(self, r: np.ndarray, episode: dict[str, np.ndarray]):
        """Observations, reward and ``info`` for readings ``[N, width]`` (:func:`pr2_outputs`)."""
        return pr2_outputs(r, episode["rest_height"], self.dt, reward_scale=self.reward_scale,
                           height_threshold=self.height_threshold, rotation=self.object_rotation)

    # -- gymnasium API: the same methods on this env's MjData -------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.rest_height = float(self.reset_episode(self.data, self.np_random)["rest_height"])
        if self.render_mode == "human":
            self.render()
        obs, _, info = self._outputs()
        return obs, info

    def step(self, action: np.ndarray):
        action = check_action(self.TASK_ID, action, self.action_space.shape)
        self.step_physics(self.data, np.clip(action, -1.0, 1.0))
        if self.render_mode == "human":
            self.render()
        obs, reward, info = self._outputs()
        return obs, float(reward), False, False, info

    def _outputs(self):
        """``batch_outputs`` for this env alone, as one env's values: numpy scalars (TorchRL's
        info reader reads ``.dtype``), booleans as 0-d bool arrays (envs.common.one_env_info)."""
        if self._reader is None:
            self._reader = self.make_reader()
        r = np.empty((1, PR2.width))
        self._reader(self.data, r[0])
        obs, reward, info = self.batch_outputs(r, {"rest_height": np.array([self.rest_height])})
        return {k: v[0] for k, v in obs.items()}, reward[0], one_env_info(info)

    def _observe(self) -> dict[str, np.ndarray]:
        return self._outputs()[0]

    def lift_reward(self, height: float, grasp: bool) -> float:
        """The paper's PR2 reward for a lift ``height`` (m) and a two-finger contact flag."""
        return float(pr2_reward(height, grasp, reward_scale=self.reward_scale, height_threshold=self.height_threshold))

    def finger_contacts(self, data: mujoco.MjData | None = None) -> tuple[bool, bool]:
        """Whether the left and the right finger touch the box (in ``data``, or this env's)."""
        con = (self.data if data is None else data).contact
        bodies = self.model.geom_bodyid
        b1, b2 = bodies[con.geom1], bodies[con.geom2]
        other = np.concatenate([b2[b1 == self.object_body], b1[b2 == self.object_body]])
        return bool(self._left_finger[other].any()), bool(self._right_finger[other].any())

    def _diagnostics(self) -> dict[str, Any]:
        return self._outputs()[2]

    # -- rendering ------------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn(f"{self.TASK_ID}: render() without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model, self.data, CAMERA_CONFIG, width=self._width, height=self._height
            )
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
