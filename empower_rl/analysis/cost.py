"""What a figure's sweep costs: frames, job-hours, core-hours and wall time, here and on Slurm.

    python -m empower_rl.analysis.cost --runs ~/runs/fig3a_box ~/runs/fig4_offpolicy \\
        --rate 'pr2_box/ppo/*=900' --out docs/results/cost.md
    python -m empower_rl.analysis.cost --experiments fig3a_box -- collector.total_frames=2000000 'seed=range(3)'

composes each experiment's sweep as ``python train.py -m experiment=<name> <overrides>``
would (:func:`empower_rl.config.sweep_jobs`: its methods, seeds and frame budget, with the
overrides after ``--`` applied to every job), names each job's kind ``<env>/<algorithm>/<reward>``
(``fetch_box/ppo/empowerment_icm``) and prices it at the training rate of that kind on the
job's collector layout (envs, workers, frames per batch):

- from ``--runs``: run directories (or sweeps of them) of that kind and layout, the rate being
  their logged frames over their logged batch seconds (``perf/frames_per_s``), all batches of
  all such runs pooled, each run's first batch and off-policy warm-up left out: the rate those
  runs had on the machine that ran them, under whatever else it was running;
- from ``--measure FRAMES``: one job of each kind still without a rate, trained here for its
  first batch and warm-up (not timed) and then ``FRAMES`` more, rounded up to whole batches;
- from ``--rate PATTERN=FPS`` (a shell pattern over kinds, ``'fetch_box/ppo/*=1280'``), which wins
  over both; later patterns win over earlier ones;
- with none of these, from the rates measured for this repository and committed with it:
  the rate table of ``docs/results/cost_paper.md`` (written by this tool, ``--measure 9000``;
  docs/results/cost.md says on what machine and how), named in the table and on stderr.

The hours are training hours: collecting and updating, as ``perf/frames_per_s`` times them.
Evaluation, checkpoints, start-up and requeues come on top, so every figure is a lower bound. A
job is priced as running alone on ``--cores-per-job`` cores (the cores its rate was measured
on; default: ``cpus_per_task`` of ``conf/hydra/launcher/slurm.yaml``). The table gives per
figure: jobs, frames, job-hours (the sum of the jobs' hours), core-hours, the wall time of one
job after another on one such machine, and the wall time on a cluster running ``--parallel``
jobs at once (default: the Slurm launcher's ``array_parallelism``). Jobs start in launch order
as slots free, as a Slurm array's do; the "all" row submits the figures one after another into
one pool of that many slots. The last column is the Slurm attempts each job needs at the
launcher's ``timeout_min``, less its ``signal_delay_s``; a job resumes from its checkpoint in
each. A kind with no rate is a ``?`` and is named on stderr.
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

from hydra.errors import HydraException
from omegaconf import OmegaConf

from empower_rl.analysis.runs import Run, find_runs, scalars
from empower_rl.config import CONF_DIR, ConfigError, group_options, hydra_error, sweep_jobs, validate

#: the paper's figures that train (Figures 5 and 6 are one qualitative run each)
PAPER_FIGURES = ("fig3a_box", "fig3b_cylinder", "fig3c_sphere", "fig3d_pr2", "fig3e_pick_place", "fig4_offpolicy")
SLURM = CONF_DIR / "hydra" / "launcher" / "slurm.yaml"
RATE = "perf/frames_per_s"
#: the rates measured here and committed: this tool's own table (``--measure 9000 --out`` it);
#: in a clone only (a wheel has no docs/)
COMMITTED = Path("docs") / "results" / "cost_paper.md"


class CostError(ValueError):
    """Bad input to the cost tool: one line for the user."""


@dataclass
class Job:
    kind: str  # <env>/<algorithm>/<reward>
    layout: str  # "60 envs x 2 workers, 3,000-frame batches": the collector a rate holds for
    frames: int
    overrides: list[str]  # train.py's command line for this job
    batch: int  # frames per batch
    warmup: int = 0  # frames an off-policy learner collects before its first update


@dataclass
class Rate:
    fps: float
    source: str  # "3 runs, 1,204 batches" or "--rate fetch_box/ppo/*"


def kind(choices: dict) -> str:
    return "/".join(str(choices.get(g)) for g in ("env", "algorithm", "reward"))


def layout(collector) -> str:
    return (f"{plural(int(collector.num_envs), 'env')} x {plural(int(collector.num_workers), 'worker')}, "
            f"{int(collector.frames_per_batch):,}-frame batches")


def plural(n: int, word: str) -> str:
    return f"{n:,} {word}{'' if n == 1 else 's'}"


def experiment_jobs(experiment: str, overrides: Sequence[str] = ()) -> list[Job]:
    """The jobs of ``python train.py -m experiment=<experiment> <overrides>``, with their kind and
    frame budget."""
    names = group_options("experiment")
    if experiment not in names:
        raise CostError(f"--experiments {experiment}: no such experiment; choose from {', '.join(names)}")
    line = [f"experiment={experiment}", *overrides]
    try:
        configs = sweep_jobs(line)
        for job in configs:
            validate(job)  # the values train.py would refuse (a budget below one batch, ...)
    except ConfigError as err:
        raise CostError(str(err)) from None
    except HydraException as err:  # an override that does not compose
        raise CostError(str(hydra_error(err, line))) from None
    if not configs:
        raise CostError(f"experiment={experiment}: its sweeper is not Hydra's basic sweeper; "
                        "the cost tool lists the jobs of basic-sweeper experiments only")
    # each job's own command line is its hydra.overrides.task (the sweep's split, as launched)
    return [Job(kind(job.hydra.runtime.choices), layout(job.collector), int(job.collector.total_frames),
                list(job.hydra.overrides.task), int(job.collector.frames_per_batch),
                int(job.algorithm.get("warmup_frames") or 0))
            for job in configs]


def run_rates(paths: Sequence[Path]) -> dict[tuple[str, str], Rate]:
    """Each (kind, layout)'s training rate over the runs at or below ``paths``: frames over batch
    seconds, each run's first batch (start-up) and warm-up frames (an off-policy learner's
    update-free start) left out. Runs without a recorded config (no ``.hydra``) are skipped."""
    frames: dict[tuple[str, str], float] = defaultdict(float)
    seconds: dict[tuple[str, str], float] = defaultdict(float)
    counts: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    for path in paths:
        if not Path(path).is_dir():
            raise CostError(f"--runs {path}: no such directory")
        found = find_runs(path)
        if not found:
            raise CostError(f"--runs {path}: no runs in it (a run directory holds csv/scalars/)")
        for run_dir in found:
            run = Run.load(run_dir)
            collector = OmegaConf.select(run.config, "collector")
            if not run.choices or collector is None:
                continue
            batch = int(collector.frames_per_batch)  # every batch of a run is this size
            skip = max(batch, int(OmegaConf.select(run.config, "algorithm.warmup_frames") or 0))
            rows = dict(scalars(run_dir, RATE))  # a frame logged twice (a resumed run) counts once
            steps = [step for step, fps in sorted(rows.items()) if fps > 0 and step > skip]
            if not steps:
                continue
            key = (kind(run.choices), layout(collector))
            frames[key] += batch * len(steps)
            seconds[key] += sum(batch / rows[step] for step in steps)
            counts[key][0] += 1
            counts[key][1] += len(steps)
    return {key: Rate(frames[key] / seconds[key], f"{plural(counts[key][0], 'run')}, {counts[key][1]:,} batches")
            for key in frames}


def measure(job: Job, frames: int, root: Path) -> Rate:
    """Train ``job`` here (a subprocess of ``train.py``: CSV logger, no evaluation, no periodic
    checkpoint) for its first batch and warm-up, which are not timed, and ``frames`` more, both
    rounded up to whole batches; its rate is that of the timed frames (:func:`run_rates`)."""
    run_dir = root / job.kind.replace("/", "-")
    skip = -(-max(job.batch, job.warmup) // job.batch) * job.batch
    timed = -(-frames // job.batch) * job.batch
    cmd = [sys.executable, "-m", "empower_rl", *job.overrides, f"collector.total_frames={skip + timed}",
           f"hydra.run.dir={run_dir}", "logger=csv", "progress=false", "evaluation.every_frames=null",
           "checkpoint_every_frames=null", "resume=null"]
    print(f"measuring {job.kind}: {skip + timed:,} frames ({skip:,} not timed)", file=sys.stderr, flush=True)
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise CostError(f"measuring {job.kind} failed: {tail}")
    rate = run_rates([run_dir]).get((job.kind, job.layout))
    if rate is None:
        raise CostError(f"measuring {job.kind}: the run logged no {RATE} past frame {skip:,}")
    return Rate(rate.fps, f"measured here, {timed:,} frames")


def committed_rates(path: Path | None = None) -> dict[tuple[str, str], Rate]:
    """Each (kind, layout)'s rate in the "Rates" table of a page this tool wrote (``--out``):
    by default :data:`COMMITTED` in the clone; {} where there is no such file."""
    path = CONF_DIR.parent / COMMITTED if path is None else path
    if not path.is_file():
        return {}
    text = path.read_text()
    _, found, table = text.partition("Rates (training frames per second):")
    rates = {}
    for line in table.splitlines() if found else []:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4:
            continue
        try:
            fps = float(cells[2].replace(",", ""))
        except ValueError:
            continue  # the header and its rule
        rates[(cells[0], cells[1])] = Rate(fps, f"{COMMITTED} ({cells[3].replace('measured here', 'measured on our 2 cores')})")
    return rates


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


def rate_of(job: Job, measured: dict[tuple[str, str], Rate], given: Sequence[tuple[str, Rate]]) -> Rate | None:
    rate = measured.get((job.kind, job.layout))
    for pattern, r in given:
        if fnmatch.fnmatchcase(job.kind, pattern):
            rate = r
    return rate


def makespan(hours: Sequence[float], parallel: int) -> float:
    """Wall hours of jobs ``hours`` long on ``parallel`` slots, each starting in launch order on
    the slot that frees first (a Slurm array under ``array_parallelism``)."""
    slots = [0.0] * min(parallel, len(hours))
    if not slots:
        return 0.0
    for h in hours:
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


def cost_table(figures: dict[str, list[Job]], rates: dict[tuple[str, str], Rate | None], *, cores: int, parallel: int,
               attempt_min: float) -> str:
    lines = [f"| figure | jobs | frames per job | frames | job-hours | core-hours ({cores} per job) | "
             f"wall, one job at a time | wall, {parallel} at once | Slurm attempts per job ({attempt_min:g} min) |",
             "|---|---|---|---|---|---|---|---|---|"]
    every: list[float | None] = []
    for name, jobs in figures.items():
        hours = [j.frames / r.fps / 3600 if (r := rates.get((j.kind, j.layout))) else None for j in jobs]
        every += hours
        known = None not in hours
        total = sum(hours) if known else None
        attempts = sorted({math.ceil(h * 60 / attempt_min) for h in hours}) if known else []
        lines.append("| " + " | ".join([
            name, str(len(jobs)), ", ".join(f"{f:,}" for f in sorted({j.frames for j in jobs})),
            f"{sum(j.frames for j in jobs):,}", hours_text(total), hours_text(total * cores if known else None),
            hours_text(total), hours_text(makespan(hours, parallel) if known else None), span(attempts)]) + " |")
    if len(figures) > 1:
        known = None not in every
        total = sum(every) if known else None
        lines.append("| **all** | " + " | ".join([
            str(len(every)), "", f"{sum(j.frames for jobs in figures.values() for j in jobs):,}", hours_text(total),
            hours_text(total * cores if known else None), hours_text(total),
            hours_text(makespan(every, parallel) if known else None), ""]) + " |")
    return "\n".join(lines)


def rate_table(rates: dict[tuple[str, str], Rate | None]) -> str:
    lines = ["| kind (env/algorithm/reward) | collector | frames/s | from |", "|---|---|---|---|"]
    for (k, lay), r in rates.items():
        lines.append(f"| {k} | {lay} | {r.fps:,.0f} | {r.source} |" if r else f"| {k} | {lay} | ? | no run, no --rate |")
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
                        help="train one job of each kind with no rate here for this many frames (past its first "
                        "batch and warm-up, whole batches) and price it at that rate")
    parser.add_argument("--out", type=Path, help="write the Markdown tables here (else they are printed)")
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--") if "--" in argv else len(argv)
    args = parser.parse_args(argv[:cut])
    overrides = argv[cut + 1:]
    try:
        for flag, value in (("--cores-per-job", args.cores_per_job), ("--parallel", args.parallel)):
            if value < 1:
                raise CostError(f"{flag} {value}: expected a positive integer")
        given = parse_rates(args.rate)
        measured = run_rates(args.runs)
        names = [e.strip() for e in args.experiments.split(",") if e.strip()]
        if not names:
            raise CostError(f"--experiments {args.experiments!r}: expected comma-separated conf/experiment names")
        if args.measure is not None and args.measure < 1:
            raise CostError(f"--measure {args.measure}: expected a positive number of frames")
        figures = {name: experiment_jobs(name, overrides) for name in names}
        kinds: dict[tuple[str, str], Job] = {}
        for job in (j for jobs in figures.values() for j in jobs):
            kinds.setdefault((job.kind, job.layout), job)  # the first job of each kind and layout
        # with no rate of the user's own, the committed ones (said on stderr below)
        committed = committed_rates() if not (args.rate or args.runs or args.measure) else None
        rates = {key: rate_of(job, measured, given) or (committed or {}).get(key) for key, job in kinds.items()}
        if args.measure:
            with tempfile.TemporaryDirectory(prefix="empower-rl-cost-") as root:
                for key, job in kinds.items():
                    if rates[key] is None:
                        rates[key] = measure(job, args.measure, Path(root))
    except CostError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    attempt_min = float(slurm.timeout_min) - float(slurm.signal_delay_s) / 60  # the run stops at the signal
    text = (cost_table(figures, rates, cores=args.cores_per_job, parallel=args.parallel, attempt_min=attempt_min)
            + "\n\nRates (training frames per second):\n\n" + rate_table(rates) + "\n")
    if args.out is not None:
        args.out.write_text(text)
        print(f"wrote {args.out}")
    else:
        print(text)
    if committed:
        print(f"rates: the ones measured for this repository on 2 cores and committed in {COMMITTED} "
              "(docs/results/cost.md: how); pass --rate, --runs or --measure for your own machine", file=sys.stderr)
    elif committed is not None:
        print(f"no committed rates here ({COMMITTED} comes with a clone of the repository)", file=sys.stderr)
    missing = [f"{k} ({lay})" for (k, lay), r in rates.items() if r is None]
    if missing:
        print(f"no rate for {', '.join(missing)}: pass --rate KIND=FRAMES_PER_S, --measure FRAMES, "
              "or --runs with such a run", file=sys.stderr)


if __name__ == "__main__":
    main()
