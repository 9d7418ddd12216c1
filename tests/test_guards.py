"""Non-finite guards: a NaN stops the run where it first appears, naming the key and frame."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict

from empower_rl import checkpoint
from empower_rl.guards import EXIT_STATUS, NonFiniteError, check_finite
from empower_rl.rewards import RewardError

from .conftest import ROOT, TINY
from .nan_env import TASK_ID


def batch(**next_values) -> TensorDict:
    td = TensorDict({"observation": torch.zeros(2, 5, 3), "action": torch.zeros(2, 5, 4),
                     "step_count": torch.zeros(2, 5, 1, dtype=torch.int64),
                     "next": TensorDict({"observation": torch.zeros(2, 5, 3), "reward": torch.zeros(2, 5, 1)},
                                        batch_size=(2, 5))}, batch_size=(2, 5))
    for key, value in next_values.items():
        td["next", key] = value
    return td


def test_a_clean_batch_and_clean_losses_pass():
    check_finite(batch(), where="collected batch", frames=0)
    check_finite({"loss/policy": 0.5, "loss/value": torch.tensor(1.0), "train/kl": float("nan")},
                 where="losses", frames=0, prefix="loss/")  # only loss/ entries are read


def test_the_first_non_finite_key_is_named_with_the_frame():
    obs = torch.zeros(2, 5, 3)
    obs[1, 4, 2] = float("nan")
    with pytest.raises(NonFiniteError) as err:
        check_finite(batch(observation=obs), where="collected batch", frames=3000)
    assert str(err.value) == ("non-finite value in ('next', 'observation') at frame 3000 "
                              "(collected batch: 1 NaN and 0 inf of 30 values)")
    with pytest.raises(NonFiniteError, match=r"in action at frame 7 \(collected batch: 0 NaN and 1 inf"):
        td = batch()
        td["action"][0, 0, 0] = float("inf")
        check_finite(td, where="collected batch", frames=7)
    with pytest.raises(NonFiniteError, match=r"in loss/value at frame 400 \(losses: inf\)"):
        check_finite({"loss/policy": 0.5, "loss/value": float("inf")}, where="losses", frames=400, prefix="loss/")


def test_a_reward_error_is_a_non_finite_error():
    """train.py handles both the same way (exit status 3, no checkpoint after)."""
    assert issubclass(RewardError, NonFiniteError)


def test_a_nan_in_a_collected_batch_stops_the_update_before_any_reward_reads_it(make_cfg):
    """``train.update`` (what ``run`` calls on each batch) checks the batch first: a NaN
    action, which the env never returns, is named with the run's frame counter."""
    from empower_rl.build import build_pieces
    from empower_rl.envs import make_env
    from empower_rl.train import update

    env_cfg, reward, algorithm = build_pieces(make_cfg(*TINY, "reward=icm"))
    env = make_env(env_cfg, num_envs=2, seed=0)
    try:
        with torch.no_grad():  # as a collector steps it
            td = env.rollout(5, algorithm.policy)
    finally:
        env.close(raise_if_closed=False)
    update(td.clone(), reward, algorithm, frames=0)  # a clean batch trains
    td["action"][1, 3, 0] = float("nan")
    with pytest.raises(NonFiniteError, match=r"^non-finite value in action at frame 1234 \(collected batch: 1 NaN"):
        update(td, reward, algorithm, frames=1234)


def test_an_env_returning_nan_is_stopped_at_that_step():
    """The env's own guard (the first transform of make_env) fires on the step it appears,
    before the policy reads it: on the 3rd step of 2 envs, frame 6 of that env copy."""
    import tests.nan_env  # noqa: F401  (registers the task)
    from empower_rl.envs import make_env

    env = make_env({"task": TASK_ID, "kwargs": {"nan_at_step": 3, "nan_key": "object_state"}}, num_envs=2)
    try:
        with pytest.raises(NonFiniteError, match=r"non-finite value in \('next', 'object_state'\) at frame 6 \(returned"):
            env.rollout(10)
    finally:
        env.close(raise_if_closed=False)


@pytest.mark.slow
@pytest.mark.cli
def test_a_nan_observation_stops_the_run_naming_key_and_frame_and_keeps_the_last_checkpoint(tmp_path):
    """The test-only task (tests/nan_env.py) writes NaN into ``observation`` at its 80th step,
    mid-episode in the second 50-step batch: the run stops at that step with one line (exit
    status 3) and the checkpoint of frame 100 stays the last one."""
    run_dir = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, str(ROOT / "train.py"), "logger=csv", "progress=false", "reward=icm",
         "collector.num_envs=2", "collector.num_workers=1", "collector.frames_per_batch=100",
         "collector.total_frames=400", "algorithm.epochs=1", "algorithm.minibatch_size=50",
         "checkpoint_every_frames=100", "evaluation.every_frames=null",
         f"env.task=tests.nan_env:{TASK_ID}", "env.backend=gymnasium", "+env.kwargs.nan_at_step=80", f"hydra.run.dir={run_dir}"],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == EXIT_STATUS, result.stderr[-2000:]
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: non-finite value in ('next', 'observation') at frame 160 (returned by "), last
    assert checkpoint.load(run_dir)["frames"] == 100
