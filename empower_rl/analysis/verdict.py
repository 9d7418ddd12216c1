"""A confirmation's declared claims decided from its runs: does the chosen arm lift, and does it beat the baselines?

    python -m empower_rl.analysis.verdict ~/runs/confirm_box --candidates cal_batch_critic,cal_stagger \\
        --baselines icm,disagreement --budget 2000000
    python -m empower_rl.analysis.verdict ~/runs/confirm_box ... --at 500000   # an interim stage

The rule is issue 26's (docs/results/screen_box.md, "Confirmation"), with its numbers as flags:

1. **lifts**: a candidate's seed lifts when its deterministic evaluation success
   (``eval/success_rate``), averaged over its last ``--last`` evaluations (5), is at least
   ``--success`` (0.5); the claim holds when at least ``--seeds-needed`` (4) seeds do.
2. **beats the baselines**: the candidate's mean over seeds of that readout is above every
   baseline's, and the 95 % percentile-bootstrap CI of (candidate mean - best baseline's mean) is
   above 0 (each method's seeds resampled on their own, 10,000 resamples, fixed rng seed).

The chosen arm is the candidate with the higher mean evaluation success (ties, within
float rounding: the higher lift reward per step over the last 10 % of frames; a method that never
logged it loses a tie); both claims are read for it, and shown for every candidate. While any
seed's evaluation read is below ``--budget`` (read ``--at`` an earlier stage, a run not yet
there, or its evaluation not yet written) each claim says ``interim``: what the numbers say
so far, not the verdict. Each run is read at its first evaluation at or past ``--at`` (default:
the budget; the 2M stage ends with the evaluation at 2,001,000), its lift reward and grasp over
the last 10 % of the frames up to it, so a run trained further is read at the budget too. With fewer than 2 seeds in a method there is no CI, and claim 2 does
not hold. Runs are grouped into methods as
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
TIE = 1e-9  # means closer than this are equal: float sums of the same rates in another order


@dataclass
class Seed:
    """One run's readouts at the cut."""

    method: str
    seed: str
    frames: float  # the evaluation it is read at (NaN: none): where its readouts end
    success: float  # mean eval/success_rate over its last evaluations
    sampled: float  # the same of eval/sampled/success_rate (NaN when not logged)
    lift: float  # reward/extrinsic per step over its last 10 % of frames
    grasp: float


def tail_mean(run: Run, metric: str, max_frames: float | None, *, last: int | None = None) -> float:
    """A run's mean of ``metric`` over its last ``last`` scheduled evaluations
    (``plot.scheduled``), or over its last 10 % of frames when ``last`` is None; NaN when it
    never logged it."""
    s = plot.scheduled(run, metric, max_frames) if last else plot.series(run, metric, max_frames)
    if s is None:
        return float("nan")
    frames, values = s
    return float(values[-last:].mean() if last else values[frames >= 0.9 * frames[-1]].mean())


def readouts(method: str, run: Run, at: float, last: int) -> Seed:
    """The run's readouts at its first evaluation at or past ``at`` (its last, short of it)."""
    s = plot.series(run, plot.EVAL)
    if s is None:
        return Seed(method, str(run.select("seed")), *[float("nan")] * 5)
    cut = float(s[0][np.argmax(s[0] >= at)] if (s[0] >= at).any() else s[0][-1])
    return Seed(method, str(run.select("seed")), cut,
                tail_mean(run, plot.EVAL, cut, last=last), tail_mean(run, SAMPLED, cut, last=last),
                tail_mean(run, plot.LIFT, cut), tail_mean(run, GRASP, cut))


def difference_ci(a: np.ndarray, b: np.ndarray, *, resamples: int = RESAMPLES, seed: int = 0) -> tuple[float, float]:
    """95 % percentile-bootstrap CI of ``mean(a) - mean(b)``, each sample resampled on its own;
    NaN when either has fewer than 2 values (one seed's resamples are all the same: no interval)."""
    if min(len(a), len(b)) < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    da = a[rng.integers(0, len(a), (resamples, len(a)))].mean(axis=1)
    db = b[rng.integers(0, len(b), (resamples, len(b)))].mean(axis=1)
    lo, hi = np.percentile(da - db, [100 * (1 - plot.CI) / 2, 100 * (1 + plot.CI) / 2])
    return float(lo), float(hi)


def mean_lift(rs: Sequence[Seed]) -> float:
    """The mean lift reward per step over the seeds that logged it; -inf when none did."""
    lifts = [s.lift for s in rs if not np.isnan(s.lift)]
    return float(np.mean(lifts)) if lifts else -np.inf


