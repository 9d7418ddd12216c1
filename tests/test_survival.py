"""Runs that survive (issue 12): stop signals, kill -9, damaged checkpoints, dead workers,
requeue under submitit, sweep re-runs, and logs that continue. Real subprocesses, no mocks."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from empower_rl import checkpoint
from empower_rl.checkpoint import Checkpointer
from empower_rl.config import ConfigError
from empower_rl.timing import Timer
from empower_rl.train import Clock, Every, ForceExit, run

from .conftest import ROOT, TINY, copy_run

# a small run that a signal can catch mid-way: 100 frames a batch, no evaluation
BASE = ("logger=csv", "progress=false", "reward=icm", "collector.num_envs=2", "collector.num_workers=2",
        "collector.frames_per_batch=100", "algorithm.epochs=1", "algorithm.minibatch_size=50",
        "evaluation.every_frames=null")
FAULTY = ("env.task=tests.faulty:FaultyFetchBox-v0", "env.backend=gymnasium")  # a gymnasium wrapper: that backend


def steps(run_dir: Path, name: str = "perf/frames_per_s") -> list[int]:
    path = run_dir / "csv" / "scalars" / f"{name}.csv"
    return [int(float(r.split(",")[0])) for r in path.read_text().split()] if path.exists() else []


def start(run_dir: Path, *overrides: str, multirun: bool = False) -> subprocess.Popen:
    args = [sys.executable, str(ROOT / "train.py"), *(["-m"] if multirun else []), *BASE, *overrides]
    if not multirun:
        args.append(f"hydra.run.dir={run_dir}")
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # its own process group: killpg reaches the workers


def wait_until(proc: subprocess.Popen, done, what: str, timeout: float = 300, poll: float = 0.2):
    """Poll ``done()`` until it returns something true (returned); fail if ``proc`` ends first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        result = done()
        if result:
            return result
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (rc {proc.returncode}) before {what}: " + proc.stderr.read()[-2000:])
        time.sleep(poll)
    proc.kill()
    raise AssertionError(f"no {what} within {timeout} s")


def wait_for_frames(proc: subprocess.Popen, run_dir: Path, frames: int, timeout: float = 300) -> int:
    def reached() -> int:
        done = max(steps(run_dir), default=0)
        return done if done >= frames else 0

    return wait_until(proc, reached, f"{frames} frames", timeout)


def read_until(proc: subprocess.Popen, text: str) -> str:
    """Read ``proc``'s stderr line by line until a line holds ``text``; return what was read.
    Plain blocking reads: a select() on the pipe misses lines already in the reader's buffer."""
    seen = ""
    for line in iter(proc.stderr.readline, ""):
        seen += line
        if text in line:
            return seen
    raise AssertionError(f"no {text!r} on stderr before it closed: {seen[-2000:]}")


