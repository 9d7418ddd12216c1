"""A confirmation's declared claims decided from its runs: does the chosen arm lift, and does it beat the baselines?

    python -m empower_rl.analysis.verdict ~/runs/confirm_box --candidates cal_batch_critic,cal_stagger \\
        --baselines icm,disagreement --budget 2000000
    python -m empower_rl.analysis.verdict ~/runs/confirm_box ... --max-frames 500000   # an interim stage

The rule is issue 26's (docs/results/screen_box.md, "Confirmation"), with its numbers as flags:

1. **lifts**: a candidate's seed lifts when its deterministic evaluation success
   (``eval/success_rate``), averaged over its last ``--last`` evaluations (5), is at least
   ``--success`` (0.5); the claim holds when at least ``--seeds-needed`` (4) seeds do.
2. **beats the baselines**: the candidate's mean over seeds of that readout is above every
   baseline's, and the 95 % percentile-bootstrap CI of (candidate mean - best baseline's mean) is
   above 0 (each method's seeds resampled on their own, 10,000 resamples, fixed rng seed).

The chosen arm is the candidate with the higher mean evaluation success (ties: the higher lift
reward per step over the last 10 % of frames); both claims are read for it, and shown for every
candidate. Below ``--budget`` (runs cut with ``--max-frames``, or not yet there) each claim says
``interim``: what the numbers say so far, not the verdict. Runs are grouped into methods as
``analysis.plot`` groups them (``--group-by`` names the key; the confirmation's is ``preset``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from empower_rl.analysis import plot
from empower_rl.analysis.runs import Run

SAMPLED = "eval/sampled/success_rate"
GRASP = "train/grasp_fraction"
RESAMPLES = 10_000


@dataclass
class Seed:
    """One run's readouts at the cut."""

    method: str
    seed: str
    frames: float  # the last frame it logged an evaluation at, by the cut (NaN: none)
    trained: float  # the last frame it logged anything at, uncut: how far it has trained
    success: float  # mean eval/success_rate over its last evaluations
    sampled: float  # the same of eval/sampled/success_rate (NaN when not logged)
    lift: float  # reward/extrinsic per step over its last 10 % of frames
    grasp: float


def tail_mean(run: Run, metric: str, max_frames: float | None, *, last: int | None = None) -> float:
    """A run's mean of ``metric`` over its last ``last`` logged values, or over its last 10 % of
    frames when ``last`` is None; NaN when it never logged it."""
    s = plot.series(run, metric, max_frames)
    if s is None:
        return float("nan")
    frames, values = s
    return float(values[-last:].mean() if last else values[frames >= 0.9 * frames[-1]].mean())


def readouts(method: str, run: Run, max_frames: float | None, last: int) -> Seed:
    s = plot.series(run, plot.EVAL, max_frames)
    ends = [e[0][-1] for e in (plot.series(run, m) for m in (plot.EVAL, plot.LIFT)) if e is not None]
    return Seed(method, str(run.select("seed")), float("nan") if s is None else float(s[0][-1]), max(ends, default=0.0),
                tail_mean(run, plot.EVAL, max_frames, last=last), tail_mean(run, SAMPLED, max_frames, last=last),
                tail_mean(run, plot.LIFT, max_frames), tail_mean(run, GRASP, max_frames))


def difference_ci(a: np.ndarray, b: np.ndarray, *, resamples: int = RESAMPLES, seed: int = 0) -> tuple[float, float]:
    """95 % percentile-bootstrap CI of ``mean(a) - mean(b)``, each sample resampled on its own."""
    rng = np.random.default_rng(seed)
    da = a[rng.integers(0, len(a), (resamples, len(a)))].mean(axis=1)
    db = b[rng.integers(0, len(b), (resamples, len(b)))].mean(axis=1)
    lo, hi = np.percentile(da - db, [100 * (1 - plot.CI) / 2, 100 * (1 + plot.CI) / 2])
    return float(lo), float(hi)


def choose(seeds: dict[str, list[Seed]], candidates: Sequence[str]) -> str:
    """The candidate with the higher mean evaluation success; ties: the higher lift reward."""
    return max(candidates, key=lambda m: (np.mean([s.success for s in seeds[m]]),
                                          np.nanmean([s.lift for s in seeds[m]])))


def decide(seeds: dict[str, list[Seed]], candidates: Sequence[str], baselines: Sequence[str], *,
           success: float, seeds_needed: int, budget: float, max_frames: float | None = None) -> list[str]:
    """The claims, one Markdown bullet each: per candidate (the chosen one first) whether it
    lifts and whether it beats the best baseline; ``interim`` while a run is short of ``budget``
    or the runs are cut (``max_frames``) below it."""
    reached = min(s.trained for rs in seeds.values() for s in rs)
    final = reached >= budget and (max_frames is None or max_frames >= budget)
    at = reached if max_frames is None else min(reached, max_frames)
    state = "" if final else f"interim at {at:,.0f} of {budget:,.0f} frames: "
    chosen = choose(seeds, candidates)
    means = {m: float(np.mean([s.success for s in seeds[m]])) for m in seeds}
    best = max(baselines, key=lambda m: means[m])
    out = [f"- chosen arm: **{chosen}** (mean evaluation success "
           + ", ".join(f"{m} {means[m]:.3g}" for m in candidates) + ")"]
    for m in sorted(candidates, key=lambda m: m != chosen):
        ok = [s.success >= success for s in seeds[m]]
        lifts = sum(ok) >= seeds_needed
        word = ("holds" if lifts else "does not hold") if final else ("so far met" if lifts else "so far not met")
        out.append(f"- claim 1, {m} lifts: {state}**{word}**: {sum(ok)} of {len(ok)} seeds with evaluation "
                   f"success >= {success:g} (needs {seeds_needed})")
        a, b = np.array([s.success for s in seeds[m]]), np.array([s.success for s in seeds[best]])
        lo, hi = difference_ci(a, b)
        above = all(means[m] > means[x] for x in baselines)
        beats = above and lo > 0
        word = ("holds" if beats else "does not hold") if final else ("so far met" if beats else "so far not met")
        vs = ", ".join(f"{x} {means[x]:.3g}" for x in baselines)
        out.append(f"- claim 2, {m} beats the baselines: {state}**{word}**: {means[m]:.3g} against {vs}; "
                   f"{m} - {best} = {means[m] - means[best]:+.3g}, 95 % CI [{lo:+.3g}, {hi:+.3g}]")
    return out


