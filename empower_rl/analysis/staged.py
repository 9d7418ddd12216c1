"""Run a figure's sweep in stages, every job to the same frame count before any goes further.

A Hydra multirun (``python train.py -m experiment=fig3a_box``) runs its jobs one after the
other, each to the end: stopped after a few hours on a small machine it leaves some methods
finished and others not started, and nothing can be compared. This runs the same jobs (the
product of the experiment's ``hydra.sweeper.params``, with ``--seeds`` replacing its seed
list when given) stage by stage: every job to the first frame count, then every job to the
next, each continuing from its own checkpoint (``resume=<its run dir>``, in place). Run it
again with the same arguments after an interruption and it picks up where it stopped: a job
whose checkpoint already holds the stage's frames is skipped (one line each).

    python -m empower_rl.analysis.staged fig3a_box --root ~/runs/fig3a_box \\
        --stages 500000,1000000,2000000 --seeds 0,1,2 -- logger=csv

Each job's run directory is ``<root>/<values>-s<seed>`` (``reward=icm seed=0``: ``icm-s0``),
a plain ``train.py`` run directory that ``analysis.plot`` reads. Jobs run under ``nice``.
``--parallel N`` runs up to N jobs of a stage side by side (a stage still ends before the next
begins); ``--status`` prints each job's frames, the stage it is in and its rate, and what is
left with how long it takes at ``--parallel`` jobs at once, and runs nothing.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from statistics import median

from empower_rl.config import CONF_DIR


def sweep_jobs(experiment: str, seeds: list[int] | None = None) -> list[list[str]]:
    """The overrides of each job of ``experiment``'s sweep, seeds outermost (so each stage
    finishes the first seeds of every method before the later ones)."""
    from empower_rl.config import sweep_overrides

    path = CONF_DIR / "experiment" / f"{experiment}.yaml"
    if not path.exists():
        choices = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))
        raise SystemExit(f"error: experiment={experiment}: no such experiment; choose one of {', '.join(choices)}")
    cli = [f"experiment={experiment}"] + ([f"seed={','.join(str(s) for s in seeds)}"] if seeds is not None else [])
    jobs = []
    for job in sweep_overrides(cli):  # Hydra's own split of the sweep, as `train.py -m` runs it
        others = [o for o in job if not o.startswith(("experiment=", "seed="))]
        seed = next((o for o in job if o.startswith("seed=")), "seed=0")
        jobs.append(others + [seed])
    seed_order = list(dict.fromkeys(job[-1] for job in jobs))
    return sorted(jobs, key=lambda job: seed_order.index(job[-1]))  # stable: seeds outermost


def job_name(job: list[str]) -> str:
    """``["reward=icm", "seed=0"]`` -> ``icm-s0``: the values, no ``=`` or ``,`` (Hydra's
    override grammar reads both inside ``hydra.run.dir``)."""
    values = [o.split("=", 1)[1] for o in job if not o.startswith("seed=")]
    seed = next(o.split("=", 1)[1] for o in job if o.startswith("seed="))
    return "-".join([*values, f"s{seed}"]).replace("/", "_")


def frames_done(run_dir: Path) -> int:
    """The frame count of ``run_dir``'s checkpoint, 0 without one."""
    from empower_rl import checkpoint

    if checkpoint.existing(run_dir) is None:
        return 0
    return int(checkpoint.load(run_dir)["frames"])


def run_stage(experiment: str, job: list[str], run_dir: Path, frames: int, extra: list[str]) -> int:
    done = frames_done(run_dir)
    if done >= frames:
        print(f"skip {run_dir.name}: {done} frames (stage {frames})", flush=True)
        return 0
    cmd = ["nice", "-n", "10", sys.executable, "-m", "empower_rl", f"experiment={experiment}", *job,
           f"collector.total_frames={frames}", f"hydra.run.dir={run_dir}", *extra]
    if done > 0:
        cmd.append(f"resume={run_dir}")
    print(f"run  {run_dir.name}: {done} -> {frames} frames", flush=True)
    with open(run_dir.parent / f"{run_dir.name}.log", "a") as log:
        return subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)


RATE_BATCHES = 20  # a job's rate: its last this many batches


def progress(run_dir: Path) -> tuple[int, float | None]:
    """The frames ``run_dir`` has logged (its latest batch: ahead of its checkpoint while it
    trains or after it was killed) and its rate over its last :data:`RATE_BATCHES` batches, in
    frames per second of wall time (``perf/batch_s``: evaluations and checkpoints included, and
    whatever ran beside it); ``(0, None)`` before its first batch."""
    from empower_rl.analysis.runs import scalars

    rows = scalars(run_dir, "perf/batch_s")
    if not rows:
        return 0, None
    recent = rows[-(RATE_BATCHES + 1):]
    seconds = sum(s for _, s in recent[1:])
    rate = (recent[-1][0] - recent[0][0]) / seconds if len(recent) > 1 and seconds > 0 else None
    return rows[-1][0], rate


