"""What a figure's sweep costs: frames, job-hours, core-hours and wall time, here and on Slurm.

    python -m empower_rl.analysis.cost --runs ~/runs/fig3a_box ~/runs/fig4_offpolicy \\
        --rate 'pr2_box/ppo/*=900' --out docs/results/cost.md
    python -m empower_rl.analysis.cost --experiments fig3a_box -- collector.total_frames=2000000 'seed=range(3)'

composes each experiment's sweep as ``python train.py -m experiment=<name> <overrides>``
would (:func:`empower_rl.config.sweep_jobs`: its methods, seeds and frame budget, with the
overrides after ``--`` applied to every job), names each job's kind ``<env>/<algorithm>/<reward>``
(``fetch_box/ppo/empowerment_icm``) and prices it at that kind's training rate:

- from ``--runs``: run directories (or sweeps of them) whose kind matches, the rate being their
  logged frames over their logged batch seconds (``perf/frames_per_s``, evaluation excluded), all
  batches of all such runs pooled: the rate those runs had on the machine that ran them, under
  whatever else it was running;
- from ``--rate PATTERN=FPS`` (a shell pattern over kinds, ``'fetch_box/ppo/*=1280'``), which wins
  over runs; later patterns win over earlier ones.

A job is priced as running alone on ``--cores-per-job`` cores (the cores its rate was measured
on; default: ``cpus_per_task`` of ``conf/hydra/launcher/slurm.yaml``). The table gives per
figure: jobs, frames, job-hours (the sum of the jobs' hours), core-hours, the wall time of one
job after another on one such machine, and the wall time on a cluster running ``--parallel``
jobs at once (default: the Slurm launcher's ``array_parallelism``; longest jobs first), with
the Slurm attempts each job needs at the launcher's ``timeout_min`` (a job resumes from its
checkpoint in each). A kind with no rate is a ``?`` and is named on stderr.
"""

from __future__ import annotations

import argparse
import fnmatch
import heapq
import math
import subprocess
import sys
import tempfile
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from omegaconf import OmegaConf

from empower_rl.analysis.runs import Run, find_runs, scalars
from hydra.errors import HydraException

from empower_rl.config import (CONF_DIR, ConfigError, group_options, hydra_error, sweep_jobs, sweep_overrides,
                               validate)

#: the paper's figures that train (Figures 5 and 6 are one qualitative run each)
PAPER_FIGURES = ("fig3a_box", "fig3b_cylinder", "fig3c_sphere", "fig3d_pr2", "fig3e_pick_place", "fig4_offpolicy")
SLURM = CONF_DIR / "hydra" / "launcher" / "slurm.yaml"
RATE = "perf/frames_per_s"


class CostError(ValueError):
    """Bad input to the cost tool: one line for the user."""


@dataclass
class Job:
    kind: str  # <env>/<algorithm>/<reward>
    frames: int
    overrides: list[str]  # train.py's command line for this job
    batch: int = 0  # frames per batch
    warmup: int = 0  # frames an off-policy learner collects before its first update


@dataclass
class Rate:
    fps: float
    source: str  # "3 runs, 1,204 batches" or "--rate fetch_box/ppo/*"


def kind(choices: dict) -> str:
    return "/".join(str(choices.get(g)) for g in ("env", "algorithm", "reward"))


def experiment_jobs(experiment: str, overrides: Sequence[str] = ()) -> list[Job]:
    """The jobs of ``python train.py -m experiment=<experiment> <overrides>``, with their kind and
    frame budget."""
    names = group_options("experiment")
    if experiment not in names:
        raise CostError(f"experiment={experiment}: no such experiment; choose one of {', '.join(names)}")
    line = [f"experiment={experiment}", *overrides]
    try:
        configs, lines = sweep_jobs(line), sweep_overrides(line)
        for job in configs:
            validate(job)  # the values train.py would refuse (a budget below one batch, ...)
    except ConfigError as err:
        raise CostError(str(err)) from None
    except HydraException as err:  # an override that does not compose
        raise CostError(str(hydra_error(err, line))) from None
    if not configs:
        raise CostError(f"experiment={experiment}: its sweeper is not Hydra's basic sweeper; "
                        "the cost tool lists the jobs of basic-sweeper experiments only")
    return [Job(kind(job.hydra.runtime.choices), int(job.collector.total_frames), list(line),
                int(job.collector.frames_per_batch), int(job.algorithm.get("warmup_frames") or 0))
            for job, line in zip(configs, lines)]


