"""End-to-end: tiny training runs, checkpoints and resume, seeding, and the command line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from empower_rl import checkpoint
from empower_rl.app import refuse_bad_input
from empower_rl.config import ConfigError, group_options, preflight
from empower_rl.train import run

from .conftest import CONF, ROOT, TINY, refused


def scalars(run_dir: Path, name: str) -> list[tuple[int, float]]:
    rows = (run_dir / "csv" / "scalars" / f"{name}.csv").read_text().split()
    return [(int(s), float(v)) for s, v in (r.split(",") for r in rows)]


def test_tiny_run_trains_logs_and_checkpoints(tiny_run_and_metrics):
    tiny_run, metrics = tiny_run_and_metrics  # tests/conftest.py: one tiny run per session
    assert metrics["perf/frames_per_s"] > 0
    assert 0.0 <= metrics["eval/success_rate"] <= 1.0  # the last batch always evaluates
    assert [s for s, _ in scalars(tiny_run, "eval/episode_return")] == [200]
    assert [s for s, _ in scalars(tiny_run, "loss/policy")] == [100, 200]
    state = checkpoint.load(tiny_run)
    assert state["frames"] == 200
    assert {"algorithm", "reward", "rng", "config"} <= state.keys()
    assert any(k.startswith("policy") for k in state["algorithm"])


def test_each_batch_logs_where_its_wall_time_went(tiny_run_and_metrics):
    """PPO's batches (debug=tiny: 100 and 200, a checkpoint after each, an evaluation at 200)
    log every phase that ran (empower_rl/timing.py), and the phases with ``other`` make up the
    batch's wall time: none overlaps another (``other`` >= 0) and they leave little out."""
    from empower_rl.timing import PHASES

    tiny_run, metrics = tiny_run_and_metrics
    perf = {p.stem: dict(scalars(tiny_run, f"perf/{p.stem}")) for p in (tiny_run / "csv/scalars/perf").glob("*.csv")}
    logged = {phase: sorted(perf[f"{phase}_s"]) for phase in PHASES if f"{phase}_s" in perf}
    assert logged == {"collect": [100, 200], "reward_compute": [100, 200], "reward_train": [100, 200],
                      "policy_update": [100, 200], "evaluation": [200], "checkpoint": [100, 200]}
    for step, batch_s in perf["batch_s"].items():
        phases = {phase: perf[f"{phase}_s"][step] for phase in logged if step in perf[f"{phase}_s"]}
        assert all(s >= 0 for s in phases.values()), (step, phases)
        assert sum(phases.values()) + perf["other_s"][step] == pytest.approx(batch_s, rel=1e-9)
        assert 0 <= perf["other_s"][step] < 0.5 * batch_s, (step, perf["other_s"][step], phases)
        # the older metrics, from their own time stamps, fit inside the batch
        busy = perf["collect_s"][step] + perf["update_s"][step]
        assert busy == pytest.approx(100 / perf["frames_per_s"][step])
        assert busy + phases.get("evaluation", 0) + phases["checkpoint"] <= batch_s
        assert phases["reward_compute"] + phases["reward_train"] + phases["policy_update"] <= perf["update_s"][step]
    assert metrics["perf/batch_s"] == perf["batch_s"][200]  # run returns the last batch's breakdown too


@pytest.mark.slow
def test_resume_continues_from_the_checkpoint_frame_counter(make_cfg, tmp_path, tiny_run):
    first = tiny_run  # resume= reads it; the resumed run writes its own directory
    saved = checkpoint.load(first)
    resumed = tmp_path / "resumed"
    run(make_cfg(*TINY, "collector.total_frames=400", f"resume={first}"), run_dir=resumed)
    # only the remaining 200 frames were collected, logged after the checkpoint's counter
    assert [s for s, _ in scalars(resumed, "loss/policy")] == [300, 400]
    after = checkpoint.load(resumed)
    assert after["frames"] == 400
    # it started from the saved weights, not fresh ones: training moved them from there
    key = next(k for k in saved["algorithm"] if k.endswith("weight") and "policy" in k)
    fresh = run_dir_weights(make_cfg, tmp_path / "fresh", key)
    assert not torch.equal(saved["algorithm"][key], fresh)


