"""``run(cfg)``: the training loop, read top to bottom like the paper's algorithm.

    collect        a batch [num_envs, T] from the collector's worker processes
    add rewards    intrinsic rewards and their mix, in this process (DESIGN.md, data flow)
    update         the algorithm (algorithms/base.py): PPO trains the reward networks on the
                   batch, then its epochs; a replay learner stores the batch and trains both
                   on samples whose rewards it recomputes
    log            extrinsic return and success (the headline), losses, frames/s, and where the
                   batch's wall time went: perf/<phase>_s, perf/other_s (empower_rl/timing.py)
    checkpoint     every ``checkpoint_every_frames`` and ``checkpoint_every_minutes``, at the
                   end, and at the next batch after SIGTERM/SIGUSR1/SIGUSR2 (empower_rl.stopping)
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase

from empower_rl import checkpoint
from empower_rl.algorithms.base import Algorithm
from empower_rl.build import bound_used, build_pieces, env_config, keeps_replay, run_identity, seed_everything
from empower_rl.config import check_run_dir, validate
from empower_rl.diagnostics import manipulation_metrics
from empower_rl.errors import Interrupted, Stopped, WorkerDied
from empower_rl.envs import make_collector
from empower_rl.evaluate import Evaluator
from empower_rl.guards import check_finite
from empower_rl.logging import RunLogger
from empower_rl.stopping import StopSignals
from empower_rl.timing import Timer, breakdown, pop_phases


def episode_metrics(batch: TensorDictBase, success_key: str | None) -> dict[str, float]:
    """Extrinsic return and success of the episodes that ended in ``batch``."""
    nxt = batch.get("next")
    done = nxt.get("done").squeeze(-1)
    metrics = {"reward/extrinsic": float(nxt.get("extrinsic_reward").mean()),
               "reward/intrinsic": float(nxt.get("intrinsic_reward").mean())}
    if "intrinsic" in nxt.keys():
        for key, value in nxt.get("intrinsic").items():
            metrics[f"reward/intrinsic/{key}"] = float(value.float().mean())
    # how much interaction data the empowerment network gets (contact, grasp, moved, lifted)
    metrics.update(manipulation_metrics(batch))
    if done.any():
        metrics["train/episode_return"] = float(nxt.get("episode_reward")[done].mean())
        metrics["train/episodes"] = float(done.sum())
        if success_key:
            metrics["train/success_rate"] = float(nxt.get(success_key)[done].float().mean())
    return metrics


def update(batch: TensorDictBase, reward, algorithm: Algorithm, *, frames: int,
           timer: Timer | None = None) -> tuple[TensorDictBase, dict[str, float]]:
    """Intrinsic rewards on the collected batch (statistics folded in once per batch; timed as
    ``reward_compute`` on ``timer``), then the algorithm's update, which trains the reward
    networks too (``reward_data``) and reports its own phases (empower_rl/timing.py)."""
    # non-finite values stop the run where they first appear (guards.py), before a reward
    # or a loss reads them and before a NaN weight is ever checkpointed
    check_finite(batch, where="collected batch", frames=frames)
    with (timer or Timer())("reward_compute"):
        batch = reward.apply(batch, frames=frames)
    metrics = algorithm.update(batch, frames=frames)
    check_finite(metrics, where="losses", frames=frames, prefix="loss/")
    return batch, metrics


def resolve_resume(cfg: DictConfig, run_dir: Path) -> str | None:
    """The checkpoint to continue from: ``resume=auto`` is ``run_dir``'s own when it has one
    (a requeued job, a sweep re-run into the same directory), else a fresh start."""
    if cfg.resume == "auto":
        return str(run_dir) if checkpoint.existing(run_dir) is not None else None
    return cfg.resume


def run(cfg: DictConfig, run_dir: str | os.PathLike | None = None) -> dict[str, float]:
    """Train as ``cfg`` says, writing logs and checkpoints into ``run_dir``; return the last
    metrics. ``run_dir`` defaults to Hydra's output directory."""
    validate(cfg)
    run_dir = Path(run_dir or _hydra_run_dir())
    with checkpoint.hold(run_dir):  # one training process per run directory
        return _run(cfg, run_dir)