def run_rates(paths: Sequence[Path], *, skip: int = 0) -> dict[str, Rate]:
    """Each kind's training rate over the runs at or below ``paths``: frames over batch seconds,
    the batches logged at or before frame ``skip`` left out."""
    frames: dict[str, float] = defaultdict(float)
    seconds: dict[str, float] = defaultdict(float)
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for path in paths:
        if not Path(path).is_dir():
            raise CostError(f"--runs {path}: no such directory")
        found = find_runs(path)
        if not found:
            raise CostError(f"--runs {path}: no runs in it (a run directory holds csv/scalars/)")
        for run_dir in found:
            run = Run.load(run_dir)
            rows = dict(scalars(run_dir, RATE))  # a frame logged twice (a resumed run) counts once
            steps = [s for s, v in sorted(rows.items()) if v > 0 and s > skip]
            if not steps or not run.choices:
                continue
            k = kind(run.choices)
            # one row per batch, every batch of a run the same size: the smallest gap between rows
            # (a gap over it is a stretch that was not logged: a resume from an older checkpoint)
            batch = min((b - a for a, b in zip(steps, steps[1:])), default=steps[0])
            frames[k] += batch * len(steps)
            seconds[k] += sum(batch / rows[s] for s in steps)
            counts[k][0] += 1
            counts[k][1] += len(steps)
    return {k: Rate(frames[k] / seconds[k], f"{counts[k][0]} runs, {counts[k][1]:,} batches")
            for k in frames if seconds[k] > 0}