def hours(h: float) -> str:
    return f"{h * 60:.0f} min" if h < 1 else f"{h:.1f} h"


def status(jobs: list[list[str]], root: Path, stages: list[int], parallel: int = 1) -> list[str]:
    """One line per job: its frames (from its checkpoint) and the first stage it has not
    reached, or ``done``; for a job that has logged batches, the frames logged and its rate.
    Then, once any job has a rate, the frames left in the current stage and in all of them
    and the hours they take at ``parallel`` jobs at once (each job at its own rate; one not
    started at the median rate of its method's seeds, else of all jobs)."""
    lines, left = [], []
    rates: dict[tuple[str, ...], list[float]] = {}
    for job in jobs:
        run_dir = root / job_name(job)
        done = frames_done(run_dir)  # 0 without a checkpoint (or without the directory)
        logged, rate = progress(run_dir)
        todo = next((f for f in stages if done < f), None)
        line = f"{run_dir.name:<32} {done:>11,} frames  " + (f"next stage {todo:,}" if todo else "done")
        if todo and logged > done:
            line += f"  ({logged:,} logged)"
        if todo and rate:
            line += f"  {rate:,.0f} frames/s"
            rates.setdefault(tuple(job[:-1]), []).append(rate)
        lines.append(line)
        left.append((tuple(job[:-1]), max(logged, done), rate))
    if not rates:
        return lines

    overall = median([r for rs in rates.values() for r in rs])
    stage = next((f for f in stages if any(at < f for _, at, _ in left)), None)
    if stage is None:
        return lines
    reached = sum(at >= stage for _, at, _ in left)

    def cost(until: int | None) -> tuple[float, float]:
        frames = hours_ = 0.0
        for method, at, rate in left:
            todo = max(0, (until or stages[-1]) - at)
            frames += todo
            hours_ += todo / (rate or median(rates.get(method, [overall]))) / 3600
        return frames, hours_ / parallel

    f1, h1 = cost(stage)
    f2, h2 = cost(None)
    lines.append(f"stage {stage:,}: {reached} of {len(left)} jobs there, {f1 / 1e6:.2f}M frames to go, ~{hours(h1)}; "
                 f"all stages: {f2 / 1e6:.2f}M frames, ~{hours(h2)} at {parallel} job(s) at once "
                 f"(each at its rate over its last {RATE_BATCHES} batches; median {overall:,.0f} frames/s)")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", help="a conf/experiment file with hydra.sweeper.params")
    parser.add_argument("--root", required=True, type=Path, help="where the jobs' run directories go")
    parser.add_argument("--stages", required=True, help="comma-separated frame counts, increasing")
    parser.add_argument("--seeds", default=None, help="comma-separated seeds (default: the experiment's)")
    parser.add_argument("--parallel", type=int, default=1,
                        help="jobs of a stage run side by side (default 1; each job uses collector.num_workers cores)")
    parser.add_argument("--status", action="store_true", help="print each job's frames, next stage and rate, and the hours left at --parallel jobs; run nothing")
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--") if "--" in argv else len(argv)
    args = parser.parse_args(argv[:cut])
    args.overrides = argv[cut + 1 :]  # extra train.py overrides for every job
    try:
        stages = [int(s) for s in args.stages.split(",")]
    except ValueError:
        raise SystemExit(f"error: --stages={args.stages}: expected comma-separated frame counts") from None
    if not stages or stages != sorted(stages) or stages[0] <= 0:
        raise SystemExit(f"error: --stages={args.stages}: expected positive, increasing frame counts")
    if args.parallel < 1:
        raise SystemExit(f"error: --parallel={args.parallel}: expected a positive number of jobs at once")
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    jobs = sweep_jobs(args.experiment, seeds)
    root = args.root.expanduser().resolve()  # the jobs' hydra.run.dir, whatever their cwd
    if args.status:
        print("\n".join(status(jobs, root, stages, args.parallel)), flush=True)
        return 0
    root.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("WANDB_MODE", "offline")
    failed = []

    def one(job: list[str], frames: int) -> None:
        run_dir = root / job_name(job)
        if run_stage(args.experiment, job, run_dir, frames, args.overrides) != 0:
            failed.append(f"{run_dir.name}@{frames}")
            print(f"FAIL {run_dir.name}: see {run_dir}.log", flush=True)

    # each thread waits on one train.py process; the stage ends before the next starts, and an
    # exception (Ctrl-C) cancels the stage's queued jobs (Executor.map does) while the running
    # ones, which get the SIGINT too, checkpoint and stop
    with ThreadPoolExecutor(args.parallel) as pool:
        for frames in stages:
            list(pool.map(lambda job: one(job, frames), jobs))
    print(f"{len(jobs)} jobs x {len(stages)} stages; {len(failed)} failed {failed}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
