"""A figure's learning curves from its sweep: mean over seeds, 95 % CI, and a Markdown table.

    python -m empower_rl.analysis.plot ~/runs/fig3a_box --metric reward/extrinsic --out fig3a.png --table fig3a.md
    python -m empower_rl.analysis.plot ~/runs/fig3e_pick_place --metric eval/success_rate --minmax --out fig3e.png
    python -m empower_rl.analysis.plot ~/runs/fig3a_box --metric eval/success_rate --per-run   # one row per seed too

Arguments are run directories or folders holding them (a sweep, a folder of sweeps); the figure
goes to ``--out``, else next to them (:func:`default_out`: ``<sweep>/reward_extrinsic.png``). Runs
are grouped into methods by the Hydra choice that tells them apart (reward in Figure
3(a)-(d), method in 3(e), algorithm in 4; ``--group-by`` names another choice or config
key). Each method draws the mean over its seeds, a 95 % confidence interval (percentile
bootstrap over seeds, fixed rng seed) and, with ``--minmax``, its lowest and highest seed
dashed, as the paper's Figure 3(e).

Seeds log at their own frames: each is interpolated onto the union of the method's logged
frames from the latest first frame to the earliest last one, so a method's curve, and its
final value, stop where its shortest seed stopped; the table says how far the longest got.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from empower_rl.analysis.runs import Run, find_runs, metric_names, scalars

CI = 0.95
RESAMPLES = 2000
LIFT = "reward/extrinsic"  # a seed has lifted once this batch mean is above 0
EVAL = "eval/success_rate"  # the deterministic policy's; issue 26's goal reads its last five
LAST_EVALS = 5
DIAGNOSTICS = (LIFT, "train/contact_fraction", "train/grasp_fraction", "train/object_moved_fraction",
               "train/object_height_mean", "train/object_height_max", "train/tipped_fraction",
               "train/lift_tipped_fraction", "train/entropy", "train/empowerment_share",
               "train/auc_moved/empowerment", "reward/threshold")
NOT_A_METHOD = ("logger",)  # choices that change where a run logs, not what it learns


class PlotError(ValueError):
    """Bad input: the message names it in one line."""


@dataclass
class Curve:
    """One method's curve of one metric: ``seeds`` [n, T] on the common ``frames`` [T]."""

    frames: np.ndarray
    seeds: np.ndarray
    mean: np.ndarray
    lo: np.ndarray  # 95 % CI of the mean; NaN with one seed
    hi: np.ndarray

    @property
    def min(self) -> np.ndarray:
        return self.seeds.min(axis=0)

    @property
    def max(self) -> np.ndarray:
        return self.seeds.max(axis=0)


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` logged points (the first points average fewer)."""
    values = np.asarray(values, dtype=float)
    if window <= 1:
        return values
    total = np.concatenate([[0.0], np.cumsum(values)])
    end = np.arange(1, len(values) + 1)
    start = np.maximum(end - window, 0)
    return (total[end] - total[start]) / (end - start)


def bootstrap_ci(samples: np.ndarray, *, resamples: int = RESAMPLES, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """95 % percentile-bootstrap CI of the mean over axis 0 (seeds) of ``samples`` [n, ...].

    Each resample draws n seeds with replacement, the same draw at every frame (a seed's
    curve stays whole). NaN where n < 2.
    """
    samples = np.asarray(samples, dtype=float)
    n, shape = len(samples), samples.shape[1:]
    if n < 2:
        return np.full(shape, np.nan), np.full(shape, np.nan)
    draws = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    counts = np.zeros((resamples, n))
    np.add.at(counts, (np.arange(resamples)[:, None], draws), 1.0)
    means = counts @ samples.reshape(n, -1) / n  # [resamples, prod(shape)]
    lo, hi = np.percentile(means, [50 * (1 - CI), 100 - 50 * (1 - CI)], axis=0)
    return lo.reshape(shape), hi.reshape(shape)


def curve(series: Sequence[tuple[np.ndarray, np.ndarray]], *, window: int = 1, resamples: int = RESAMPLES) -> Curve:
    """Mean and CI over seeds of ``series``, one ``(frames, values)`` pair per seed, each
    smoothed over ``window`` points and interpolated onto the common frames."""
    start, end = max(f[0] for f, _ in series), min(f[-1] for f, _ in series)
    if start > end:
        raise PlotError(f"seeds share no frames: one starts at {start:,.0f}, after another ends at {end:,.0f}")
    frames = np.unique(np.concatenate([f for f, _ in series]))
    frames = frames[(frames >= start) & (frames <= end)]
    seeds = np.stack([np.interp(frames, f, smooth(v, window)) for f, v in series])
    lo, hi = bootstrap_ci(seeds, resamples=resamples)
    return Curve(frames, seeds, seeds.mean(axis=0), lo, hi)


def series(run: Run, metric: str, max_frames: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """A run's ``(frames, values)``, sorted, up to ``max_frames``; a frame logged twice (a run
    resumed in place past its checkpoint) keeps its later value. None when the run never
    logged ``metric`` (by ``max_frames``)."""
    rows = sorted((f, v) for f, v in dict(scalars(run.path, metric)).items() if max_frames is None or f <= max_frames)
    if not rows:
        return None
    frames, values = np.array(rows, dtype=float).T
    return frames, values


# ---------------------------------------------------------------- runs, methods, checks

def load_runs(paths: Sequence[Path]) -> list[Run]:
    runs: dict[Path, Run] = {}
    for path in paths:
        if not Path(path).is_dir():
            raise PlotError(f"{path}: no such directory")
        found = find_runs(path)
        if not found:
            raise PlotError(f"{path}: no runs in it (a run directory holds csv/scalars/)")
        runs.update((p.resolve(), Run.load(p)) for p in found)
    return list(runs.values())


def check_one_figure(runs: Sequence[Run]) -> None:
    """Refuse runs of different figures: another W&B group (``logger.group``) or env."""
    for name, of in (("W&B group", lambda r: r.figure), ("env", lambda r: r.select("env"))):
        first: dict[object, Path] = {}
        for run in runs:
            first.setdefault(of(run), run.path)
        if len(first) > 1:
            seen = " vs ".join(f"{name} {value} ({path})" for value, path in first.items())
            raise PlotError(f"runs of different figures mixed: {seen}; pass --allow-mixed to plot them together")


def check_metrics(runs: Sequence[Run], metrics: Sequence[str]) -> None:
    logged = sorted(set().union(*(metric_names(r.path) for r in runs)))
    for metric in metrics:
        if metric not in logged:
            raise PlotError(f"--metric {metric}: no run logged it; logged: {', '.join(logged)}")


def method_keys(runs: Sequence[Run], group_by: Sequence[str] | None) -> list[str]:
    """The keys whose values name the methods: ``group_by`` if given (each checked); else,
    of the Hydra choices that differ across runs (``logger`` aside), the first that alone
    splits the runs as all of them together do, in Hydra's order (the defaults list read
    backwards: method, ..., reward, algorithm; experiment last, as figure3e_her is one half
    of fig3e_pick_place), or all of them when none does; else the differing command-line
    overrides other than seed."""
    if group_by:
        for key in group_by:
            if all(r.select(key) is None for r in runs):
                choices = sorted(set().union(*(r.choices for r in runs)))
                raise PlotError(f"--group-by {key}: no run has it; Hydra choices: {', '.join(choices) or 'none'}")
        return list(group_by)
    differing = [k for k in dict.fromkeys(k for r in runs for k in r.choices)
                 if k not in NOT_A_METHOD and len({r.choices.get(k) for r in runs}) > 1]
    if not differing:
        keys = dict.fromkeys(o.lstrip("+~").split("=", 1)[0] for r in runs for o in r.overrides if "=" in o)
        return [k for k in keys if k != "seed" and len({str(r.select(k)) for r in runs}) > 1]
    whole = partition(runs, differing)
    alone = sorted(differing, key=lambda k: k == "experiment")
    return next(([k] for k in alone if partition(runs, [k]) == whole), differing)


def partition(runs: Sequence[Run], keys: Sequence[str]) -> set[frozenset[int]]:
    return {frozenset(id(r) for r in rs) for rs in group(runs, keys).values()}


def group(runs: Sequence[Run], keys: Sequence[str]) -> dict[str, list[Run]]:
    """Methods in order of first appearance: label (the values of ``keys``) -> runs. A key a
    run does not have (``reward.adaptive.average`` of a reward without a mix) is left out of
    its label, unless that would give two methods one label."""
    values = [tuple(run.select(k) for k in keys) for run in runs]
    full = [", ".join(map(str, v)) for v in values]
    short = [", ".join(str(x) for x in v if x is not None) for v in values]
    labels = short if len(set(short)) == len(set(full)) else full
    methods: dict[str, list[Run]] = {}
    for run, label in zip(runs, labels):
        methods.setdefault(label or run.figure or "all runs", []).append(run)
    return methods


# ---------------------------------------------------------------- table and figure

def cell(values: np.ndarray) -> str:
    """``mean [lo, hi]`` over seeds (the mean alone for one seed)."""
    values = np.asarray(values, dtype=float)
    lo, hi = bootstrap_ci(values)
    mean = f"{values.mean():.3g}"
    return mean if np.isnan(lo) else f"{mean} [{lo:.3g}, {hi:.3g}]"


def lift_frame(s: tuple[np.ndarray, np.ndarray] | None) -> float | None:
    """The first frame of a ``reward/extrinsic`` series above 0; None if it never is."""
    if s is None or not (s[1] > 0).any():
        return None
    return s[0][np.argmax(s[1] > 0)]


def first_lift(runs: Sequence[Run], max_frames: float | None = None) -> str:
    """Mean frame of each seed's first batch with ``reward/extrinsic`` > 0, over the seeds
    that ever lifted, and how many did."""
    firsts = [f for f in (lift_frame(series(run, LIFT, max_frames)) for run in runs) if f is not None]
    seeds = f"{len(firsts)}/{len(runs)} seeds"
    return f"{np.mean(firsts):,.0f} ({seeds})" if firsts else f"never ({seeds})"


def last_tenth(c: Curve) -> np.ndarray:
    """Each seed's mean over the last 10 % of the curve's frames."""
    return c.seeds[:, c.frames >= 0.9 * c.frames[-1]].mean(axis=1)


def scheduled(run: Run, metric: str = EVAL, max_frames: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """A run's evaluations of ``metric`` (``series``) on its schedule: those at the first batch
    end at or past each multiple of ``evaluation.every_frames``, and its last one (by
    ``max_frames``). What goes: the evaluation a job's end adds off the schedule, which a job
    stopped at a stage of ``analysis.staged`` and resumed has where the uninterrupted run has
    none (a stage ending at 250k of a 100k schedule: 252k), so the last five read the same
    evaluations as the uninterrupted run's. A run without the two settings keeps them all."""
    s = series(run, metric, max_frames)
    every, batch = run.select("evaluation.every_frames"), run.select("collector.frames_per_batch")
    if s is None or not every or not batch:
        return s
    frames, values = s
    keep = frames % int(every) < int(batch)
    keep[-1] = True
    return frames[keep], values[keep]


def last_evals(run: Run, max_frames: float | None = None, n: int = LAST_EVALS) -> float:
    """The mean of a run's last ``n`` scheduled ``eval/success_rate`` values (NaN without any)."""
    s = scheduled(run, EVAL, max_frames)
    return float("nan") if s is None else float(s[1][-n:].mean())


def frames_reached(runs: Sequence[Run], metric: str, max_frames: float | None = None) -> str:
    ends = [s[0][-1] for s in (series(r, metric, max_frames) for r in runs) if s is not None]
    lo, hi = min(ends), max(ends)
    return f"{lo:,.0f}" if lo == hi else f"{lo:,.0f} (longest {hi:,.0f})"


def curves_of(methods: dict[str, list[Run]], metrics: Sequence[str], *, window: int = 1,
              max_frames: float | None = None) -> dict[tuple[str, str], Curve]:
    """(method, metric) -> Curve over the method's runs that logged the metric, for the
    ``metrics`` and the diagnostics any run logged."""
    logged = set().union(*(metric_names(r.path) for rs in methods.values() for r in rs))
    out = {}
    for label, runs in methods.items():
        for metric in dict.fromkeys([*metrics, *(d for d in DIAGNOSTICS if d in logged)]):
            found = [s for s in (series(r, metric, max_frames) for r in runs) if s is not None]
            if found:
                try:
                    out[label, metric] = curve(found, window=window)
                except PlotError as err:
                    raise PlotError(f"{metric} of method {label}: {err}") from None
    return out


def table(methods: dict[str, list[Run]], curves: dict[tuple[str, str], Curve], metrics: Sequence[str],
          max_frames: float | None = None) -> str:
    """Markdown: per method, seeds, frames, final and best of each metric, the first lift and
    the diagnostics' means over the last 10 % of frames (mean [95 % CI] over seeds), all of
    the curves as drawn."""
    runs = [r for rs in methods.values() for r in rs]
    diagnostics = [d for d in DIAGNOSTICS if any((label, d) in curves for label in methods)]
    lift = any(series(r, LIFT, max_frames) is not None for r in runs)
    evals = any(series(r, EVAL, max_frames) is not None for r in runs)
    header = ["method", "seeds", "frames"] + [f"{m} {w}" for m in metrics for w in ("final", "best")]
    header += ["first lift (frames)"] * lift + [f"{EVAL} (last {LAST_EVALS})"] * evals
    header += [f"{d} (last 10 %)" for d in diagnostics]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, rs in methods.items():
        row = [label, str(len(rs)), frames_reached(rs, metrics[0], max_frames) if (label, metrics[0]) in curves else "–"]
        for m in metrics:
            c = curves.get((label, m))
            n = "" if c is None or len(c.seeds) == len(rs) else f" (n={len(c.seeds)})"
            row += [cell(c.seeds[:, -1]) + n, cell(c.seeds.max(axis=1)) + n] if c is not None else ["–", "–"]
        row += [first_lift(rs, max_frames)] * lift
        row += [cell(np.array([last_evals(r, max_frames) for r in rs]))] * evals
        row += [cell(last_tenth(curves[label, d])) if (label, d) in curves else "–" for d in diagnostics]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def per_run(methods: dict[str, list[Run]], metrics: Sequence[str], max_frames: float | None = None) -> str:
    """Markdown, one row per run: its frames, each metric's and diagnostic's mean over the
    run's own last 10 % of frames (the logged values, unsmoothed), how many logged batches
    had ``reward/extrinsic`` > 0, and its first such frame."""
    runs = [r for rs in methods.values() for r in rs]
    logged = set().union(*(metric_names(r.path) for r in runs))
    columns = list(dict.fromkeys([*metrics, *(d for d in DIAGNOSTICS if d in logged)]))
    lift = LIFT in logged
    evals = EVAL in logged
    header = ["method", "run", "seed", "frames", *(f"{m} (last 10 %)" for m in columns)]
    header += [f"{EVAL} (last {LAST_EVALS})"] * evals
    header += ["batches with lift reward", "first lift (frames)"] * lift
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, rs in methods.items():
        for run in rs:
            found = {m: series(run, m, max_frames) for m in columns}
            ends = [s[0][-1] for s in found.values() if s is not None]
            row = [label, run.path.name, str(run.select("seed")), f"{max(ends):,.0f}" if ends else "–"]
            for s in found.values():
                row.append("–" if s is None else f"{s[1][s[0] >= 0.9 * s[0][-1]].mean():.3g}")
            row += [f"{last_evals(run, max_frames):.3g}"] * evals
            if lift:
                s = found[LIFT] if LIFT in found else series(run, LIFT, max_frames)
                first = lift_frame(s)
                row += [str(0 if s is None else int((s[1] > 0).sum())), "never" if first is None else f"{first:,.0f}"]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def pyplot():
    """matplotlib's ``pyplot`` on the Agg backend (files, no display): every tool's figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path, *, title: str | None = None, fontsize: float | None = None, dpi: int = 110) -> None:
    """``fig`` laid out (under ``title``, if any) and written to ``out``, then closed."""
    if title is not None:
        fig.suptitle(title, **({} if fontsize is None else {"fontsize": fontsize}))
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    pyplot().close(fig)


def draw(curves: dict[tuple[str, str], Curve], labels: Sequence[str], metrics: Sequence[str], out: Path, *,
         minmax: bool, title: str) -> None:
    from matplotlib.ticker import EngFormatter

    plt = pyplot()

    fig, axes = plt.subplots(1, len(metrics), figsize=(5.5 * len(metrics), 3.8), squeeze=False)
    # one colour per method: tab10 (the C0-C9 cycle) up to ten, tab20 beyond (C10 would repeat C0)
    palette = plt.get_cmap("tab10" if len(labels) <= 10 else "tab20").colors
    for ax, metric in zip(axes[0], metrics):
        for i, label in enumerate(labels):
            c = curves.get((label, metric))
            if c is None:
                continue
            ax.plot(c.frames, c.mean, color=palette[i % len(palette)], lw=1.5, label=f"{label} (n={len(c.seeds)})")
            if len(c.seeds) > 1:
                ax.fill_between(c.frames, c.lo, c.hi, color=palette[i % len(palette)], alpha=0.2, lw=0)
            if minmax:
                ax.plot(c.frames, c.min, color=palette[i % len(palette)], lw=0.8, ls="--")
                ax.plot(c.frames, c.max, color=palette[i % len(palette)], lw=0.8, ls="--")
        ax.set(xlabel="frames", ylabel=metric)
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 500k, 1M: no overlapping six-digit ticks
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    save_figure(fig, out, title=title, dpi=120)


def default_out(paths: Sequence[Path], metrics: Sequence[str]) -> Path:
    """Where the figure goes without ``--out``: next to the runs, in the one directory given
    (a run, a sweep) or in the deepest directory holding all those given; named by the metrics
    (``reward/extrinsic`` -> ``reward_extrinsic.png``)."""
    import os

    where = Path(paths[0]) if len(paths) == 1 else Path(os.path.commonpath([Path(p).resolve() for p in paths]))
    return where / ("+".join(m.replace("/", "_") for m in metrics) + ".png")


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path, help="run directories, sweeps, or folders of them")
    parser.add_argument("--metric", action="append", required=True, help="a logged scalar, e.g. reward/extrinsic")
    parser.add_argument("--out", type=Path, help="the figure (PNG, PDF, ...): one panel per metric (default: "
                        "<metrics>.png in the run or sweep directory given, or in the directory holding those given)")
    parser.add_argument("--table", type=Path, help="write the Markdown table here (else it is printed)")
    parser.add_argument("--minmax", action="store_true", help="dashed lowest and highest seed, as Figure 3(e)")
    parser.add_argument("--group-by", action="append", help="Hydra choice or config key naming the methods")
    parser.add_argument("--smooth", type=int, default=1, help="trailing mean over this many logged points")
    parser.add_argument("--allow-mixed", action="store_true", help="plot runs of different figures together")
    parser.add_argument("--title", help="default: the runs' W&B group")
    parser.add_argument("--per-run", action="store_true", help="a second table, one row per run: each metric "
                        "over the run's last 10 %% of frames, its lifting batches and first lift")
    parser.add_argument("--max-frames", type=float, help="cut every run at this many frames (seeds that went "
                        "further are compared at the same budget)")
    args = parser.parse_args(argv)
    try:
        runs = load_runs(args.paths)
        if not args.allow_mixed:
            check_one_figure(runs)
        check_metrics(runs, args.metric)
        keys = method_keys(runs, args.group_by)
        methods = group(runs, keys)
        curves = curves_of(methods, args.metric, window=args.smooth, max_frames=args.max_frames)
    except PlotError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    figures = dict.fromkeys(r.figure for r in runs if r.figure)
    title = args.title or ", ".join(figures) or ", ".join(p.name for p in args.paths)
    text = table(methods, curves, args.metric, args.max_frames)
    if args.per_run:
        text += "\n\nPer run, last 10 % of its frames:\n\n" + per_run(methods, args.metric, args.max_frames)
    wrote = []
    out = args.out if args.out is not None else default_out(args.paths, args.metric)
    draw(curves, list(methods), args.metric, out, minmax=args.minmax, title=title)
    wrote.append(str(out))
    if args.table is not None:
        args.table.write_text(f"{title}: {', '.join(args.metric)}; mean [95 % CI] over seeds\n\n{text}\n")
        wrote.append(str(args.table))
    else:
        print(text)
    counts = ", ".join(f"{label} {len(rs)}" for label, rs in methods.items())
    print(f"{title}: {len(runs)} runs in {len(methods)} methods by {'+'.join(keys) or '-'} ({counts})"
          + (f"; wrote {', '.join(wrote)}" if wrote else ""))


if __name__ == "__main__":
    main()