def num(x: float) -> str:
    return "–" if np.isnan(x) else f"{x:.3g}"


def seed_table(seeds: dict[str, list[Seed]], last: int) -> str:
    header = ["method", "seed", "frames", f"eval success (last {last})", f"sampled success (last {last})",
              "lift reward/step (last 10 %)", "grasp (last 10 %)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for rs in seeds.values():
        for s in rs:
            lines.append(f"| {s.method} | {s.seed} | {s.frames:,.0f} | {num(s.success)} | {num(s.sampled)} | "
                         f"{num(s.lift)} | {num(s.grasp)} |")
        means = [[getattr(s, f) for s in rs] for f in ("success", "sampled", "lift", "grasp")]
        means = [num(float(np.nanmean(v))) if not np.isnan(v).all() else "–" for v in map(np.array, means)]
        lines.append(f"| {rs[0].method} mean | {len(rs)} seeds | | " + " | ".join(means) + " |")
    return "\n".join(lines)


def names(text: str, flag: str) -> list[str]:
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise plot.PlotError(f"{flag} {text!r}: name one method or more, comma-separated")
    return items


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path, help="the confirmation's runs (a staged root, a sweep)")
    parser.add_argument("--candidates", required=True, help="comma-separated methods: the arms under test")
    parser.add_argument("--baselines", required=True, help="comma-separated methods to beat")
    parser.add_argument("--group-by", action="append", help="Hydra choice or config key naming the methods "
                        "(default: as analysis.plot finds it)")
    parser.add_argument("--budget", type=float, required=True, help="the frames the claims are decided at")
    parser.add_argument("--max-frames", type=float, help="cut every run here (an interim stage)")
    parser.add_argument("--success", type=float, default=0.5, help="evaluation success a seed must reach (0.5)")
    parser.add_argument("--seeds-needed", type=int, default=4, help="seeds that must reach it (4)")
    parser.add_argument("--last", type=int, default=plot.LAST_EVALS, help="evaluations averaged per seed (5)")
    args = parser.parse_args(argv)
    try:
        candidates, baselines = names(args.candidates, "--candidates"), names(args.baselines, "--baselines")
        if set(candidates) & set(baselines):
            raise plot.PlotError(f"--candidates and --baselines share {', '.join(sorted(set(candidates) & set(baselines)))}")
        if not 0 <= args.success <= 1:
            raise plot.PlotError(f"--success {args.success}: a success rate, in [0, 1]")
        if args.last < 1:
            raise plot.PlotError(f"--last {args.last}: at least 1 evaluation")
        runs = plot.load_runs(args.paths)
        plot.check_one_figure(runs)
        methods = plot.group(runs, plot.method_keys(runs, args.group_by))
        for flag, wanted in (("--candidates", candidates), ("--baselines", baselines)):
            missing = [m for m in wanted if m not in methods]
            if missing:
                raise plot.PlotError(f"{flag}: no method {', '.join(missing)}; methods: {', '.join(methods)}")
        seeds = {m: [readouts(m, r, args.max_frames, args.last) for r in methods[m]] for m in (*candidates, *baselines)}
        for m, rs in seeds.items():
            bare = [r.path.name for r, s in zip(methods[m], rs) if np.isnan(s.success)]
            if bare:
                raise plot.PlotError(f"{m}: no {plot.EVAL} logged by {', '.join(bare)}"
                                     + (f" by {args.max_frames:,.0f} frames" if args.max_frames else ""))
        if not 1 <= args.seeds_needed <= min(len(rs) for rs in seeds.values()):
            raise plot.PlotError(f"--seeds-needed {args.seeds_needed}: between 1 and the fewest seeds of a method "
                                 f"({min(len(rs) for rs in seeds.values())})")
    except plot.PlotError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    shared = {frozenset(s.seed for s in rs) for rs in seeds.values()}
    print(seed_table(seeds, args.last))
    print()
    if len(shared) > 1:
        print("- note: the methods do not share seeds: " + "; ".join(
            f"{m} {', '.join(s.seed for s in rs)}" for m, rs in seeds.items()))
    print("\n".join(decide(seeds, candidates, baselines, success=args.success, seeds_needed=args.seeds_needed,
                           budget=args.budget, max_frames=args.max_frames)))


if __name__ == "__main__":
    main()
