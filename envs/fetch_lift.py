"""Fetch object lifting, the base of the paper's Fetch box, cylinder and sphere tasks.

The paper ("Experiment Details", "Extrinsic Task Rewards") lifts one object from the table
with the Fetch robot of OpenAI Gym. This base class keeps gymnasium-robotics' Fetch robot,
table, 4-D action (gripper displacement x, y, z and finger command, each in [-1, 1]) and
25-D observation layout (gripper position first, then object position, ...; see
``MujocoFetchPickAndPlaceEnv``), and changes:

- the object: the scene is the installed ``fetch/pick_and_place.xml`` of gymnasium-robotics,
  loaded at run time with :class:`mujoco.MjSpec` (no model file is copied here), whose
  object geom is replaced by the task's shape and whose goal site is removed (no goal);
- the reward, the paper's sparse lift reward: while the gripper centre (site
  ``robot0:grip``) is less than ``grasp_distance`` from the object centre,
  ``r = reward_scale * (h - height_threshold)`` clipped at 0 (never negative), with ``h`` the
  object's lift above its resting height; 0 otherwise;
- the observation dict is ``{"observation": (25,), "object_state": (15,)}``: no goal keys,
  as lifting is not goal-conditioned; ``object_state`` is the paper's extrinsic state s^ex
  (:func:`envs.common.object_state`);
- ``info`` carries ``object_height`` (h, m), ``grip_distance`` (m), ``near`` (the reward's
  distance condition), ``contact`` (a finger touches the object), ``grasp`` (both do),
  ``extrinsic_reward``, ``is_success`` (1.0 while the reward is positive) and ``tilt``
  (rad, the angle between the object's own z axis and the world's: a standing cylinder that
  was knocked over reads about pi/2), as numpy scalars (booleans as 0-d bool arrays), and
  ``grip_pos`` (3,), the gripper centre in the world frame (m);
- resets let the object settle on the table (``settle_substeps`` physics steps with the
  robot held still) so that ``object_state`` after reset is already at rest.
"""

from __future__ import annotations

import os
from typing import Any, ClassVar

import gymnasium as gym
import gymnasium_robotics
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium_robotics.envs.fetch.fetch_env import MujocoFetchEnv

from empower_rl.keys import EXTRINSIC_REWARD, OBJECT_STATE, OBSERVATION
from envs import fetch_logic
from envs.common import DEFAULT_OBJECT_ROTATION, OBJECT_STATE_DIMS, check_action, check_rotation
from envs.fetch_logic import FetchTaskMixin

#: The Fetch scene that gymnasium-robotics installs; its object is edited at load time.
MODEL_XML_PATH = os.path.join(
    os.path.dirname(gymnasium_robotics.__file__), "envs", "assets", "fetch", "pick_and_place.xml"
)
#: Height of the table top of that scene, m.
TABLE_TOP_Z = 0.4
#: A 3/4 view of robot, table and object, close to the paper's Figure 2.
CAMERA_CONFIG = {
    "distance": 1.9,
    "azimuth": 150.0,
    "elevation": -22.0,
    "lookat": np.array([1.15, 0.75, 0.62]),
}


