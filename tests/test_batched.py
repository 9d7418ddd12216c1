"""The batched backend equals the gymnasium backend, step for step through resets.

Both backends build the same TorchRL env (``empower_rl.envs.make_env``) of a task, one with
``backend: gymnasium`` (a SyncVectorEnv of the registered classes), one with ``backend:
batched`` (N MjData of one MjModel). Fed the same seed and the same actions, every entry of
every step (observations, ``object_state``, goal keys, reward, dones, info entries, the
transforms' ``step_count`` and ``episode_reward``) must agree within 1e-6 (measured: 0, to
the last bit, for every task); the actions mix scripted grasp-and-lift moves (so contacts,
grasps and lift reward happen) with out-of-range random ones (so clipping is exercised),
and one env is reset alone mid-episode (a partial reset).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict

import envs
from empower_rl.batched import BATCHED_TASKS
from empower_rl.envs import make_env
from envs.scripted import FetchLiftController, PR2LiftController

from .conftest import grid

LIFT_KEYS = ["is_success", "object_height", "grasp", "contact", "grip_pos"]
INFO_KEYS = {t: (["is_success", "object_height", "grasp", "contact", "grip_pos"] if "PickAndPlace" in t else LIFT_KEYS) for t in BATCHED_TASKS}
INFO_KEYS["EmpowerRL/PR2Box-v0"] = [*LIFT_KEYS, "contact_left", "contact_right"]
N = 3
#: steps run and episode length: long enough for a scripted lift and a reset on every task
STEPS = {t: 70 for t in BATCHED_TASKS} | {"EmpowerRL/PR2Box-v0": 110}
EPISODE = {t: 30 for t in BATCHED_TASKS} | {"EmpowerRL/PR2Box-v0": 50}


def _cfg(task: str, backend: str, **extra) -> dict:
    return dict(task=task, backend=backend, info_keys=INFO_KEYS[task], max_episode_steps=EPISODE[task], kwargs={}, **extra)


def _compare(a, b, where: str) -> float:
    worst = 0.0
    assert set(a.keys(True, True)) == set(b.keys(True, True)), where
    for k in a.keys(True, True):
        x, y = a[k], b[k]
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where} {k}: {x.dtype}{tuple(x.shape)} vs {y.dtype}{tuple(y.shape)}"
        if x.dtype == torch.bool or not x.is_floating_point():
            assert torch.equal(x, y), f"{where} {k}"
        else:
            d = (x.double() - y.double()).abs().max().item()
            assert d <= 1e-6, f"{where} {k}: differs by {d:.3g}"
            worst = max(worst, d)
    return worst


def _controller(env, i: int):
    """A fresh grasp-and-lift controller for env ``i`` of the batched ``env``."""
    base = env.base_env
    if "PR2" in base.task:  # IK on the batched env's own MjData of env i
        return PR2LiftController(base.tmpl, data=base.datas[i])
    return FetchLiftController()


def _actions(td, controllers, rng) -> torch.Tensor:
    """Scripted moves for even envs, uniform on [-1.5, 1.5] (clipped by the env) for odd ones."""
    obs, obj = td["observation"].double().numpy(), td["object_state"].double().numpy()
    width = td["action"].shape[-1] if "action" in td.keys() else None
    acts = []
    for i, c in enumerate(controllers):
        a = c({"observation": obs[i], "object_state": obj[i]})
        acts.append(a if i % 2 == 0 else rng.uniform(-1.5, 1.5, width or len(a)))
    return torch.as_tensor(np.stack(acts), dtype=torch.float32)


#: the default tier's cases: each robot, each thread count (one env at a time, or a pool); the rest: -m grid
PER_ROBOT_THREADS = {("EmpowerRL/FetchBox-v0", 2), ("EmpowerRL/PR2Box-v0", 1)}


@pytest.mark.parametrize("threads,task", [
    pytest.param(threads, task, marks=() if (task, threads) in PER_ROBOT_THREADS else pytest.mark.grid)
    for threads in (1, 2) for task in BATCHED_TASKS])
def test_batched_backend_equals_gymnasium_step_for_step(task, threads):
    gym_env = make_env(_cfg(task, "gymnasium"), num_envs=N, seed=11)
    bat_env = make_env(_cfg(task, "batched", threads=threads), num_envs=N, seed=11)
    rng = np.random.default_rng(0)
    try:
        tds = [gym_env.reset(), bat_env.reset()]
        _compare(*tds, "reset")
        controllers = [_controller(bat_env, i) for i in range(N)]
        rewarded = grasped = 0
        for t in range(STEPS[task]):
            action = _actions(tds[0], controllers, rng)
            nexts = []
            for i, env in enumerate((gym_env, bat_env)):
                tds[i]["action"] = action.clone()
                nxt, tds[i] = env.step_and_maybe_reset(tds[i])
                nexts.append(nxt)
            _compare(nexts[0]["next"], nexts[1]["next"], f"step {t} next")
            _compare(tds[0], tds[1], f"step {t} after reset")
            rewarded += int((nexts[1]["next", "reward"] > 0).sum())
            grasped += int(nexts[1]["next", "grasp"].sum())
            done = nexts[1]["next", "done"].reshape(-1)
            for i in np.flatnonzero(done.numpy()):
                controllers[i] = _controller(bat_env, i)
            if t == 12:  # a partial reset: env 1 alone
                mask = torch.tensor([[False], [True], [False]])
                for i, env in enumerate((gym_env, bat_env)):
                    tds[i] = env.reset(tds[i].clone().set("_reset", mask))
                _compare(tds[0], tds[1], "partial reset")
                controllers[1] = _controller(bat_env, 1)
        assert grasped > 0, f"{task}: no grasp in {STEPS[task]} steps: the comparison missed the contact branch"
        if "PickAndPlace" not in task:
            assert rewarded > 0, f"{task}: no lift reward in {STEPS[task]} steps"
    finally:
        gym_env.close()
        bat_env.close()


@pytest.mark.parametrize("task", grid([t for t in BATCHED_TASKS if "PickAndPlace" not in t]))
def test_scripted_lift_earns_reward_on_the_batched_backend(task):
    """As tests/envs/test_tasks.py's scripted test, on the batched backend: every episode of
    the grasp-and-lift controller earns reward (reset seeds 0-2 there; env seeds 0-2 here)."""
    env = make_env(_cfg(task, "batched") | {"max_episode_steps": envs.TASKS[task].max_episode_steps}, num_envs=3, seed=0)
    try:
        td = env.reset()
        controllers = [_controller(env, i) for i in range(3)]
        total = torch.zeros(3)
        for _ in range(envs.TASKS[task].max_episode_steps):
            obs, obj = td["observation"].double().numpy(), td["object_state"].double().numpy()
            td["action"] = torch.as_tensor(np.stack([c({"observation": o, "object_state": x}) for c, o, x in
                                                     zip(controllers, obs, obj)]), dtype=torch.float32)
            td = env.step(td)
            total += td["next", "reward"].reshape(-1)
            td = td["next"]
        assert (total > 0).all(), f"{task}: scripted returns {total.tolist()}"
    finally:
        env.close()


def test_the_batched_backend_steps_every_task_of_the_suite():
    """BATCHED_TASKS is read off the task classes (envs.common.steps_batched): today every one."""
    assert set(BATCHED_TASKS) == set(envs.TASKS)


def test_batched_backend_refuses_bad_input():
    with pytest.raises(ValueError, match=r"env.backend=foo: choose one of gymnasium, batched"):
        make_env(dict(task="EmpowerRL/FetchBox-v0", backend="foo"), num_envs=1)
    with pytest.raises(ValueError, match=r"FetchReach-v4.*not supported by the batched backend.*env.backend=gymnasium"):
        make_env(dict(task="FetchReach-v4", backend="batched"), num_envs=1)
    with pytest.raises(ValueError, match=r"env.info_keys: 'lift' is not an info entry"):
        make_env(dict(task="EmpowerRL/FetchBox-v0", backend="batched", info_keys=["lift"]), num_envs=1)
    env = make_env(_cfg("EmpowerRL/FetchBox-v0", "batched"), num_envs=2, seed=0)
    try:
        td = env.reset()
        td["action"] = torch.tensor([[0.0, 0.0, 0.0, float("nan")], [0.0] * 4])
        with pytest.raises(ValueError, match="non-finite"):
            env.step(td)
    finally:
        env.close()


@pytest.mark.slow
def test_a_training_run_is_the_same_on_both_backends(make_cfg, tmp_path):
    """Same seed, same tiny PPO + empowerment_icm run: the weights, the logged extrinsic reward
    and intrinsic rewards are identical whichever backend stepped the envs."""
    from empower_rl import checkpoint
    from empower_rl.train import run

    from .conftest import TINY

    dirs = {b: tmp_path / b for b in ("gymnasium", "batched")}
    for backend, run_dir in dirs.items():
        run(make_cfg(*TINY, "seed=5", f"env.backend={backend}"), run_dir=run_dir)
    wa, wb = (checkpoint.load(d)["algorithm"] for d in dirs.values())
    assert wa.keys() == wb.keys()
    assert all(torch.equal(wa[k], wb[k]) for k in wa if isinstance(wa[k], torch.Tensor))
    for name in ("reward/extrinsic.csv", "reward/intrinsic/icm.csv", "train/contact_fraction.csv"):
        a, b = ((d / "csv" / "scalars" / name).read_text() for d in dirs.values())
        assert a == b, name