def measure(job: Job, frames: int, root: Path) -> Rate:
    """Train ``job`` for ``frames`` frames past its first batch and its warm-up (a subprocess of
    ``train.py``: CSV logger, no evaluation, no checkpoint) and take the rate of those frames."""
    run_dir = root / job.kind.replace("/", "-")
    skip = max(job.batch, job.warmup)
    cmd = [sys.executable, str(CONF_DIR.parent / "train.py"), *job.overrides, f"collector.total_frames={skip + frames}",
           f"hydra.run.dir={run_dir}", "logger=csv", "progress=false", "evaluation.every_frames=null",
           "checkpoint_every_frames=null", "resume=null"]
    print(f"measuring {job.kind}: {skip + frames:,} frames ({skip:,} not counted)", file=sys.stderr, flush=True)
    done = subprocess.run(cmd, cwd=CONF_DIR.parent, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise CostError(f"measuring {job.kind} failed: {tail}")
    rate = run_rates([run_dir], skip=skip).get(job.kind)
    if rate is None:
        raise CostError(f"measuring {job.kind}: the run logged no {RATE} past frame {skip:,}; give --measure more frames")
    return Rate(rate.fps, f"measured here, {frames:,} frames")


def parse_rates(items: Sequence[str]) -> list[tuple[str, Rate]]:
    out = []
    for item in items:
        pattern, _, value = item.rpartition("=")
        try:
            fps = float(value)
        except ValueError:
            fps = float("nan")
        if not pattern or not fps > 0 or math.isinf(fps):
            raise CostError(f"--rate {item}: expected KIND_PATTERN=FRAMES_PER_S, e.g. 'fetch_box/ppo/*=1280' "
                            "(a positive number)")
        out.append((pattern, Rate(fps, f"--rate {pattern}")))
    return out


def rate_of(k: str, measured: dict[str, Rate], given: Sequence[tuple[str, Rate]]) -> Rate | None:
    rate = measured.get(k)
    for pattern, r in given:
        if fnmatch.fnmatchcase(k, pattern):
            rate = r
    return rate


def makespan(hours: Sequence[float], parallel: int) -> float:
    """Wall hours of ``hours``-long jobs on ``parallel`` slots, longest first, each to the slot
    that frees first."""
    slots = [0.0] * min(parallel, len(hours))
    if not slots:
        return 0.0
    heapq.heapify(slots)
    for h in sorted(hours, reverse=True):
        heapq.heapreplace(slots, slots[0] + h)
    return max(slots)


def hours_text(h: float | None) -> str:
    if h is None:
        return "?"
    return f"{h:,.0f}" if h >= 100 else f"{h:,.1f}" if h >= 1 else f"{h * 60:.0f} min"


def span(values: Sequence[int]) -> str:
    """``[3, 3]`` -> ``3``, ``[2, 5]`` -> ``2-5``, ``[]`` -> ``?``."""
    if not values:
        return "?"
    return str(values[0]) if values[0] == values[-1] else f"{values[0]}-{values[-1]}"


def cost_table(figures: dict[str, list[Job]], rates: dict[str, Rate | None], *, cores: int, parallel: int,
               timeout_min: float) -> str:
    lines = [f"| figure | jobs | frames per job | frames | job-hours | core-hours ({cores} per job) | "
             f"wall, one job at a time | wall, {parallel} at once | Slurm attempts per job ({timeout_min:g} min) |",
             "|---|---|---|---|---|---|---|---|---|"]
    totals = {"jobs": 0, "frames": 0, "hours": 0.0, "known": True, "all": []}
    for name, jobs in figures.items():
        hours = [j.frames / rates[j.kind].fps / 3600 if rates.get(j.kind) else None for j in jobs]
        known = all(h is not None for h in hours)
        total = sum(hours) if known else None
        per_job = sorted({j.frames for j in jobs})
        attempts = sorted({math.ceil(h * 60 / timeout_min) for h in hours}) if known else []
        lines.append("| " + " | ".join([
            name, str(len(jobs)), ", ".join(f"{f:,}" for f in per_job), f"{sum(j.frames for j in jobs):,}",
            hours_text(total), hours_text(total * cores if known else None), hours_text(total),
            hours_text(makespan(hours, parallel) if known else None),
            span(attempts)]) + " |")
        totals["jobs"] += len(jobs)
        totals["frames"] += sum(j.frames for j in jobs)
        totals["known"] &= known
        if known:
            totals["hours"] += total
            totals["all"] += hours
    if len(figures) > 1:
        t = totals["hours"] if totals["known"] else None
        lines.append("| **all** | " + " | ".join([
            str(totals["jobs"]), "", f"{totals['frames']:,}", hours_text(t), hours_text(t * cores if t else None),
            hours_text(t), hours_text(makespan(totals["all"], parallel) if t else None), ""]) + " |")
    return "\n".join(lines)


def rate_table(kinds: Sequence[str], rates: dict[str, Rate | None]) -> str:
    lines = ["| kind (env/algorithm/reward) | frames/s | from |", "|---|---|---|"]
    for k in kinds:
        r = rates.get(k)
        lines.append(f"| {k} | {r.fps:,.0f} | {r.source} |" if r else f"| {k} | ? | no run, no --rate |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", default=",".join(PAPER_FIGURES),
                        help="comma-separated conf/experiment names (default: the paper's training figures)")
    parser.add_argument("--runs", nargs="*", type=Path, default=[], help="run directories or sweeps to take rates from")
    parser.add_argument("--rate", action="append", default=[], help="KIND_PATTERN=FRAMES_PER_S, e.g. 'pr2_box/ppo/*=900'")
    slurm = OmegaConf.load(SLURM)
    parser.add_argument("--cores-per-job", type=int, default=int(slurm.cpus_per_task),
                        help="the cores a job's rate was measured on (default: the Slurm launcher's cpus_per_task)")
    parser.add_argument("--parallel", type=int, default=int(slurm.array_parallelism),
                        help="jobs running at once on the cluster (default: the Slurm launcher's array_parallelism)")
    parser.add_argument("--measure", type=int, metavar="FRAMES",
                        help="train one job of each kind with no rate for this many frames here (past its first "
                        "batch and warm-up) and price it at that rate")
    parser.add_argument("--out", type=Path, help="write the Markdown tables here (else they are printed)")
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--") if "--" in argv else len(argv)
    args = parser.parse_args(argv[:cut])
    overrides = argv[cut + 1:]
    try:
        if args.cores_per_job < 1 or args.parallel < 1:
            raise CostError(f"--cores-per-job {args.cores_per_job} --parallel {args.parallel}: expected positive integers")
        given = parse_rates(args.rate)
        measured = run_rates(args.runs)
        names = [e.strip() for e in args.experiments.split(",") if e.strip()]
        if not names:
            raise CostError(f"--experiments {args.experiments!r}: expected comma-separated conf/experiment names")
        if args.measure is not None and args.measure < 1:
            raise CostError(f"--measure {args.measure}: expected a positive number of frames")
        figures = {name: experiment_jobs(name, overrides) for name in names}
        kinds = {j.kind: j for jobs in figures.values() for j in jobs}  # the first job of each kind
        rates = {k: rate_of(k, measured, given) for k in kinds}
        if args.measure:
            with tempfile.TemporaryDirectory(prefix="empower-rl-cost-") as root:
                for k, job in kinds.items():
                    if rates[k] is None:
                        rates[k] = measure(job, args.measure, Path(root))
    except CostError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    text = (cost_table(figures, rates, cores=args.cores_per_job, parallel=args.parallel,
                       timeout_min=float(slurm.timeout_min))
            + "\n\nRates:\n\n" + rate_table(list(kinds), rates) + "\n")
    if args.out is not None:
        args.out.write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    missing = [k for k in kinds if rates[k] is None]
    if missing:
        print(f"no rate for {', '.join(missing)}: pass --rate KIND=FRAMES_PER_S or --runs with such a run",
              file=sys.stderr)


if __name__ == "__main__":
    main()