class FetchLiftEnv(FetchTaskMixin, MujocoFetchEnv):
    """Fetch lifting one object from the table, with the paper's sparse lift reward.

    Subclasses name the task (``TASK_ID``, ``MAX_EPISODE_STEPS``: what envs/registry.py
    registers) and the object (``OBJECT_TYPE``, ``OBJECT_SIZE`` in MuJoCo's geom size
    convention, ``REST_HALF_HEIGHT``: the object centre's height above the table when it
    rests) and the reward defaults.
    """

    TASK_ID: ClassVar[str]
    MAX_EPISODE_STEPS: ClassVar[int]
    OBJECT_TYPE: mujoco.mjtGeom = mujoco.mjtGeom.mjGEOM_BOX
    OBJECT_SIZE: tuple[float, float, float] = (0.025, 0.025, 0.025)
    REST_HALF_HEIGHT: float = 0.025

    def __init__(
        self,
        *,
        reward_scale: float,
        height_threshold: float = 0.01,
        grasp_distance: float = 0.01,
        object_mass: float = 2.0,
        obj_range: float = 0.15,
        settle_substeps: int = 20,
        impratio: float = 10.0,
        object_rotation: str = DEFAULT_OBJECT_ROTATION,
        **kwargs: Any,
    ):
        """Build the task.

        Args:
            reward_scale: the paper's reward slope (50 for box and sphere, 500 for cylinder).
            height_threshold: lift above rest (m) where the reward starts (paper: 0.01).
            grasp_distance: gripper-centre-to-object-centre distance (m) under which the
                reward is given (paper: 0.01).
            object_mass: kg; 2 as in FetchPickAndPlace.
            obj_range: half-width (m) of the square the object's reset position is drawn
                from, around the gripper's start, as FetchPickAndPlace does.
            settle_substeps: physics steps run at reset so the object rests on the table.
            impratio: MuJoCo's ratio of frictional to normal constraint impedance (``opt.impratio``).
                10 (the default here since the first version) stills the standing cylinder's
                last 1e-4 rad/step of rocking, but grasps creep in the fingers 3.5 times as
                much as with gymnasium-robotics' 1 (measured: a scripted 0.15 m lift and hold of the
                box, the gripper-to-box distance over steps 30-49 of the episode grows
                0.0026 -> 0.0045 m at 10, 0.0015 -> 0.0021 m at 1; issue 26, the reward's
                0.01 m centre condition; docs/envs.md).
            object_rotation: how ``object_state`` carries the object's rotation: ``"matrix"``
                (two columns of the rotation matrix, 15-D, continuous) or ``"euler"`` (the
                Fetch observation's XYZ angles, 12-D, the paper's reading; they jump at ±π
                and at ±90° pitch; see :func:`envs.common.object_state`).
            **kwargs: ``render_mode``, ``width``, ``height`` of gymnasium-robotics.
        """
        self.reward_scale = reward_scale
        self.height_threshold = height_threshold
        self.grasp_distance = grasp_distance
        self.object_mass = object_mass
        self.settle_substeps = settle_substeps
        if not impratio > 0:
            raise ValueError(f"impratio: must be > 0 (MuJoCo's opt.impratio; 1 is gymnasium-robotics'), got {impratio!r}")
        self.impratio = float(impratio)
        self.object_rotation = check_rotation(object_rotation)
        initial_qpos = {
            "robot0:slide0": 0.405,
            "robot0:slide1": 0.48,
            "robot0:slide2": 0.0,
            "object0:joint": [1.25, 0.53, TABLE_TOP_Z + self.REST_HALF_HEIGHT, 1.0, 0.0, 0.0, 0.0],
        }
        kwargs.setdefault("default_camera_config", CAMERA_CONFIG)
        super().__init__(
            model_path=MODEL_XML_PATH,
            has_object=True,
            block_gripper=False,
            n_substeps=20,
            gripper_extra_height=0.2,
            target_in_the_air=False,
            target_offset=0.0,
            obj_range=obj_range,
            target_range=0.0,
            distance_threshold=0.0,
            initial_qpos=initial_qpos,
            reward_type="sparse",
            **kwargs,
        )
        obs = self._observe()
        self.observation_space = spaces.Dict(
            {
                OBSERVATION: spaces.Box(-np.inf, np.inf, obs[OBSERVATION].shape, np.float64),
                OBJECT_STATE: spaces.Box(-np.inf, np.inf, (OBJECT_STATE_DIMS[object_rotation],), np.float64),
            }
        )

    # -- model --------------------------------------------------------------------------
    def _initialize_simulation(self) -> None:
        # gymnasium-robotics compiles ``self.fullpath`` as it is; compile it edited instead.
        spec = mujoco.MjSpec.from_file(self.fullpath)
        geom = spec.geom("object0")
        geom.type = self.OBJECT_TYPE
        geom.size = np.asarray(self.OBJECT_SIZE, dtype=np.float64)
        geom.mass = self.object_mass
        spec.delete(spec.site("target0"))  # lifting has no goal to show
        for mocap_geom in spec.body("robot0:mocap").geoms:
            mocap_geom.rgba[3] = 0.0  # hide the mocap cross-hair, as in the paper's figure
        # One contact point per convex pair lets a standing cylinder rock and spin on the
        # table; multi-point convex collision keeps it at rest.
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_MULTICCD)
        # A stiffer friction cone (MuJoCo's and gymnasium-robotics' impratio is 1) stops the
        # last 1e-4 rad/step of rocking of the standing cylinder; grasps creep more with it
        # (measured, see ``impratio`` above).
        spec.option.impratio = self.impratio
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._model_names = self._utils.MujocoModelNames(self.model)
        self.model.vis.global_.offwidth = self.width
        self.model.vis.global_.offheight = self.height
        self._env_setup(initial_qpos=self.initial_qpos)
        self.initial_time = self.data.time
        self.initial_qpos = np.copy(self.data.qpos)
        self.initial_qvel = np.copy(self.data.qvel)

    def _render_callback(self) -> None:
        pass  # the parent moves a goal marker; lifting has none

    @property
    def compute_reward(self):
        """Lifting has no goal, so no goal reward: the inherited goal-distance
        ``compute_reward`` is hidden (``hasattr`` is False). Goal-env checkers
        (stable-baselines3's, HER wrappers) take any env that has one for a goal env with
        ``achieved_goal``/``desired_goal`` keys; the lift reward is :meth:`lift_reward`."""
        raise AttributeError(f"{self.TASK_ID} is not goal-conditioned: it has no compute_reward; see lift_reward")

    # -- the batched-task methods (envs.common.BatchedTask) -------------------------------
    def reset_episode(self, data: mujoco.MjData, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Reset ``data``; the episode's constant is the object's resting centre height."""
        self.reset_physics(data, rng)
        return {"rest_height": np.asarray(data.site_xpos[self.reader.obj][2])}

    def batch_outputs(self, r: np.ndarray, episode: dict[str, np.ndarray]):
        """Observations, lift reward and ``info`` for readings ``[N, width]``."""
        obs = {
            OBSERVATION: fetch_logic.observation(r, self.dt),
            OBJECT_STATE: fetch_logic.object_state(r, self.dt, self.object_rotation),
        }
        info = fetch_logic.lift_info(r, episode["rest_height"], **self.reward_params)
        return obs, info[EXTRINSIC_REWARD], info

    @property
    def reward_params(self) -> dict[str, float]:
        """The lift reward's constants (keywords of :func:`envs.fetch_logic.lift_reward`)."""
        return {"reward_scale": self.reward_scale, "height_threshold": self.height_threshold,
                "grasp_distance": self.grasp_distance}

    def lift_reward(self, height: float, grip_distance: float) -> float:
        """The paper's sparse lift reward for a lift ``height`` (m) and grip distance (m)."""
        return float(fetch_logic.lift_reward(height, grip_distance, **self.reward_params))

    # -- gymnasium API: the same methods on this env's MjData ------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # GoalEnv.reset insists on goal keys; lifting has none, so seed through gym.Env.
        gym.Env.reset(self, seed=seed)
        self.episode = self.reset_episode(self.data, self.np_random)
        self.rest_height = float(self.episode["rest_height"])
        self.goal = np.zeros(0)
        if self.render_mode == "human":
            self.render()
        obs, _, info = self._outputs()
        return obs, info

    def step(self, action: np.ndarray):
        action = check_action(self.TASK_ID, action, self.action_space.shape)
        action = np.clip(action, self.action_space.low, self.action_space.high)
        self.step_physics(self.data, action)
        if self.render_mode == "human":
            self.render()
        obs, reward, info = self._outputs()
        return obs, float(reward), False, False, info

    def _outputs(self):
        """``batch_outputs`` for this env alone: arrays of one, as one env's values."""
        rest = getattr(self, "rest_height", self.height_offset)  # before the first reset: the setup's
        obs, reward, info = self.batch_outputs(self.readings(), {"rest_height": np.array([rest])})
        # is_success is float32 as gymnasium-robotics has it
        return {k: v[0] for k, v in obs.items()}, reward[0], fetch_logic.one_env_info(info)

    def _observe(self) -> dict[str, np.ndarray]:
        return self._outputs()[0]

    def _diagnostics(self) -> dict[str, Any]:
        return self._outputs()[2]
