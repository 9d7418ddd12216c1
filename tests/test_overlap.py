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


@pytest.fixture
def calls(monkeypatch):
    """Records each collection's and each reward training's (start, end, thread) as they run."""
    import threading
    import time

    from empower_rl.algorithms.base import Algorithm

    seen = {"collect": [], "reward": []}
    collect, update_reward = train_module.collect, Algorithm.update_reward

    def timed(name, fn, *args, **kwargs):
        tic = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            seen[name].append((tic, time.perf_counter(), threading.current_thread().name))

    def slow_reward(self, *args, **kwargs):  # long enough to see where it runs
        time.sleep(0.3)
        return update_reward(self, *args, **kwargs)

    monkeypatch.setattr(train_module, "collect", lambda *a, **k: timed("collect", collect, *a, **k))
    monkeypatch.setattr(Algorithm, "update_reward", lambda self, *a, **k: timed("reward", slow_reward, self, *a, **k))
    return seen


@pytest.mark.slow
def test_the_reward_training_runs_in_a_thread_while_the_next_batch_is_collected(make_cfg, tmp_path, calls):
    train_module.run(make_cfg(*RUN, THREADED), run_dir=tmp_path)
    (c1, c2, c3, *_), (r1, r2, r3) = calls["collect"], calls["reward"]
    for job, during in ((r1, c2), (r2, c3)):
        assert job[2] != "MainThread"
        assert job[0] < during[1] and job[1] > during[0], "the training did not overlap the collection"
    assert r3[2] == "MainThread" and r3[0] > c3[1]  # the last batch's: at once, before its checkpoint


@pytest.mark.slow
def test_a_stop_signal_or_ctrl_c_during_the_overlap_checkpoints_every_batch_it_counts_trained(make_cfg, tmp_path,
                                                                                               monkeypatch):
    import os
    import signal

    from empower_rl.errors import Interrupted, Stopped

    collect, n = train_module.collect, [0]

    def interrupting(*args, **kwargs):
        n[0] += 1
        if n[0] == 3:  # batch 2's reward training is running beside this collection
            os.kill(os.getpid(), signal.SIGTERM)
        if n[0] == 5:  # the Ctrl-C run's second collection, batch 1's training beside it
            raise KeyboardInterrupt
        return collect(*args, **kwargs)

    monkeypatch.setattr(train_module, "collect", interrupting)
    with pytest.raises(Stopped):
        train_module.run(make_cfg(*RUN, THREADED, "collector.total_frames=500"), run_dir=tmp_path / "stopped")
    with pytest.raises(Interrupted):
        train_module.run(make_cfg(*RUN, THREADED), run_dir=tmp_path / "ctrl_c")
    monkeypatch.setattr(train_module, "collect", collect)
    train_module.run(make_cfg(*RUN, AT_ONCE), run_dir=tmp_path / "three")
    train_module.run(make_cfg(*RUN, AT_ONCE, "collector.total_frames=100"), run_dir=tmp_path / "one")
    assert checkpoint.load(tmp_path / "stopped")["frames"] == 300 and checkpoint.load(tmp_path / "ctrl_c")["frames"] == 100
    assert same(states(tmp_path / "stopped"), states(tmp_path / "three"))
    assert same(states(tmp_path / "ctrl_c"), states(tmp_path / "one"))
    assert [f for f, _ in scalars(tmp_path / "stopped", "loss/icm")] == [100, 200, 300]
    assert [f for f, _ in scalars(tmp_path / "ctrl_c", "loss/icm")] == [100]