def choose(seeds: dict[str, list[Seed]], candidates: Sequence[str]) -> str:
    """The candidate with the higher mean evaluation success; ties (within ``TIE``): the higher
    lift reward (:func:`mean_lift`), then the first named."""
    means = {m: float(np.mean([s.success for s in seeds[m]])) for m in candidates}
    top = max(means.values())
    tied = [m for m in candidates if means[m] >= top - TIE]
    return max(tied, key=lambda m: mean_lift(seeds[m]))


def decide(seeds: dict[str, list[Seed]], candidates: Sequence[str], baselines: Sequence[str], *,
           success: float, seeds_needed: int, budget: float) -> list[str]:
    """The claims, one Markdown bullet each: per candidate (the chosen one first) whether it
    lifts and whether it beats the best baseline; ``interim`` while any seed's readouts end
    (``Seed.frames``: its last evaluation by the cut) short of ``budget``."""
    at = min(s.frames for rs in seeds.values() for s in rs)
    final = at >= budget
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
        above = all(means[m] > means[x] + TIE for x in baselines)
        beats = above and lo > 0  # False without a CI (NaN)
        word = ("holds" if beats else "does not hold") if final else ("so far met" if beats else "so far not met")
        vs = ", ".join(f"{x} {means[x]:.3g}" for x in baselines)
        out.append(f"- claim 2, {m} beats the baselines: {state}**{word}**: {means[m]:.3g} against {vs}; "
                   f"{m} - {best} = {means[m] - means[best]:+.3g}, "
                   + ("no 95 % CI (a method with one seed)" if np.isnan(lo) else f"95 % CI [{lo:+.3g}, {hi:+.3g}]"))
        out.append(lift_line(seeds, m, baselines, state))
    return out


def lift_line(seeds: dict[str, list[Seed]], m: str, baselines: Sequence[str], state: str) -> str:
    """The paper's own readout (its Figure 3 plots the lifting reward in training), beside the
    claims and not one of them: ``m``'s mean lift reward per step against each baseline's, and the
    95 % bootstrap CI of ``m`` less the baseline with the most (seeds that logged none left out)."""
    lifts = {x: np.array([s.lift for s in seeds[x] if not np.isnan(s.lift)]) for x in (m, *baselines)}
    mean = {x: float(v.mean()) if len(v) else float("nan") for x, v in lifts.items()}
    best = max(baselines, key=lambda x: -np.inf if np.isnan(mean[x]) else mean[x])
    lo, hi = difference_ci(lifts[m], lifts[best])
    vs = ", ".join(f"{x} {num(mean[x])}" for x in baselines)
    return (f"- the paper's readout, {m}'s lift reward per step (last 10 % of frames; not a declared claim): "
            f"{state}{num(mean[m])} against {vs}; {m} - {best} = {mean[m] - mean[best]:+.3g}, "
            + ("no 95 % CI (a method with fewer than two seeds)" if np.isnan(lo) else f"95 % CI [{lo:+.3g}, {hi:+.3g}]"))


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
    items = list(dict.fromkeys(x.strip() for x in text.split(",") if x.strip()))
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
    parser.add_argument("--allow-mixed", action="store_true", help="decide from runs of different figures "
                        "(W&B groups, envs) together")
    parser.add_argument("--at", type=float, help="read each run at its first evaluation at or past this many "
                        "frames: an interim stage (default: --budget)")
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
        if not args.budget > 0:
            raise plot.PlotError(f"--budget {args.budget:g}: frames, above 0")
        at = args.budget if args.at is None else args.at
        if not 0 < at <= args.budget:
            raise plot.PlotError(f"--at {at:g}: frames above 0, at most --budget ({args.budget:g}): "
                                 "the claims are decided at the budget")
        if args.last < 1:
            raise plot.PlotError(f"--last {args.last}: at least 1 evaluation")
        runs = plot.load_runs(args.paths)
        if not args.allow_mixed:
            plot.check_one_figure(runs)
        methods = plot.group(runs, plot.method_keys(runs, args.group_by))
        for flag, wanted in (("--candidates", candidates), ("--baselines", baselines)):
            missing = [m for m in wanted if m not in methods]
            if missing:
                raise plot.PlotError(f"{flag}: no method {', '.join(missing)}; methods: {', '.join(methods)}")
        seeds = {m: [readouts(m, r, at, args.last) for r in methods[m]] for m in (*candidates, *baselines)}
        for m, rs in seeds.items():
            bare = [r.path.name for r, s in zip(methods[m], rs) if np.isnan(s.success)]
            if bare:
                raise plot.PlotError(f"{m}: no {plot.EVAL} logged by {', '.join(bare)} (evaluation.every_frames "
                                     "null, or not yet at its first evaluation)")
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
                           budget=args.budget)))


if __name__ == "__main__":
    main()
