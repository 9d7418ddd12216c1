"""Contract tests over the whole task registry, and per-task solvability and sparsity."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import envs
from envs.scripted import scripted_policy

from ..conftest import grid

TASK_IDS = sorted(envs.TASKS)
LIFT_IDS = [t for t in TASK_IDS if "PickAndPlace" not in t]
INFO_KEYS = ("object_height", "grasp", "is_success")
CONF_ENV = Path(__file__).resolve().parents[2] / "conf" / "env"


def _away_action(env) -> np.ndarray:
    """An action that moves the robot without going near the object."""
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    if env.action_space.shape == (4,):
        action[2] = 1.0  # Fetch: gripper straight up, away from the table
    else:
        action[0] = -1.0  # PR2: shoulder pan swings the hovering gripper sideways
    return action


@pytest.fixture(params=grid(TASK_IDS))  # FetchBox and PR2Box by default; the rest: -m grid
def task_env(request):
    env = envs.make(request.param)
    yield request.param, env
    env.close()


def test_reset_and_step_follow_the_key_contract(task_env):
    task, env = task_env
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs), task
    assert obs["object_state"].shape == (15,)  # the default object_rotation="matrix"
    for key in INFO_KEYS:
        assert key in info, (task, key)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs), task
    assert np.isfinite(reward) and reward >= 0.0
    for key in INFO_KEYS:
        assert key in info, (task, key)


def test_random_rollout_is_finite_and_never_negative(task_env):
    task, env = task_env
    obs, _ = env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert all(np.all(np.isfinite(v)) for v in obs.values()), task
        assert np.isfinite(reward) and reward >= 0.0, task


def test_object_state_unchanged_while_the_robot_moves_away(task_env):
    task, env = task_env
    obs, _ = env.reset(seed=2)
    start = obs["object_state"].copy()
    robot_start = obs["observation"].copy()
    away = _away_action(env)
    for _ in range(10):
        obs, *_ = env.step(away)
    assert np.abs(obs["observation"] - robot_start).max() > 0.05, f"{task}: the robot did not move"
    np.testing.assert_allclose(obs["object_state"], start, atol=1e-4, err_msg=task)


def _info_keys(task: str) -> list[str]:
    """The ``info_keys`` that conf/env names for ``task`` (composed: a file may inherit them)."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(CONF_ENV.parent), version_base="1.3"):
        for path in CONF_ENV.glob("*.yaml"):
            env = compose("config", overrides=[f"env={path.stem}"]).env
            if env.task == task:
                return list(env.info_keys)
    raise KeyError(task)


def test_torchrl_check_env_specs_with_the_configured_info_keys(task_env):
    import torch
    from torchrl.data import Composite, Unbounded
    from torchrl.envs import DoubleToFloat, GymEnv, TransformedEnv
    from torchrl.envs.gym_like import default_info_dict_reader
    from torchrl.envs.utils import check_env_specs

    task, plain = task_env
    keys = _info_keys(task)
    _, info = plain.reset(seed=0)
    # TorchRL's reader reads each value's ``.dtype``: info holds numpy scalars, and booleans as
    # 0-d bool arrays (gymnasium's SyncVectorEnv stacks np.bool_ into object arrays).
    assert all(isinstance(info[k], np.generic) or (isinstance(info[k], np.ndarray) and info[k].shape == ()
                                                  and info[k].dtype == bool) for k in keys), {k: type(info[k]) for k in keys}
    spec = Composite({k: Unbounded((), dtype=torch.as_tensor(info[k]).dtype) for k in keys})
    gym_env = GymEnv(task)
    gym_env.set_info_dict_reader(default_info_dict_reader(keys, spec=spec))
    env = TransformedEnv(gym_env, DoubleToFloat())
    try:
        check_env_specs(env, seed=0)
        rollout = env.rollout(3)
        for key in _info_keys(task):
            assert rollout[key].shape == (3,), (task, key)
    finally:
        env.close()