def run_dir_weights(make_cfg, run_dir, key):
    run(make_cfg(*TINY, "collector.total_frames=100", "seed=1"), run_dir=run_dir)
    return checkpoint.load(run_dir)["algorithm"][key]


@pytest.fixture
def terminal_ctrl_c():
    """SIGINT as in a terminal: Python's default handler, which raises KeyboardInterrupt (a
    pytest-xdist worker, for one, starts with SIGINT ignored); restored afterwards."""
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.slow
def test_ctrl_c_inside_an_update_checkpoints_the_whole_batch_and_resumes_in_place(make_cfg, tmp_path, monkeypatch,
                                                                                  terminal_ctrl_c):
    """Ctrl-C (a real SIGINT) while the first update runs: the update finishes, the batch is
    counted and logged, then the run stops with a checkpoint of 100 frames whose weights are
    the uninterrupted run's after one batch (not an update's weights under frame 0)."""
    import signal

    from empower_rl.algorithms.ppo import PPO
    from empower_rl.errors import Interrupted

    calls = {"n": 0}
    original = PPO.update

    def update_interrupted(self, batch, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            os.kill(os.getpid(), signal.SIGINT)  # delivered inside the update, before its epochs
        return original(self, batch, **kwargs)

    monkeypatch.setattr(PPO, "update", update_interrupted)
    cfg = make_cfg(*TINY, "collector.total_frames=300", "checkpoint_every_frames=1000")
    with pytest.raises(Interrupted, match="interrupted at frame 100"):
        run(cfg, run_dir=tmp_path)
    assert calls["n"] == 1
    saved = checkpoint.load(tmp_path)
    assert saved["frames"] == 100
    assert [s for s, _ in scalars(tmp_path, "loss/policy")] == [100]  # the log holds what the checkpoint counts
    monkeypatch.setattr(PPO, "update", original)
    run(make_cfg(*TINY, "collector.total_frames=100", "checkpoint_every_frames=1000"), run_dir=tmp_path / "one")
    one = checkpoint.load(tmp_path / "one")["algorithm"]
    assert all(torch.equal(saved["algorithm"][k], one[k]) for k in one if isinstance(one[k], torch.Tensor))
    with pytest.raises(ConfigError, match="already holds a run"):  # resume=null: always fresh,
        run(make_cfg(*TINY, "collector.total_frames=300", "resume=null"), run_dir=tmp_path)  # never over it
    run(cfg, run_dir=tmp_path)  # resume=auto (the default) continues the run in its directory
    assert checkpoint.load(tmp_path)["frames"] == 300
    assert [s for s, _ in scalars(tmp_path, "loss/policy")] == [100, 200, 300]


def test_ctrl_c_is_held_to_the_end_of_the_block_and_a_second_one_exits_at_once(terminal_ctrl_c):
    import signal
    import textwrap

    from empower_rl.stopping import interrupt_held

    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupt_held():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("after the signal")  # the block goes on
    assert done == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    with interrupt_held():  # no signal: nothing raised
        pass
    script = textwrap.dedent("""
        import os, signal, sys
        from empower_rl.stopping import interrupt_held
        signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal
        with interrupt_held(on_force=lambda s: print("forced", s, flush=True)):
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            print("not reached", flush=True)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 128 + signal.SIGINT
    assert proc.stdout.split() == ["forced", str(int(signal.SIGINT))]


@pytest.mark.slow
def test_same_seed_same_run(make_cfg, tmp_path, tiny_run):
    a, b, c = tiny_run, tmp_path / "b", tmp_path / "c"  # a: seed 0, trained earlier in the session
    run(make_cfg(*TINY, "seed=0"), run_dir=b)
    run(make_cfg(*TINY, "seed=4"), run_dir=c)
    wa, wb, wc = (checkpoint.load(d)["algorithm"] for d in (a, b, c))
    assert all(torch.equal(wa[k], wb[k]) for k in wa if isinstance(wa[k], torch.Tensor))
    assert not all(torch.equal(wa[k], wc[k]) for k in wa if isinstance(wa[k], torch.Tensor))
    assert scalars(a, "reward/extrinsic") == scalars(b, "reward/extrinsic")


def train(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "train.py"), *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize(
    "override,message",
    [
        ("env=fetch_bx", "env=fetch_bx: no such env; choose one of"),
        ("algorithm=dqn", "algorithm=dqn: no such algorithm; choose one of"),
        ("collector.total_frames=0", "collector.total_frames=0: must be a positive integer"),
        ("collector.total_frames=-100", "collector.total_frames=-100: must be a positive integer"),
        ("collector.num_envs=5", "collector.num_envs=5: must be divisible by collector.num_workers=2"),
        ("resume=/no/such/run", "resume=/no/such/run: no such checkpoint"),
    ],
)
def test_bad_input_gets_one_line_and_writes_nothing(tmp_path, override, message, capsys):
    """The command line's refusal in this process; tests/test_cli.py runs one in a real process."""
    run_dir = tmp_path / "run"
    assert message in refused(refuse_bad_input, [override, f"hydra.run.dir={run_dir}"], capsys)
    assert not run_dir.exists()


def test_existing_run_is_never_overwritten(tmp_path, capsys):
    checkpoint.save(tmp_path, {"frames": 7})
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert "already holds a run" in refused(refuse_bad_input, [f"hydra.run.dir={tmp_path}", "resume=null"], capsys)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    assert checkpoint.load(tmp_path)["frames"] == 7


@pytest.mark.slow
@pytest.mark.cli
def test_two_processes_never_train_in_one_run_dir(make_cfg, tmp_path):
    """While one process trains in a run dir (the lock is held), a second start there is
    refused in one line naming the holder's PID, before it writes anything; once the first
    ends, the dir is free."""
    with checkpoint.hold(tmp_path):
        result = train(f"hydra.run.dir={tmp_path}", *TINY)
        assert result.returncode == 2, result.stderr[-2000:]
        assert result.stderr.strip() == (
            f"error: hydra.run.dir={tmp_path}: process {os.getpid()} is training in this run directory; wait for "
            f"it or stop it with kill {os.getpid()} (SIGTERM checkpoints it), or choose another hydra.run.dir")
        with pytest.raises(ConfigError, match="this process is training"):
            run(make_cfg(*TINY), run_dir=tmp_path)  # the same process, another open: refused too
    assert [p.name for p in tmp_path.iterdir()] == [checkpoint.LOCK]  # the lock's file only: nothing else written
    run(make_cfg(*TINY), run_dir=tmp_path)  # released: the run goes ahead
    assert checkpoint.existing(tmp_path) is not None


def test_a_refusal_inside_the_lock_leaves_the_run_dir_as_it_was(tmp_path):
    """A ConfigError raised while building (after the lock was taken) removes the lock file and
    the directory the lock made, and keeps a lock file and a directory that were there before."""
    fresh = tmp_path / "fresh"
    with pytest.raises(ConfigError, match="bad pairing"):
        with checkpoint.hold(fresh):
            assert (fresh / checkpoint.LOCK).exists()
            raise ConfigError("bad pairing")
    assert not fresh.exists()
    with checkpoint.hold(tmp_path):
        pass  # a run held it once: its lock file stays
    with pytest.raises(ConfigError):
        with checkpoint.hold(tmp_path):
            raise ConfigError("bad pairing")
    assert [p.name for p in tmp_path.iterdir()] == [checkpoint.LOCK]
    with pytest.raises(RuntimeError):  # a crash while training leaves everything where it is
        with checkpoint.hold(fresh):
            raise RuntimeError("crash")
    assert [p.name for p in fresh.iterdir()] == [checkpoint.LOCK]


@pytest.mark.cli
def test_command_line_single_run_and_multirun(tmp_path):
    tiny = [t for t in TINY if not t.startswith("logger")]
    single = tmp_path / "single"
    result = train(*tiny, "logger=wandb", f"hydra.run.dir={single}")
    assert result.returncode == 0, result.stderr[-2000:]
    assert (single / "csv" / "scalars" / "train" / "episode_return.csv").exists()
    assert list((single / "wandb").glob("offline-run-*")), "no offline W&B run"
    assert (single / ".hydra" / "config.yaml").exists()

    sweep = tmp_path / "sweep"
    result = train("-m", *tiny, "seed=0,1", f"hydra.sweep.dir={sweep}")
    assert result.returncode == 0, result.stderr[-2000:]
    for job in ("s0", "s1"):  # named by what differs (config.sweep_subdir)
        assert checkpoint.load(sweep / job)["frames"] == 200


def test_hydra_flags_reach_hydra_and_options_are_still_checked(tmp_path):
    """``--cfg job``, ``--info``, ``--help`` print and run nothing: preflight lets them through
    (an existing run dir is no reason to refuse them) but still names a bad option."""
    checkpoint.save(tmp_path, {"frames": 7})
    preflight(["--cfg", "job", f"hydra.run.dir={tmp_path}"])
    preflight(["--info", f"hydra.run.dir={tmp_path}"])
    with pytest.raises(ConfigError, match="experiment=figure9: no such experiment"):
        preflight(["--cfg", "job", "experiment=figure9"])


@pytest.mark.cli
def test_cfg_job_prints_the_composed_config():
    result = train("--cfg", "job", "experiment=figure3e_her")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "frames_per_batch: 3000" in result.stdout and "DDPGHER" in result.stdout


def test_figure3e_her_sweeps_ten_seeds_with_the_papers_her_setup():
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("config", overrides=["experiment=figure3e_her"], return_hydra_config=True)
    assert cfg.hydra.sweeper.params.seed == "range(10)"
    assert cfg.collector.num_envs == 60 and cfg.collector.num_workers == 2  # 2 MPI x 30 envs
    steps_per_cycle = cfg.algorithm.updates_per_frame * cfg.collector.frames_per_batch
    assert round(steps_per_cycle) == 40 and cfg.algorithm.batch_size == 512


def test_an_experiment_setting_the_algorithm_lacks_gets_one_line(tmp_path):
    """An experiment file that sets PPO's epochs, run with algorithm=sac: named, not a traceback."""
    import shutil

    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    (conf / "experiment" / "ppo_knobs.yaml").write_text("# @package _global_\nalgorithm:\n  epochs: 2\n")
    with pytest.raises(ConfigError) as err:
        preflight(["experiment=ppo_knobs", "algorithm=sac", f"hydra.run.dir={tmp_path / 'run'}"], conf_dir=conf)
    message = str(err.value)
    assert message.startswith("algorithm.epochs: not a setting of algorithm=sac, which accepts hidden, lr")
    assert "(experiment=ppo_knobs is selected)" in message and "\n" not in message
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("algorithm", group_options("algorithm"))
def test_smoke_takes_every_algorithm_with_its_own_small_settings(algorithm, tmp_path):
    """experiment=smoke (debug=tiny) passes with each algorithm, and sets that algorithm's own
    small knobs (conf/debug/algorithm/tiny_<algorithm>.yaml), never another's."""
    preflight(["experiment=smoke", f"algorithm={algorithm}", f"hydra.run.dir={tmp_path / 'run'}"])
    with initialize_config_dir(str(CONF), version_base="1.3"):
        full = compose("config", overrides=[f"algorithm={algorithm}"])
        smoke = compose("config", overrides=["experiment=smoke", f"algorithm={algorithm}"])
    changed = {k for k in full.algorithm if full.algorithm[k] != smoke.algorithm[k]}
    assert changed and set(smoke.algorithm) == set(full.algorithm), changed
    assert smoke.collector.total_frames < full.collector.total_frames


def test_tensorboard_takes_the_nested_config_as_dotted_scalars(tmp_path):
    """``logger=tensorboard`` opens with the run's nested config (TensorBoard's hparams take
    scalars only: it raised ``ValueError`` at the start of every run before) and writes events."""
    from empower_rl.logging import RunLogger, flat_scalars

    config = {"algorithm": {"lr": 3e-4, "hidden": [64, 64], "clip": None}, "seed": 0, "env": {"name": "fetch_box"}}
    assert flat_scalars(config) == {"algorithm.lr": 3e-4, "algorithm.hidden": "[64, 64]", "algorithm.clip": "None",
                                    "seed": 0, "env.name": "fetch_box"}
    logger = RunLogger(tmp_path, backends=["tensorboard"], config=config, total_frames=10, progress=False)
    logger.log({"train/loss": 1.0}, step=5)
    logger.close()
    assert list((tmp_path / "tensorboard").rglob("events.out.tfevents.*")), "no TensorBoard events"
