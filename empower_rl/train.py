"""``run(cfg)``: the training loop, read top to bottom like the paper's algorithm.

    collect            a batch [num_envs, T] from the collector's worker processes; beside it,
                       in a thread, the reward training PPO's last update left (its
                       overlap_reward_train, the default: the workers do not use those networks)
    rewards + update   intrinsic rewards and their mix, in this process (DESIGN.md, data flow),
                       then the algorithm (algorithms/base.py): PPO's epochs (with
                       overlap_reward_train=false, the reward networks' training before them); a replay learner
                       stores the batch and trains both on samples whose rewards it recomputes
    evaluate           the deterministic policy, every ``evaluation.every_frames`` and at the end
    log                extrinsic return and success (the headline), losses, frames/s, and where
                       the batch's wall time went: perf/<phase>_s, perf/other_s (timing.py)
    checkpoint         every ``checkpoint_every_frames`` and ``checkpoint_every_minutes``, at the
                       end, and at the next batch after SIGTERM/SIGUSR1/SIGUSR2 (stopping.py),
                       through a :class:`~empower_rl.checkpoint.Checkpointer` that knows what it
                       saved when

The pieces come from empower_rl.build; the errors that end a run are in empower_rl.errors.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase

from empower_rl import checkpoint
from empower_rl.algorithms.base import Algorithm
from empower_rl.build import bound_used, build_pieces, env_config, keeps_replay, run_identity, seed_everything
from empower_rl.checkpoint import Checkpointer
from empower_rl.config import check_run_dir, validate
from empower_rl.diagnostics import manipulation_metrics
from empower_rl.errors import Interrupted, Stopped, WorkerDied
from empower_rl.envs import make_collector
from empower_rl.evaluate import Evaluator
from empower_rl.guards import check_finite
from empower_rl.keys import EPISODE_REWARD, EXTRINSIC_REWARD, INTRINSIC, INTRINSIC_REWARD
from empower_rl.logging import RunLogger
from empower_rl.stopping import StopSignals, interrupt_held
from empower_rl.timing import Timer, breakdown, pop_phases


def run(cfg: DictConfig, run_dir: str | os.PathLike | None = None) -> dict[str, float]:
    """Train as ``cfg`` says, writing logs and checkpoints into ``run_dir``; return the last
    metrics. ``run_dir`` defaults to Hydra's output directory."""
    validate(cfg)
    run_dir = Path(run_dir or _hydra_run_dir())
    with checkpoint.hold(run_dir):  # one training process per run directory
        return _run(cfg, run_dir)