@pytest.mark.parametrize("task", grid(TASK_IDS))
def test_gymnasium_and_stable_baselines3_env_checkers_pass(task):
    """Peers check an env with these before training on it (issue 10: SB3 took the lifting
    tasks for goal envs, PickAndPlace returned a numpy reward, PR2 reset kept history)."""
    from gymnasium.utils.env_checker import check_env as gymnasium_check_env
    from gymnasium.utils.passive_env_checker import env_render_passive_checker
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = envs.make(task).unwrapped
    try:
        # its render check would open a window for render_mode="human"; the offscreen
        # modes are checked below
        gymnasium_check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=False)
    finally:
        env.close()
    for mode in [m for m in envs.make(task).metadata["render_modes"] if m != "human"]:
        offscreen = envs.make(task, render_mode=mode, width=32, height=32)
        try:
            offscreen.reset(seed=0)
            env_render_passive_checker(offscreen.unwrapped)
        finally:
            offscreen.close()


def _physics_state(env) -> np.ndarray:
    """Everything MuJoCo integrates from (time, qpos, qvel, act, ctrl, mocap, warm start...)."""
    import mujoco

    model, data = env.unwrapped.model, env.unwrapped.data
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, data, state, kind)
    return state


def _episode(env, seed: int, steps: int = 20) -> list:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs, info)]
    for _ in range(steps):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        out.append(env.step(action))
    return out


def test_reset_with_a_seed_restores_the_whole_simulator_state(task_env):
    """An env's episode after other episodes equals a fresh env's, bit for bit: reset with a
    seed leaves nothing of the env's history in the simulator (PR2 used to drop the box from
    the last episode's settled height)."""
    from gymnasium.utils.env_checker import data_equivalence

    task, used = task_env
    _episode(used, seed=3, steps=40)
    _episode(used, seed=4, steps=40)
    fresh = envs.make(task)
    try:
        used.reset(seed=0)
        fresh.reset(seed=0)
        np.testing.assert_array_equal(_physics_state(used), _physics_state(fresh), err_msg=task)
        assert data_equivalence(_episode(used, seed=0), _episode(fresh, seed=0), exact=True), task
    finally:
        fresh.close()


def _bad_action(kind: str, n: int) -> np.ndarray:
    if kind == "short":
        return np.zeros(n - 1)
    if kind == "batched":
        return np.zeros((1, n))
    action = np.zeros(n)
    action[1] = np.nan if kind == "nan" else np.inf
    return action


@pytest.mark.parametrize("kind", ["short", "batched", "nan", "inf"])
def test_bad_actions_raise_one_line_errors_and_never_reach_the_simulator(task_env, kind):
    task, env = task_env
    env.reset(seed=0)
    n = env.action_space.shape[0]
    bad = _bad_action(kind, n)
    data = env.unwrapped.data
    qpos, time = data.qpos.copy(), data.time
    with pytest.raises(ValueError) as err:
        env.step(bad)
    message = str(err.value)
    assert task in message and "\n" not in message
    assert f"({n},)" in message
    np.testing.assert_array_equal(data.qpos, qpos)
    assert data.time == time


def test_unknown_task_names_the_choices():
    with pytest.raises(ValueError, match="unknown task 'EmpowerRL/FetchBx-v0'; choose one of .*FetchBox-v0"):
        envs.make("EmpowerRL/FetchBx-v0")