def finish(proc: subprocess.Popen, timeout: float = 300) -> tuple[int, str]:
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def last_line(stderr: str) -> str:
    lines = [line for line in stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


def assert_one_frame_axis(run_dir: Path, total: int) -> None:
    """Every 100-frame batch logged exactly once, in order, up to ``total``."""
    assert steps(run_dir) == list(range(100, total + 1, 100))
    assert steps(run_dir, "loss/policy") == list(range(100, total + 1, 100))


# -- checkpoints -------------------------------------------------------------------------


def test_the_last_two_checkpoints_are_kept_and_a_damaged_one_falls_back(tmp_path):
    checkpoint.save(tmp_path, {"frames": 100, "w": torch.ones(3)})
    checkpoint.save(tmp_path, {"frames": 200, "w": torch.ones(3)})
    assert checkpoint.load(tmp_path / "checkpoints" / "previous.pt")["frames"] == 100
    assert checkpoint.load(tmp_path)["frames"] == 200
    last = tmp_path / "checkpoints" / "last.pt"
    last.write_bytes(last.read_bytes()[: last.stat().st_size // 2])  # a kill mid-write of a copy
    with pytest.warns(UserWarning, match=r"last.pt: .* is damaged; using previous.pt \(frame 100\)") as caught:
        assert checkpoint.load(tmp_path)["frames"] == 100
    assert len(caught) == 1
    prev = tmp_path / "checkpoints" / "previous.pt"
    prev.write_bytes(b"")
    with pytest.raises(ConfigError, match=rf"^resume={tmp_path}: no intact checkpoint \(last.pt: .*; previous.pt: "):
        checkpoint.load(tmp_path)


def test_a_checkpoint_with_a_bad_frame_count_is_not_used(tmp_path):
    checkpoint.save(tmp_path, {"frames": 100})
    checkpoint.save(tmp_path, {"frames": 200})
    torch.save({"frames": -3}, tmp_path / "checkpoints" / "last.pt")
    with pytest.warns(UserWarning, match="frame count -3"):
        assert checkpoint.load(tmp_path)["frames"] == 100


def test_non_finite_weights_are_never_written(tmp_path):
    checkpoint.save(tmp_path, {"frames": 100, "algorithm": {"w": torch.ones(2)}})
    with pytest.warns(UserWarning, match=r"not written at frame 200: algorithm.w is not finite"):
        assert checkpoint.save(tmp_path, {"frames": 200, "algorithm": {"w": torch.tensor([1.0, float("nan")])}}) is None
    assert checkpoint.load(tmp_path)["frames"] == 100
    assert not (tmp_path / "checkpoints" / "previous.pt").exists()  # the good one was not rotated away


def test_a_state_that_does_not_fit_is_refused_in_one_line_before_anything_is_loaded(tmp_path):
    net = torch.nn.Sequential(torch.nn.Linear(3, 2))
    before = {k: v.clone() for k, v in net.state_dict().items()}
    renamed = {"0.w": torch.zeros(2, 3), "0.bias": torch.zeros(2)}  # a module of an older version
    with pytest.raises(ConfigError, match=r"^resume=old: the checkpoint's reward state does not fit this code's reward: "
                       r"keys 1 missing \(0.weight\); 1 unexpected \(0.w\)\. It was written by another config"):
        checkpoint.restore(net, renamed, part="reward", source="resume=old")
    wider = {"0.weight": torch.zeros(4, 3), "0.bias": torch.zeros(4)}  # another env's sizes
    with pytest.raises(ConfigError, match=r"2 of another shape \(0.weight: \(4, 3\), here \(2, 3\)\)"):
        checkpoint.restore(net, wider, part="algorithm", source="resume=old")
    assert all(torch.equal(before[k], v) for k, v in net.state_dict().items())  # nothing loaded
    checkpoint.restore(net, {k: torch.ones_like(v) for k, v in before.items()}, part="reward", source="ok")
    assert all(torch.equal(v, torch.ones_like(v)) for v in net.state_dict().values())


@pytest.mark.slow
@pytest.mark.cli
def test_resuming_a_checkpoint_of_an_older_module_layout_is_one_line_and_changes_nothing(tmp_path):
    # another config is refused by its recorded run kind (config.check_resume); an older
    # version's reward with other buffer names (same config) only by its state's keys
    done = subprocess.run([sys.executable, "train.py", *TINY, "reward=icm", f"hydra.run.dir={tmp_path}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    last = tmp_path / "checkpoints" / "last.pt"
    state = torch.load(last, weights_only=False)
    key = next(k for k in state["reward"] if k.endswith(".weight"))
    state["reward"][key.replace(".weight", ".w")] = state["reward"].pop(key)
    torch.save(state, last)
    kept, rows = last.read_bytes(), steps(tmp_path, "loss/policy")
    done = subprocess.run([sys.executable, "train.py", *TINY, "reward=icm", f"hydra.run.dir={tmp_path}",
                           "collector.total_frames=300"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert last_line(done.stderr).startswith(f"error: resume={tmp_path}: the checkpoint's reward state does not fit "
                                             f"this code's reward: keys 1 missing ({key}); 1 unexpected (")
    assert last.read_bytes() == kept and steps(tmp_path, "loss/policy") == rows


@pytest.mark.slow
def test_a_truncated_last_checkpoint_resumes_from_the_one_before(make_cfg, tmp_path, tiny_run):
    run_dir = copy_run(tiny_run, tmp_path / "run")  # checkpoints at 100 (previous.pt) and 200 (last.pt)
    last = run_dir / "checkpoints" / "last.pt"
    last.write_bytes(last.read_bytes()[:1000])
    with pytest.warns(UserWarning, match=r"using previous.pt \(frame 100\)"):
        run(make_cfg(*TINY, "collector.total_frames=300"), run_dir=run_dir)  # resume=auto
    assert checkpoint.load(run_dir)["frames"] == 300
    # the row of frame 200 from the first attempt was dropped and written again: one axis
    assert [s for s in steps(run_dir, "loss/policy")] == [100, 200, 300]


def _pieces(replay: bool = True) -> tuple[torch.nn.Module, torch.nn.Module]:
    """A stand-in algorithm (with a replay buffer) and reward: what a Checkpointer saves."""
    from torchrl.data import LazyTensorStorage, ReplayBuffer

    algorithm, reward = torch.nn.Linear(2, 2), torch.nn.Linear(3, 1)
    algorithm.buffer = ReplayBuffer(storage=LazyTensorStorage(8)) if replay else None
    return algorithm, reward


def test_the_checkpointer_writes_each_frame_count_once_and_says_what_it_kept(tmp_path):
    from omegaconf import OmegaConf
    from tensordict import TensorDict

    algorithm, reward = _pieces()
    algorithm.buffer.extend(TensorDict({"x": torch.arange(4.0)}, [4]))
    cfg = OmegaConf.create({"seed": 3, "name": "s${seed}"})
    saver = Checkpointer(tmp_path, cfg, algorithm=algorithm, reward=reward, replay=True)
    assert saver.saved_at is None and saver.kept() == "no checkpoint written yet"
    timer = Timer()
    saver.save(100, timer=timer)
    last = tmp_path / "checkpoints" / "last.pt"
    assert saver.saved_at == 100 and saver.kept() == f"checkpoint {last} (frame 100)"
    assert set(timer.metrics()) == {"perf/checkpoint_s"}
    assert (tmp_path / "checkpoints" / "replay" / "frames").read_text() == "100"
    written = last.stat().st_mtime_ns
    saver.save(100)  # nothing new since: not written again, the one before not rotated away
    assert last.stat().st_mtime_ns == written and not (tmp_path / "checkpoints" / "previous.pt").exists()
    state = checkpoint.load(tmp_path)
    assert state["frames"] == 100 and state["config"] == {"seed": 3, "name": "s3"}  # resolved

    with torch.no_grad():
        algorithm.weight[0, 0] = float("nan")
    with pytest.warns(UserWarning, match="not written at frame 200"):
        saver.save(200)
    assert saver.saved_at == 100 and saver.kept() == f"checkpoint {last} (frame 100)"

    # restored into fresh pieces: from this run's own directory it counts as saved, from another's not
    for run_dir, saved_at in ((tmp_path, 100), (tmp_path / "other", None)):
        fresh, fresh_reward = _pieces()
        resumed = Checkpointer(run_dir, cfg, algorithm=fresh, reward=fresh_reward, replay=True)
        resumed.restore(state, source=str(tmp_path))
        assert resumed.saved_at == saved_at and len(fresh.buffer) == 4
        assert torch.equal(fresh.weight, state["algorithm"]["weight"])
        assert torch.equal(fresh_reward.weight, state["reward"]["weight"])
    written = last.stat().st_mtime_ns
    resumed = Checkpointer(tmp_path, cfg, algorithm=_pieces(replay=False)[0], reward=reward, replay=False)
    resumed.restore(state, source=str(tmp_path))
    resumed.save(100)  # a resumed run that stops before its first batch writes nothing
    assert last.stat().st_mtime_ns == written


def test_a_second_stop_signal_kills_the_workers_and_names_the_kept_checkpoint(tmp_path, capsys):
    class Worker:
        killed = False

        def kill(self) -> None:
            self.killed = True

    algorithm, reward = _pieces(replay=False)
    from omegaconf import OmegaConf

    saver = Checkpointer(tmp_path, OmegaConf.create(), algorithm=algorithm, reward=reward, replay=False)
    force_exit = ForceExit(saver)  # armed before the collector exists: nothing to kill yet
    force_exit(signal.SIGTERM)
    assert capsys.readouterr().err == "SIGTERM again: exiting now; no checkpoint written yet\n"
    saver.save(100)
    force_exit.collector = type("Collector", (), {"procs": [Worker(), Worker()]})()
    force_exit(signal.SIGUSR1)
    assert all(proc.killed for proc in force_exit.collector.procs)
    assert capsys.readouterr().err == (f"SIGUSR1 again: exiting now; checkpoint {tmp_path}/checkpoints/last.pt "
                                       "(frame 100)\n")


def test_frame_triggers_fire_once_per_period_passed():
    checkpoint_due, never = Every(300, start=0), Every(None, start=0)
    assert [f for f in range(100, 1300, 100) if checkpoint_due.due(f)] == [300, 600, 900, 1200]
    resumed = Every(300, start=450)  # a resumed run: the next multiple after its start
    assert [f for f in (500, 600, 650, 1000) if resumed.due(f)] == [600, 1000]
    assert not any(never.due(f) for f in range(0, 10_000, 100))


def test_checkpoint_clock(monkeypatch):
    now = {"t": 1000.0}
    monkeypatch.setattr(time, "monotonic", lambda: now["t"])
    clock, never = Clock(0.5), Clock(None)
    assert not clock.due()
    now["t"] += 29
    assert not clock.due()
    now["t"] += 2
    assert clock.due() and not clock.due()  # once per period
    now["t"] += 31
    assert clock.due()
    now["t"] += 1e6
    assert not never.due()


# -- signals -----------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.survival
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGUSR1])
def test_a_stop_signal_checkpoints_and_a_rerun_finishes_the_frames(tmp_path, sig):
    run_dir, total = tmp_path / "run", 1500
    cmd = (f"collector.total_frames={total}", "checkpoint_every_frames=100000")  # no periodic checkpoint
    proc = start(run_dir, *cmd)
    wait_for_frames(proc, run_dir, 300)
    os.kill(proc.pid, sig)  # the trainer alone, as `kill -TERM <pid>` does
    rc, err = finish(proc, timeout=60)
    assert rc == 128 + sig, err[-2000:]
    stopped = checkpoint.load(run_dir)["frames"]
    assert 300 <= stopped < total
    assert f"{sig.name}: stopped at frame {stopped}; checkpoint {run_dir}/checkpoints/last.pt" in last_line(err)
    assert "resume=auto" in last_line(err)
    assert max(steps(run_dir)) == stopped  # the logs were flushed up to the checkpoint
    rc, err = finish(start(run_dir, *cmd))  # the same command again: resume=auto continues it
    assert rc == 0, err[-2000:]
    assert checkpoint.load(run_dir)["frames"] == total
    assert_one_frame_axis(run_dir, total)


@pytest.mark.slow
@pytest.mark.survival
def test_a_second_signal_exits_at_once(tmp_path):
    run_dir = tmp_path / "run"
    # 2,000-frame batches take seconds: the second signal lands while the first waits for the
    # batch's end (with 100-frame batches the run could finish stopping in between)
    proc = start(run_dir, "collector.total_frames=100000", "collector.frames_per_batch=2000",
                 "checkpoint_every_frames=2000")
    wait_for_frames(proc, run_dir, 2000)
    # the row of frame 2000 is logged just before its checkpoint is written: wait for the file
    wait_until(proc, lambda: checkpoint.existing(run_dir), "a checkpoint", timeout=60, poll=0.05)
    os.kill(proc.pid, signal.SIGTERM)
    seen = read_until(proc, "stopping at the next batch")  # two signals sent at once coalesce
    os.kill(proc.pid, signal.SIGTERM)
    rc, err = finish(proc, timeout=30)
    assert rc == 128 + signal.SIGTERM, (seen + err)[-2000:]
    assert "SIGTERM again: exiting now; checkpoint" in err
    assert checkpoint.load(run_dir)["frames"] >= 2000  # the last periodic checkpoint stays intact


@pytest.mark.slow
@pytest.mark.survival
def test_kill_9_loses_at_most_one_checkpoint_period(tmp_path):
    run_dir, total, period = tmp_path / "run", 1500, 300
    cmd = (f"collector.total_frames={total}", f"checkpoint_every_frames={period}")
    proc = start(run_dir, *cmd)
    wait_for_frames(proc, run_dir, 700)
    os.killpg(proc.pid, signal.SIGKILL)  # trainer and workers, as a node failure would
    proc.wait(timeout=30)
    logged, kept = max(steps(run_dir)), checkpoint.load(run_dir)["frames"]
    print(f"kill -9 at {logged} logged frames: checkpoint at {kept}, {logged - kept} frames lost")
    assert 0 <= logged - kept <= period
    rc, err = finish(start(run_dir, *cmd))
    assert rc == 0, err[-2000:]
    assert_one_frame_axis(run_dir, total)  # the rows after the checkpoint were dropped, not duplicated


@pytest.mark.slow
@pytest.mark.survival
def test_a_live_run_refuses_a_second_naming_its_pid_and_its_kill_9_frees_the_dir(tmp_path):
    """One writer per run directory: a second start in the dir of a live run (here in the
    background, SIGINT ignored, as a script starts it) is refused in one line naming the
    holder's PID, before it writes anything; once the trainer is killed (kill -9, its workers
    left to die on their own), ``resume=auto`` continues there at once."""
    run_dir = tmp_path / "run"
    cmd = ("checkpoint_every_frames=100", "collector.total_frames=100000")
    proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), *BASE, *cmd, f"hydra.run.dir={run_dir}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        wait_until(proc, lambda: checkpoint.existing(run_dir), "a checkpoint")
        proc.send_signal(signal.SIGINT)  # ignored: it trains on
        config = run_dir / ".hydra" / "config.yaml"
        before = config.stat().st_mtime_ns
        second = subprocess.run([sys.executable, str(ROOT / "train.py"), *BASE, *cmd, f"hydra.run.dir={run_dir}"],
                                cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert second.returncode == 2 and second.stderr.strip() == (
            f"error: hydra.run.dir={run_dir}: process {proc.pid} is training in this run directory; wait for it or "
            f"stop it with kill {proc.pid} (SIGTERM checkpoints it), or choose another hydra.run.dir"), second.stderr
        assert config.stat().st_mtime_ns == before and proc.poll() is None
        os.kill(proc.pid, signal.SIGKILL)  # the trainer only
        proc.wait(timeout=30)
        kept = checkpoint.load(run_dir)["frames"]
        rc, err = finish(start(run_dir, "checkpoint_every_frames=100", f"collector.total_frames={kept + 200}"))
        assert rc == 0, err[-2000:]
        assert checkpoint.load(run_dir)["frames"] == kept + 200 and checkpoint.holder(run_dir) != proc.pid
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the killed trainer's workers, if any are left


# -- dead workers ------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.survival
@pytest.mark.parametrize("how,code", [("kill", "-9"), ("raise", "1")])
def test_a_dead_worker_stops_the_run_with_one_line(tmp_path, how, code):
    run_dir = tmp_path / "run"
    tic = time.monotonic()
    proc = start(run_dir, *FAULTY, "collector.total_frames=100000", "checkpoint_every_frames=100",
                 "+env.kwargs.fail_after=120", f"+env.kwargs.how={how}")
    rc, err = finish(proc, timeout=120)
    assert rc == 1, err[-2000:]
    line = last_line(err)
    assert line.startswith(f"error: collector worker ") and f"died (exit code {code}) at frame " in line, line
    frames = checkpoint.load(run_dir)["frames"]
    assert f"checkpoint {run_dir}/checkpoints/last.pt (frame {frames})" in line
    assert frames >= 100
    print(f"worker {how}: run stopped {time.monotonic() - tic:.1f} s after its start")
    assert time.monotonic() - tic < 120  # startup included; TorchRL notices the death within seconds


# -- requeue and sweep re-runs -------------------------------------------------------------


def _submitit_task(folder: Path) -> int | None:
    """The pid of the submitit task process (the one running train.py's job) under ``folder``."""
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"submitit.core._submit" in b" ".join(cmdline) and str(folder).encode() in b" ".join(cmdline):
            return int(proc.name)
    return None


@pytest.mark.slow
@pytest.mark.survival
def test_submitit_local_requeues_a_signalled_job_which_finishes_in_place(tmp_path):
    sweep, total = tmp_path / "sweep", 1200
    proc = start(sweep, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=20",
                 f"hydra.sweep.dir={sweep}", f"collector.total_frames={total}", "checkpoint_every_frames=100000",
                 "seed=0", multirun=True)
    job = sweep / "s0"
    wait_for_frames(proc, job, 300)
    task = _submitit_task(sweep / ".submitit")
    assert task is not None, "no submitit task process found"
    os.kill(task, signal.SIGUSR2)  # submitit's pre-timeout signal (Slurm's --signal), to the job alone
    rc, err = finish(proc, timeout=300)
    assert rc == 0, err[-2000:]
    logs = "".join(p.read_text() for p in sorted((sweep / ".submitit").rglob("*_log.*")))
    assert "SIGUSR2: stopped at frame" in logs and "Requeued job" in logs, logs[-3000:]
    assert checkpoint.load(job)["frames"] == total
    assert_one_frame_axis(job, total)


@pytest.mark.slow
@pytest.mark.survival
def test_a_sweep_rerun_skips_finished_jobs_and_continues_interrupted_ones(tmp_path):
    sweep = tmp_path / "sweep"
    cmd = ("seed=0,1", f"hydra.sweep.dir={sweep}", "collector.total_frames=300", "checkpoint_every_frames=100")
    rc, err = finish(start(sweep, *cmd, multirun=True))
    assert rc == 0, err[-2000:]
    # job 1 as a kill -9 after its checkpoint at 200 left it: previous.pt is the newest
    (sweep / "s1" / "checkpoints" / "last.pt").unlink()
    assert checkpoint.load(sweep / "s1")["frames"] == 200
    rc, err = finish(start(sweep, *cmd, multirun=True))
    assert rc == 0, err[-2000:]
    assert f"{sweep / 's0'}: already trained 300 frames (collector.total_frames=300); nothing to do" in err
    assert err.count("nothing to do") == 1
    assert checkpoint.load(sweep / "s1")["frames"] == 300
    assert steps(sweep / "s1", "loss/policy") == [100, 200, 300]


# -- logs ----------------------------------------------------------------------------------


def test_wandb_keeps_its_run_id_on_resume_and_honours_the_mode(tmp_path, monkeypatch):
    from empower_rl.logging import RunLogger

    monkeypatch.delenv("WANDB_MODE", raising=False)
    for start_frame in (0, 100):  # a run and its resumption
        logger = RunLogger(tmp_path, backends=["wandb"], mode="offline", total_frames=200,
                           start_frame=start_frame, progress=False)
        logger.log({"x": 1.0}, step=start_frame + 100)
        logger.close()
    run_id = (tmp_path / "wandb" / "run_id").read_text().strip()
    runs = sorted((tmp_path / "wandb").glob("offline-run-*"))
    assert len(runs) == 2 and all(f"-{run_id}" in r.name for r in runs)

    for env, mode in ((None, "disabled"), ("disabled", "offline")):  # WANDB_MODE wins when set
        if env:
            monkeypatch.setenv("WANDB_MODE", env)
        RunLogger(tmp_path / f"{mode}-{env}", backends=["wandb"], mode=mode, total_frames=1, progress=False).close()
        assert not (tmp_path / f"{mode}-{env}" / "wandb").exists()


def test_trim_csv_keeps_rows_up_to_the_checkpoint_frame(tmp_path):
    from empower_rl.logging import trim_csv

    path = tmp_path / "scalars" / "train" / "x.csv"
    path.parent.mkdir(parents=True)
    path.write_text("100,1.0\n200,2.0\n300,3.0\n")
    trim_csv(tmp_path / "scalars", 200)
    assert path.read_text() == "100,1.0\n200,2.0\n"
    trim_csv(tmp_path / "scalars", 0)
    assert path.read_text() == ""


def test_wandb_group_is_one_curve_and_the_name_carries_a_used_bound():
    from hydra import compose, initialize_config_dir

    from empower_rl.build import run_identity

    from .conftest import CONF

    def identity(*overrides):
        with initialize_config_dir(str(CONF), version_base="1.3"):
            return run_identity(compose("config", overrides=list(overrides), return_hydra_config=True))

    name, group, tags = identity("algorithm=sac", "reward=empowerment_icm", "bound=vlb", "logger.group=fig4_offpolicy")
    assert (name, group) == ("sac-empowerment_icm-vlb-fetch_box-s0", "fig4_offpolicy-sac-empowerment_icm-vlb")
    assert "figure:fig4_offpolicy" in tags
    name, group, _ = identity("reward=icm", "bound=vlb", "seed=3")  # icm does not read the bound
    assert (name, group) == ("ppo-icm-fetch_box-s3", "fetch_box-ppo-icm")
    _, group, _ = identity("experiment=fig3a_box", "reward=disagreement")
    assert group == "fig3a_box-ppo-disagreement"


@pytest.mark.parametrize("overrides", [
    ("algorithm=sac", "env=fetch_sphere", "reward=icm"),
    ("algorithm=ddpg_her", "env=fetch_pick_place", "reward=none"),
    ("reward=empowerment_diayn", "bound=vlb", "seed=2"),
    ("env=pr2_box", "reward=empowerment"),  # the env picks the bound
    ("method=her",),
    ("experiment=fig4_offpolicy",),
    ("reward=empowerment_icm_paper", "seed=1"),  # the same _target_s as the default's reward
    ("seed=1",),
], ids=lambda o: " ".join(o))
def test_a_run_composed_without_hydras_runtime_is_named_by_its_config(overrides):
    """``compose()`` without ``return_hydra_config`` (the tools: ``python -m
    empower_rl.analysis.bench``; the tests) leaves no Hydra choices to read: the name, group
    and tags come from the config itself, as the command line's would (issue 28: not
    ``ppo-none-...``); the experiment, which leaves no node of its own, is the one tag missing."""
    from hydra import compose, initialize_config_dir

    from empower_rl.build import run_identity

    from .conftest import CONF

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cli = run_identity(compose("config", overrides=list(overrides), return_hydra_config=True))
        bare = run_identity(compose("config", overrides=list(overrides)))
    assert bare[:2] == cli[:2]
    assert bare[2] == [t for t in cli[2] if not t.startswith("experiment:")]
    if overrides[0] == "algorithm=sac":
        assert bare[0] == "sac-icm-fetch_sphere-s0"


def test_a_config_that_no_option_fits_names_no_choice(tmp_path):
    import shutil

    from hydra import compose, initialize_config_dir

    from empower_rl.config import config_choice

    from .conftest import CONF

    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    (conf / "algorithm" / "ppo_big.yaml").write_text("defaults:\n  - ppo\n  - _self_\nhidden: [256, 256]\n")
    with initialize_config_dir(str(conf), version_base="1.3"):
        cfg = compose("config", overrides=["algorithm=sac", "+algorithm.extra=1"])
        ppo = compose("config", overrides=["algorithm=ppo_big"])
        neither = compose("config", overrides=["algorithm=ppo_big", "algorithm.hidden=[64]"])
    assert config_choice(cfg, "algorithm", conf) == "sac" and config_choice(cfg, "experiment", conf) is None
    # ppo and ppo_big: the same class; the one whose settings agree in more places, none on a tie
    assert config_choice(ppo, "algorithm", conf) == "ppo_big"
    assert config_choice(neither, "algorithm", conf) is None
    cfg.algorithm._target_ = "empower_rl.algorithms.base.Algorithm"
    assert config_choice(cfg, "algorithm", conf) is None


def test_the_slurm_launcher_asks_for_the_pre_timeout_signal_and_requeues(tmp_path):
    """conf/hydra/launcher/slurm.yaml composes over submitit's Slurm launcher, and the sbatch
    script submitit writes from it carries the time limit and the pre-timeout signal."""
    from hydra import compose, initialize_config_dir
    from submitit.slurm.slurm import _make_sbatch_string

    from .conftest import CONF

    with initialize_config_dir(str(CONF), version_base="1.3"):
        launcher = compose("config", overrides=["hydra/launcher=slurm"], return_hydra_config=True).hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.max_num_timeout > 0  # requeue on timeout (submitit's default 0 never requeues)
    assert 0 < launcher.signal_delay_s < 60 * launcher.timeout_min
    script = _make_sbatch_string(command="python train.py", folder=tmp_path, time=launcher.timeout_min,
                                 signal_delay_s=launcher.signal_delay_s, cpus_per_task=launcher.cpus_per_task)
    assert f"#SBATCH --signal=USR2@{launcher.signal_delay_s}" in script
    assert f"#SBATCH --time={launcher.timeout_min}" in script