def _run(cfg: DictConfig, run_dir: Path) -> dict[str, float]:
    col, ev = cfg.collector, cfg.evaluation
    resume, state = resume_from(cfg, run_dir)
    frames = int(state["frames"]) if state is not None else 0
    if frames >= col.total_frames:  # a finished job of a re-run sweep or a requeue
        print(f"{run_dir}: already trained {frames} frames (collector.total_frames={col.total_frames}); "
              "nothing to do", file=sys.stderr, flush=True)
        return {}
    env_cfg, reward, algorithm, saver = build_run(cfg, run_dir, state, source=resume)
    del state
    logger = open_logger(cfg, run_dir, frames=frames)
    checkpoint_due, eval_due = Every(cfg.checkpoint_every_frames, frames), Every(ev.every_frames, frames)
    checkpoint_clock = Clock(cfg.get("checkpoint_every_minutes"))
    force_exit = ForceExit(saver)  # the second stop signal: kill the workers, say what is kept
    signals = StopSignals(on_force=force_exit)
    collector = evaluate = None
    metrics: dict[str, float] = {}
    tic = mark = time.perf_counter()  # mark: where a batch's wall time (perf/batch_s) starts
    with signals:  # through shutdown too: a second signal exits at once even if shutdown hangs
        try:
            collector = force_exit.collector = start_collector(cfg, env_cfg, algorithm, frames=frames)
            evaluate = (Evaluator(env_cfg, episodes=ev.episodes, seed=cfg.seed + 1, sampled=ev.get("sampled", True))
                        if ev.every_frames else None)
            if evaluate is not None and col.get("exact_resume", False):
                # the uninterrupted run's next start states: its evaluations so far, not this process's
                evaluate.calls = scheduled_evaluations(frames, every=ev.every_frames, batch=col.frames_per_batch)
            logger.open_progress()  # after the workers started: one bar, not broken by their start-up
            batches = iter(collector)
            while signals.received is None:
                timer = Timer()  # the batch's phases, perf/<phase>_s (empower_rl/timing.py)
                # -- collect (beside it, the reward training the last update deferred)
                batch, collected = collect_beside(batches, collector, saver, algorithm, logger, frames=frames,
                                                  timer=timer, since=tic)
                if batch is None:
                    break
                # Ctrl-C from here waits for the batch's end: a checkpoint holds whole updates
                # under the frames they trained on (a second Ctrl-C exits at once)
                with interrupt_held(on_force=force_exit):
                    # -- rewards + update
                    batch, metrics = update(batch.to(cfg.device), reward, algorithm, frames=frames, timer=timer,
                                            threads=cfg.get("update_threads"))
                    frames += batch.numel()
                    last = frames >= col.total_frames
                    # a checkpoint due (both periods advance)? then what the update deferred is done now
                    save = checkpoint_due.due(frames) | checkpoint_clock.due() or last
                    if save:
                        metrics.update(settle(algorithm, timer))
                    collector.update_policy_weights_()
                    metrics.update(batch_metrics(batch, env_cfg, tic=tic, collected=collected))
                    # -- evaluate
                    if evaluate is not None and (eval_due.due(frames) or last):
                        metrics.update(evaluation(evaluate, algorithm.policy, logger, timer=timer, frames=frames,
                                                  videos=run_dir / "videos" if ev.get("video") else None))
                    # -- log
                    timed = pop_phases(metrics)  # the algorithm's phases: logged with the breakdown below
                    logger.log(metrics, step=frames)
                    logger.advance(batch.numel(), {k.split("/")[-1]: metrics[k] for k in PROGRESS if k in metrics})
                    # -- checkpoint, after the log: a checkpoint never gets ahead of the logs
                    if save:
                        saver.save(frames, timer=timer)
                    # the batch's time breakdown, its checkpoint included: one row per phase
                    mark = log_breakdown(logger, metrics, timed, timer, since=mark, frames=frames)
                    tic = time.perf_counter()
            if late := settle(algorithm, Timer()):  # a stop signal's safe point: the deferred work first
                logger.log(late, step=frames)
            saver.save(frames)  # the end, or the stop signal's safe point
        except KeyboardInterrupt:
            if late := settle(algorithm, Timer()):  # the checkpoint's networks trained on every frame it counts
                logger.log(late, step=frames)
            saver.save(frames)  # an interrupted run keeps every frame it trained on
            raise Interrupted(f"interrupted at frame {frames}; checkpoint saved, continue with resume={run_dir}") from None
        finally:
            shut_down(collector, logger, evaluate)
    if signals.received is not None:
        print(f"{signals.name}: stopped at frame {frames}; {saver.kept()}; continue with "
              f"resume=auto in the same run directory", file=sys.stderr, flush=True)
        signals.chain()  # a launcher's own handler (submitit: requeue this job)
        raise Stopped(signals.received)
    return metrics


# -- setup and teardown ------------------------------------------------------------------


def resume_from(cfg: DictConfig, run_dir: Path) -> tuple[str | None, dict | None]:
    """The checkpoint to continue from and its state, (None, None) for a fresh start:
    ``resume=auto`` is ``run_dir``'s own when it has one (a requeued job, a sweep re-run into
    the same directory); ``resume=null`` refuses a ``run_dir`` that holds a run."""
    check_run_dir(run_dir, cfg.resume)
    resume = cfg.resume
    if resume == "auto":
        resume = str(run_dir) if checkpoint.existing(run_dir) is not None else None
    return resume, checkpoint.load(resume) if resume is not None else None


