"""PPO's ``overlap_reward_train``: the reward networks train after the epochs, in a thread beside
the next batch's collection, and the run is the one where they train at once after the epochs:
the same weights bit for bit, the same number of reward steps as today's order, and every
batch's reward losses logged at its own step."""

from __future__ import annotations

import pytest

import empower_rl.train as train_module
from empower_rl import checkpoint
from empower_rl.analysis.runs import scalars

from .conftest import TINY
from .test_determinism import same

# 3 batches of 100 frames: batches 1 and 2's reward training can run beside a collection
RUN = (*TINY, "collector.total_frames=300", "evaluation.every_frames=null", "algorithm=ppo", "reward=empowerment_icm",
       "seed=5")
THREADED = "checkpoint_every_frames=1000"  # only the last batch is checkpointed: the others overlap
AT_ONCE = "checkpoint_every_frames=100"  # a checkpoint after every batch: each deferred training done at once


def states(run_dir):
    state = checkpoint.load(run_dir)
    return {"algorithm": state["algorithm"], "reward": state["reward"]}


def reward_steps(state) -> list[int]:
    """The Adam step count of each reward component's optimizer."""
    found = []

    def walk(x):
        if isinstance(x, dict):
            if "step" in x and "exp_avg" in x:
                found.append(int(x["step"]))
            for v in x.values():
                walk(v)

    walk(state["reward"])
    return sorted(found)


@pytest.mark.slow
def test_overlapped_reward_training_is_the_run_that_trains_it_after_the_epochs(make_cfg, tmp_path):
    train_module.run(make_cfg(*RUN, THREADED, "algorithm.overlap_reward_train=true"), run_dir=tmp_path / "thread")
    train_module.run(make_cfg(*RUN, AT_ONCE, "algorithm.overlap_reward_train=true"), run_dir=tmp_path / "at_once")
    train_module.run(make_cfg(*RUN, THREADED, "algorithm.overlap_reward_train=false"), run_dir=tmp_path / "before")
    thread, at_once, before = (states(tmp_path / d) for d in ("thread", "at_once", "before"))
    assert same(thread, at_once), "the reward training in a thread changed the run"
    # the same data and number of steps as today's order, other random draws
    assert reward_steps(thread) == reward_steps(before) and reward_steps(thread)
    assert not same(thread["algorithm"], before["algorithm"])
    # the thread ran beside the collections of batches 2 and 3, and each batch's losses are logged at its step
    assert [f for f, _ in scalars(tmp_path / "thread", "perf/reward_train_overlap_s")] == [100, 200]
    assert scalars(tmp_path / "at_once", "perf/reward_train_overlap_s") == []
    for run in ("thread", "at_once", "before"):
        assert [f for f, _ in scalars(tmp_path / run, "loss/icm")] == [100, 200, 300], run
        assert [f for f, _ in scalars(tmp_path / run, "loss/empowerment")] == [100, 200, 300], run


@pytest.mark.slow
def test_a_collector_in_this_process_trains_the_reward_at_once(make_cfg, tmp_path):
    """One worker: the policy samples in this process, from the generator the reward's training
    draws from, so nothing runs beside it and the run is the at-once one."""
    one = ("collector.num_workers=1", "algorithm.overlap_reward_train=true")
    train_module.run(make_cfg(*RUN, *one, THREADED), run_dir=tmp_path / "one")
    train_module.run(make_cfg(*RUN, *one, AT_ONCE), run_dir=tmp_path / "at_once")
    assert same(states(tmp_path / "one"), states(tmp_path / "at_once"))
    assert scalars(tmp_path / "one", "perf/reward_train_overlap_s") == []


def test_a_second_update_before_the_deferred_work_is_taken_is_an_error():
    from empower_rl.algorithms.base import Algorithm

    class Deferring(Algorithm):
        reward_data = "batch"

        def update(self, batch, *, frames=0):
            self.defer(lambda: {"loss/x": 1.0})
            return {}

    import torch
    from tensordict.nn import TensorDictModule

    algo = Deferring.__new__(Deferring)
    Algorithm.__init__(algo)
    algo.policy = TensorDictModule(torch.nn.Identity(), in_keys=["x"], out_keys=["y"])
    algo.update(None)
    with pytest.raises(RuntimeError, match="before its deferred work was taken"):
        algo.update(None)
    job = algo.take_deferred()
    assert job() == {"loss/x": 1.0} and algo.take_deferred() is None
    algo.update(None)  # taken: it may defer again


@pytest.mark.slow
def test_the_wait_for_the_overlapped_training_is_counted_in_the_batch(make_cfg, tmp_path):
    """Beside the collection, the training's remainder after the batch arrived is ``reward_train``
    inside ``perf/update_s``; collect and update still sum to the time behind ``frames_per_s``."""
    train_module.run(make_cfg(*RUN, THREADED), run_dir=tmp_path)
    perf = {name: dict(scalars(tmp_path, f"perf/{name}"))
            for name in ("collect_s", "update_s", "frames_per_s", "reward_train_s", "reward_compute_s",
                         "policy_update_s", "reward_train_overlap_s")}
    for step in (200, 300):  # 200: the wait for batch 1's training; 300: batch 2's, then its own before the checkpoint
        assert perf["collect_s"][step] + perf["update_s"][step] == pytest.approx(100 / perf["frames_per_s"][step])
        inside = perf["reward_compute_s"][step] + perf["reward_train_s"][step] + perf["policy_update_s"][step]
        assert inside <= perf["update_s"][step]
    assert perf["reward_train_s"][200] <= perf["reward_train_overlap_s"][100] + 1e-3  # a wait, not a second training