def _run(cfg: DictConfig, run_dir: Path) -> dict[str, float]:
    check_run_dir(run_dir, cfg.resume)
    resume = resolve_resume(cfg, run_dir)
    col, ev = cfg.collector, cfg.evaluation
    state = checkpoint.load(resume) if resume is not None else None
    frames = int(state["frames"]) if state is not None else 0
    if frames >= col.total_frames:  # a finished job of a re-run sweep or a requeue
        print(f"{run_dir}: already trained {frames} frames (collector.total_frames={col.total_frames}); "
              "nothing to do", file=sys.stderr, flush=True)
        return {}
    seed_everything(cfg.seed)
    env_cfg, reward, algorithm = build_pieces(cfg)
    added = env_config(cfg, note=True)[1]
    if added:
        print(f"{run_dir}: {added}", file=sys.stderr, flush=True)
    if state is not None:
        for module, part in ((algorithm, "algorithm"), (reward, "reward")):  # both fit, before either loads
            checkpoint.check_fits(module, state[part], part=part, source=f"resume={resume}")
        algorithm.load_state_dict(state["algorithm"])
        reward.load_state_dict(state["reward"])
        checkpoint.set_rng_state(state["rng"])
        if keeps_replay(cfg, algorithm):
            checkpoint.load_replay(resume, algorithm.buffer, frames=frames)
    del state
    saved_at = frames if resume is not None and Path(resume).resolve() == run_dir.resolve() else None

    def save() -> None:
        nonlocal saved_at
        if saved_at == frames:  # nothing new since the last checkpoint
            return
        path = checkpoint.save(run_dir, {"algorithm": algorithm.state_dict(), "reward": reward.state_dict(),
                                         "frames": frames, "rng": checkpoint.rng_state(),
                                         "config": OmegaConf.to_container(cfg, resolve=True)})
        if path is not None:
            saved_at = frames
            if keeps_replay(cfg, algorithm):
                checkpoint.save_replay(run_dir, algorithm.buffer, frames=frames)

    name, group, tags = run_identity(cfg)
    logger = RunLogger(
        run_dir, backends=list(cfg.logger.backends), mode=cfg.logger.get("mode", "offline"), name=name,
        project=cfg.logger.project, group=group, tags=tags,
        config={**OmegaConf.to_container(cfg, resolve=True), "bound_used": bound_used(cfg)},
        total_frames=frames + -(-(col.total_frames - frames) // col.frames_per_batch) * col.frames_per_batch,
        start_frame=frames, progress=cfg.progress,  # the bar's total: whole batches, as the collector collects
    )
    collector = evaluate = None
    signals = StopSignals(on_force=lambda signum: _force_exit(signum, collector, run_dir, saved_at))
    every = Every(cfg.checkpoint_every_frames, frames), Every(ev.every_frames, frames)
    clock = Clock(cfg.get("checkpoint_every_minutes"))
    tic, metrics = time.perf_counter(), {}
    mark = tic  # where the batch's wall time (perf/batch_s) starts: the previous batch's end
    with signals:  # through shutdown too: a second signal exits at once even if shutdown hangs
        try:
            with StopSignals.ignored():  # the workers leave the stop signals to this process
                collector = make_collector(
                    env_cfg, algorithm.policy, num_envs=col.num_envs, num_workers=col.num_workers,
                    frames_per_batch=col.frames_per_batch, total_frames=col.total_frames - frames,
                    seed=cfg.seed + frames, device=cfg.device, stagger=bool(col.get("stagger", False)),
                )
            evaluate = Evaluator(env_cfg, episodes=ev.episodes, seed=cfg.seed + 1) if ev.every_frames else None
            logger.open_progress()  # after the workers started: one bar, not broken by their start-up
            batches = iter(collector)
            while signals.received is None:
                timer = Timer()  # the batch's phases, perf/<phase>_s (empower_rl/timing.py)
                try:
                    batch = next(batches)  # collect
                except StopIteration:
                    break
                except (RuntimeError, ValueError) as err:
                    # TorchRL: "At least one process failed: worker 0 (exit code -9)"; or, when the
                    # failed worker has not exited yet as TorchRL checks it, multiprocessing's
                    # "Cannot close a process while it is still running" (a race under load)
                    which = dead_worker(err, collector)
                    if which is None:
                        raise
                    save()  # the networks are between updates: nothing trained is lost
                    raise WorkerDied(f"collector {which.replace(' (', ' died (', 1)} at frame {frames}; "
                                     f"{_kept(run_dir, saved_at)}; continue with resume=auto") from None
                collected = time.perf_counter()
                timer.add("collect", collected - tic)
                batch, metrics = update(batch.to(cfg.device), reward, algorithm, frames=frames, timer=timer)
                collector.update_policy_weights_()
                frames += batch.numel()
                toc = time.perf_counter()
                metrics.update(episode_metrics(batch, env_cfg.get("success_key")))
                metrics.update({"perf/frames_per_s": batch.numel() / (toc - tic), "perf/update_s": toc - collected})
                if evaluate is not None and (every[1].due(frames) or frames >= col.total_frames):
                    with timer("evaluation"):
                        metrics.update(evaluate(algorithm.policy))
                        if ev.get("video"):
                            logger.log_videos(evaluate.videos(algorithm.policy, run_dir / "videos", frames=frames),
                                              step=frames)
                timed = pop_phases(metrics)  # the algorithm's phases: logged with the breakdown below
                logger.log(metrics, step=frames)  # log
                logger.advance(batch.numel(), {k.split("/")[-1]: metrics[k] for k in PROGRESS if k in metrics})
                # checkpoint (both periods advance), after the log: a checkpoint never gets ahead of the logs
                if every[0].due(frames) | clock.due() or frames >= col.total_frames:
                    with timer("checkpoint"):
                        save()
                # the batch's time breakdown, its checkpoint included: one row per phase
                now = time.perf_counter()
                perf = breakdown(now - mark, timed, timer.metrics())
                mark = now
                logger.log(perf, step=frames)
                metrics.update(perf)
                tic = time.perf_counter()
            save()  # the end, or the stop signal's safe point
        except KeyboardInterrupt:
            save()  # an interrupted run keeps every frame it trained on
            raise Interrupted(f"interrupted at frame {frames}; checkpoint saved, continue with resume={run_dir}") from None
        finally:
            if collector is not None:
                collector.shutdown()
            logger.close()
            if evaluate is not None:
                evaluate.close()
    if signals.received is not None:
        print(f"{signals.name}: stopped at frame {frames}; {_kept(run_dir, saved_at)}; continue with "
              f"resume=auto in the same run directory", file=sys.stderr, flush=True)
        signals.chain()  # a launcher's own handler (submitit: requeue this job)
        raise Stopped(signals.received)
    return metrics


def _kept(run_dir: Path, saved_at: int | None) -> str:
    last = checkpoint.existing(run_dir)
    if last is None:
        return "no checkpoint written yet"
    return f"checkpoint {last}" + (f" (frame {saved_at})" if saved_at is not None else "")


def _force_exit(signum: int, collector, run_dir: Path, saved_at: int | None) -> None:
    """The second stop signal: kill the workers, say what is kept; the caller exits."""
    for proc in getattr(collector, "procs", ()):
        with contextlib.suppress(Exception):
            proc.kill()
    print(f"{signal.Signals(signum).name} again: exiting now; {_kept(run_dir, saved_at)}",
          file=sys.stderr, flush=True)


def dead_worker(err: Exception, collector, wait_s: float = 30.0) -> str | None:
    """``"worker i (exit code c)"`` when ``err`` is a collector's report of a failed worker
    process, else None. TorchRL names the worker itself; when its check raced the worker's
    exit, wait for the workers to end and read their exit codes here."""
    text = str(err)
    if isinstance(err, RuntimeError) and "process failed" in text:
        return text.split(": ", 1)[-1].split(". ")[0]
    if not (isinstance(err, ValueError) and "still running" in text):
        return None
    procs = list(getattr(collector, "procs", []))
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        failed = [(i, p.exitcode) for i, p in enumerate(procs) if p.exitcode not in (None, 0)]
        if failed:
            return f"worker {failed[0][0]} (exit code {failed[0][1]})"
        time.sleep(0.1)
    return None


class Clock:
    """``due()`` is true once each ``minutes`` of wall time (never when ``minutes`` is None)."""

    def __init__(self, minutes: float | None) -> None:
        self.period = None if minutes is None else 60.0 * float(minutes)
        self.next = None if self.period is None else time.monotonic() + self.period

    def due(self) -> bool:
        if self.next is None or time.monotonic() < self.next:
            return False
        self.next = time.monotonic() + self.period
        return True


PROGRESS = ("train/episode_return", "train/success_rate", "eval/success_rate")


class Every:
    """``due(frames)`` is true once each time ``frames`` passes a multiple of ``period``."""

    def __init__(self, period: int | None, start: int) -> None:
        self.period = period
        self.next = (start // period + 1) * period if period else None

    def due(self, frames: int) -> bool:
        if self.next is None or frames < self.next:
            return False
        self.next = (frames // self.period + 1) * self.period
        return True


def _hydra_run_dir() -> str:
    from hydra.core.hydra_config import HydraConfig

    return HydraConfig.get().runtime.output_dir