def build_run(cfg: DictConfig, run_dir: Path, state: dict | None, *, source: str | None):
    """The run's env config, reward pipeline, algorithm and checkpointer, seeded by
    ``cfg.seed``, restored from ``state`` (the checkpoint ``resume=source`` named) if given."""
    seed_everything(cfg.seed)
    env_cfg, reward, algorithm = build_pieces(cfg)
    if added := env_config(cfg, note=True)[1]:
        print(f"{run_dir}: {added}", file=sys.stderr, flush=True)
    saver = Checkpointer(run_dir, cfg, algorithm=algorithm, reward=reward, replay=keeps_replay(cfg, algorithm))
    if state is not None:
        saver.restore(state, source=source)
    return env_cfg, reward, algorithm, saver


def open_logger(cfg: DictConfig, run_dir: Path, *, frames: int) -> RunLogger:
    """The run's logger (CSV, and W&B / TensorBoard as ``cfg.logger`` says), named by
    :func:`~empower_rl.build.run_identity`, continuing at ``frames``."""
    col = cfg.collector
    name, group, tags = run_identity(cfg)
    return RunLogger(
        run_dir, backends=list(cfg.logger.backends), mode=cfg.logger.get("mode", "offline"), name=name,
        project=cfg.logger.project, group=group, tags=tags,
        config={**OmegaConf.to_container(cfg, resolve=True), "bound_used": bound_used(cfg)},
        total_frames=frames + -(-(col.total_frames - frames) // col.frames_per_batch) * col.frames_per_batch,
        start_frame=frames, progress=cfg.progress,  # the bar's total: whole batches, as the collector collects
    )


def start_collector(cfg: DictConfig, env_cfg: dict, algorithm: Algorithm, *, frames: int):
    """The collector of the frames left after ``frames``, its workers started with the stop
    signals ignored (they leave them to this process, empower_rl.stopping)."""
    col = cfg.collector
    # exact_resume: the seed of the run, each episode seeded by its index (batched.BatchedEnv);
    # otherwise a resumed collector is seeded anew with seed + frames
    exact = bool(col.get("exact_resume", False))
    with StopSignals.ignored():
        return make_collector(
            env_cfg, algorithm.policy, num_envs=col.num_envs, num_workers=col.num_workers,
            frames_per_batch=col.frames_per_batch, total_frames=col.total_frames - frames,
            seed=cfg.seed if exact else cfg.seed + frames, device=cfg.device,
            stagger=bool(col.get("stagger", False)), episode_seeds=exact, steps_done=frames // col.num_envs,
        )


def shut_down(collector, logger: RunLogger, evaluate: Evaluator | None) -> None:
    """Stop the workers, flush and close the logs, close the evaluation envs."""
    if collector is not None:
        collector.shutdown()
    logger.close()
    if evaluate is not None:
        evaluate.close()


class ForceExit:
    """The second stop signal's handler (:class:`~empower_rl.stopping.StopSignals` exits after
    it): kill the collector's workers, once they run, and say which checkpoint stays."""

    def __init__(self, saver: Checkpointer) -> None:
        self.saver, self.collector = saver, None

    def __call__(self, signum: int) -> None:
        for proc in getattr(self.collector, "procs", ()):
            with contextlib.suppress(Exception):
                proc.kill()
        print(f"{signal.Signals(signum).name} again: exiting now; {self.saver.kept()}", file=sys.stderr, flush=True)


# -- the phases of a batch ---------------------------------------------------------------


def collect(batches, collector, saver: Checkpointer, *, frames: int,
            before_save: Callable[[], object] = lambda: None) -> TensorDictBase | None:
    """The collector's next batch (None when it has collected them all). A dead worker ends
    the run with :class:`~empower_rl.errors.WorkerDied`, after ``before_save`` (the deferred
    work's end) and a checkpoint of ``frames``."""
    try:
        return next(batches)
    except StopIteration:
        return None
    except (RuntimeError, ValueError) as err:
        # TorchRL: "At least one process failed: worker 0 (exit code -9)"; or, when the
        # failed worker has not exited yet as TorchRL checks it, multiprocessing's
        # "Cannot close a process while it is still running" (a race under load)
        which = dead_worker(err, collector)
        if which is None:
            raise
        before_save()
        saver.save(frames)  # the networks are between updates: nothing trained is lost
        raise WorkerDied(f"collector {which.replace(' (', ' died (', 1)} at frame {frames}; "
                         f"{saver.kept()}; continue with resume=auto") from None


def collect_beside(batches, collector, saver: Checkpointer, algorithm: Algorithm, logger: RunLogger, *,
                   frames: int, timer: Timer, since: float) -> tuple[TensorDictBase | None, float]:
    """The next batch (timed as ``collect`` from ``since``) and ``since`` + the collection's
    seconds (where ``perf/update_s`` starts: collect and update sum to the batch's busy time),
    with the work the algorithm's last update deferred (:meth:`Algorithm.take_deferred`: PPO's
    reward training with ``overlap_reward_train``) done in a thread while the collector's worker
    processes collect, and its metrics logged at ``frames``, the step of the batch it trained on.

    The wait for it after the batch arrived is timed as ``reward_train`` (part of
    ``perf/update_s``); its own duration is ``perf/reward_train_overlap_s`` (not a phase: it ran
    inside ``collect``). Whatever ends the collection (a dead worker, Ctrl-C), the job is
    finished and logged before anything else happens, so no checkpoint is written while it runs
    or counts a batch it has not trained on; an error of the job itself is raised rather than
    the interruption. A collector in this process (one worker) samples the policy from the
    same random generator, so there the work is done first, as :func:`settle` does."""
    from torchrl.collectors import MultiSyncCollector

    if not isinstance(collector, MultiSyncCollector) or not algorithm.has_deferred():
        if done := settle(algorithm, timer):
            logger.log(done, step=frames)
        batch = collect(batches, collector, saver, frames=frames)
        collected = time.perf_counter() - timer.seconds.get("reward_train", 0.0)  # the work before it: in update_s
        timer.add("collect", collected - since)
        return batch, collected

    job = future = None
    logged = False

    def timed(job: Callable[[], dict[str, float]]) -> tuple[dict[str, float], float]:
        tic = time.perf_counter()
        return job(), time.perf_counter() - tic

    def finish() -> None:
        """Wait for the job (through any Ctrl-C) and log its metrics, once."""
        nonlocal logged
        while True:
            try:
                done, seconds = future.result()  # a RewardError raised in the job is raised here
                break
            except KeyboardInterrupt:
                print("waiting for the reward networks' training to end before the checkpoint",
                      file=sys.stderr, flush=True)
        if not logged:
            logger.log({**done, "perf/reward_train_overlap_s": seconds}, step=frames)
            logged = True

    pool = ThreadPoolExecutor(1, thread_name_prefix="reward-train")
    try:
        job = algorithm.take_deferred()
        future = pool.submit(timed, job)
        batch = collect(batches, collector, saver, frames=frames, before_save=finish)
        collected = time.perf_counter()
        timer.add("collect", collected - since)
        with timer("reward_train"):
            finish()
    except BaseException as err:
        if future is None:  # never started: left for settle (the caller's checkpoint path)
            if job is not None:
                algorithm.defer(job)
            raise
        try:
            finish()
        except Exception as job_err:
            raise job_err from err
        raise
    finally:
        pool.shutdown(wait=False)  # the job has ended on every path that gets here with it started
    return batch, collected


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    """Run the block on ``n`` torch intra-op threads, then go back to the process's count
    (TorchRL's collector set it: cores minus workers, at least 1); None: leave it alone. The
    update is the phase where a synchronous collector's workers wait, so their cores are free."""
    if n is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def settle(algorithm: Algorithm, timer: Timer) -> dict[str, float]:
    """Do the work the algorithm's last update deferred, now (timed as ``reward_train``); its
    metrics (none when nothing was deferred)."""
    job = algorithm.take_deferred()
    if job is None:
        return {}
    with timer("reward_train"):
        return job()


def update(batch: TensorDictBase, reward, algorithm: Algorithm, *, frames: int,
           timer: Timer | None = None, threads: int | None = None) -> tuple[TensorDictBase, dict[str, float]]:
    """Intrinsic rewards on the collected batch (statistics folded in once per batch; timed as
    ``reward_compute`` on ``timer``), then the algorithm's update, which trains the reward
    networks too (``reward_data``) and reports its own phases (empower_rl/timing.py); both
    run on ``threads`` torch threads (``update_threads``; None: as the process is)."""
    # non-finite values stop the run where they first appear (guards.py), before a reward
    # or a loss reads them and before a NaN weight is ever checkpointed
    check_finite(batch, where="collected batch", frames=frames)
    with torch_threads(threads):
        with (timer or Timer())("reward_compute"):
            batch = reward.apply(batch, frames=frames)
        metrics = algorithm.update(batch, frames=frames)
    check_finite(metrics, where="losses", frames=frames, prefix="loss/")
    return batch, metrics


def batch_metrics(batch: TensorDictBase, env_cfg: dict, *, tic: float, collected: float) -> dict[str, float]:
    """The batch's episodes (:func:`episode_metrics`), frames/s since ``tic`` (the batch's
    collection began) and ``perf/update_s`` since ``collected``."""
    toc = time.perf_counter()
    return {**episode_metrics(batch, env_cfg.get("success_key")),
            "perf/frames_per_s": batch.numel() / (toc - tic), "perf/update_s": toc - collected}


def episode_metrics(batch: TensorDictBase, success_key: str | None) -> dict[str, float]:
    """Extrinsic return and success of the episodes that ended in ``batch``."""
    nxt = batch.get("next")
    done = nxt.get("done").squeeze(-1)
    metrics = {"reward/extrinsic": float(nxt.get(EXTRINSIC_REWARD).mean()),
               "reward/intrinsic": float(nxt.get(INTRINSIC_REWARD).mean())}
    if INTRINSIC in nxt.keys():
        for key, value in nxt.get(INTRINSIC).items():
            metrics[f"reward/intrinsic/{key}"] = float(value.float().mean())
    # how much interaction data the empowerment network gets (contact, grasp, moved, lifted)
    metrics.update(manipulation_metrics(batch))
    if done.any():
        metrics["train/episode_return"] = float(nxt.get(EPISODE_REWARD)[done].mean())
        metrics["train/episodes"] = float(done.sum())
        if success_key:
            metrics["train/success_rate"] = float(nxt.get(success_key)[done].float().mean())
    return metrics


def evaluation(evaluate: Evaluator, policy, logger: RunLogger, *, timer: Timer, frames: int,
               videos: Path | None) -> dict[str, float]:
    """The deterministic policy's ``eval/`` metrics, and its GIFs logged when ``videos`` names
    their directory; timed as ``evaluation`` on ``timer``."""
    with timer("evaluation"):
        metrics = evaluate(policy)
        if videos is not None:
            logger.log_videos(evaluate.videos(policy, videos, frames=frames), step=frames)
    return metrics


#: the metrics the progress bar shows, by their last name part
PROGRESS = ("train/episode_return", "train/success_rate", "eval/success_rate")


def log_breakdown(logger: RunLogger, metrics: dict[str, float], timed: dict[str, float], timer: Timer, *,
                  since: float, frames: int) -> float:
    """Log the batch's wall time since ``since`` (the previous batch's mark) split into its
    phases (the algorithm's ``timed`` and the loop's ``timer``), into ``metrics`` too; return
    the new mark."""
    now = time.perf_counter()
    perf = breakdown(now - since, timed, timer.metrics())
    logger.log(perf, step=frames)
    metrics.update(perf)
    return now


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


# -- the triggers ------------------------------------------------------------------------


def scheduled_evaluations(frames: int, *, every: int, batch: int) -> int:
    """How many evaluations an uninterrupted run has made by ``frames`` (a batch end): one at
    each batch end that passes a multiple of ``every`` (:class:`Every`). A job's own end off
    that schedule (a stage of ``analysis.staged``) adds one that the uninterrupted run has not."""
    due = Every(every, 0)
    return sum(due.due(end) for end in range(batch, frames + 1, batch))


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


def _hydra_run_dir() -> str:
    from hydra.core.hydra_config import HydraConfig

    return HydraConfig.get().runtime.output_dir