def test_rgb_array_renders_offscreen(task_env):
    task, _ = task_env
    env = envs.make(task, render_mode="rgb_array", width=64, height=64)
    try:
        env.reset(seed=0)
        frame = env.render()
    finally:
        env.close()
    assert frame.shape == (64, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 5, f"{task}: blank frame"


@pytest.mark.parametrize("task", grid(LIFT_IDS))
def test_scripted_grasp_and_lift_earns_reward(task):
    """Measured (issue 10) over reset seeds 0-19: every episode earned reward; the least
    returns were FetchBox 195.6, FetchCylinder 1,974.6, FetchSphere 196.8, PR2Box 730.5."""
    env = envs.make(task)
    try:
        for seed in range(3):
            obs, _ = env.reset(seed=seed)
            policy = scripted_policy(env)
            total, lifted = 0.0, 0.0
            for _ in range(env.spec.max_episode_steps):
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                total += reward
                lifted = max(lifted, info["object_height"])
            assert total > 0.0, f"{task} seed {seed}: no reward (max lift {lifted:.3f} m)"
    finally:
        env.close()


@pytest.mark.parametrize("task", grid(LIFT_IDS))
def test_random_policy_rarely_earns_reward(task):
    """Measured (issue 10) over 50 episodes (reset seeds 0-49, action seeds 0-4 per block of
    ten): no random episode of any lifting task earned reward."""
    env = envs.make(task)
    env.action_space.seed(0)
    rewarded = 0
    try:
        for seed in range(10):
            env.reset(seed=seed)
            total = 0.0
            for _ in range(env.spec.max_episode_steps):
                _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
                total += reward
            rewarded += total > 0.0
    finally:
        env.close()
    assert rewarded <= 1, f"{task}: random policy rewarded in {rewarded}/10 episodes"


def test_reward_keywords_follow_the_paper():
    from envs.fetch_box import FetchBoxEnv
    from envs.fetch_cylinder import FetchCylinderEnv
    from envs.pr2_box import PR2BoxEnv

    box = FetchBoxEnv()
    assert box.lift_reward(0.11, 0.005) == pytest.approx(50 * 0.1)
    assert box.lift_reward(0.11, 0.02) == 0.0  # gripper centre too far from the object's
    assert box.lift_reward(0.0, 0.0) == 0.0  # never negative
    assert FetchCylinderEnv().lift_reward(0.11, 0.005) == pytest.approx(500 * 0.1)
    assert FetchBoxEnv(reward_scale=1.0, grasp_distance=0.05).lift_reward(0.11, 0.02) == pytest.approx(0.1)
    pr2 = PR2BoxEnv()
    assert pr2.lift_reward(0.112, True) == pytest.approx(500 * 0.1)
    assert pr2.lift_reward(0.011, True) == 0.0
    assert pr2.lift_reward(0.112, False) == 0.0


def test_the_registry_is_read_off_the_task_classes_and_lengths_can_be_overridden():
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    for task in TASK_IDS:  # each class declares its id and length once; the registry reads them
        cls = load_env_creator(envs.TASKS[task].entry_point)
        assert (cls.TASK_ID, cls.MAX_EPISODE_STEPS) == (task, gym.spec(task).max_episode_steps)
    env = envs.make("EmpowerRL/FetchBox-v0", max_episode_steps=7)
    env.reset(seed=0)
    truncated = [env.step(env.action_space.sample())[3] for _ in range(7)]
    assert truncated == [False] * 6 + [True]


def hold_creep(impratio: float, seeds=range(3)) -> float:
    """Mean growth of the gripper-to-box distance (m) over steps 30-49 of a scripted 0.15 m
    lift and hold of the box (the controller lifts by step ~25, then holds)."""
    from envs.scripted import FetchLiftController

    env = envs.make("EmpowerRL/FetchBox-v0", impratio=impratio)
    creep = []
    try:
        assert env.unwrapped.model.opt.impratio == impratio
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            policy, distance = FetchLiftController(lift=0.15), []
            for _ in range(50):
                obs, _, _, _, info = env.step(policy(obs))
                distance.append(float(info["grip_distance"]))
            creep.append(distance[-1] - distance[30])
    finally:
        env.close()
    return float(np.mean(creep))


def test_impratio_sets_the_friction_cone_and_gymnasium_robotics_one_holds_a_grasp_tighter():
    """Measured 2026-12-23 (issue 26): over seeds 0-2 the held box drifts 1.9 mm in the fingers
    over 19 steps at impratio 10 (the default), 0.5 mm at 1 (gymnasium-robotics' value)."""
    tight, default = hold_creep(1.0), hold_creep(10.0)
    assert 0 <= tight < 0.001 < default < 0.003, (tight, default)
    with pytest.raises(ValueError, match=r"impratio: must be > 0 .* got 0"):
        envs.make("EmpowerRL/FetchBox-v0", impratio=0)


def test_impratio_reaches_the_batched_backend_model():
    from empower_rl.batched import BatchedEnv

    env = BatchedEnv("EmpowerRL/FetchBox-v0", 2, kwargs={"impratio": 1.0})
    try:
        assert env.model.opt.impratio == 1.0
    finally:
        env.close()
    env = BatchedEnv("EmpowerRL/FetchBox-v0", 2)
    try:
        assert env.model.opt.impratio == 10.0  # today's default
    finally:
        env.close()
