"""Success rate against frames of one run, from its CSV scalars: a table and a PNG.

    python -m empower_rl.analysis.success_curve outputs/her_long --png docs/offpolicy_her.png

Reads ``<run>/csv/scalars/eval/success_rate.csv`` (the deterministic evaluation) and
``train/success_rate.csv`` (episodes ending in collected batches, exploring), plus
``perf/frames_per_s.csv``; prints a Markdown table of the evaluations. Needs matplotlib for
``--png`` only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from empower_rl.analysis.plot import pyplot, save_figure
from empower_rl.analysis.runs import scalars


def table(run_dir: Path, every: int = 1) -> str:
    """Markdown rows: frames, eval success, eval return, mean train success since the last
    row; one row per ``every`` evaluations (and the last one)."""
    evals, returns = scalars(run_dir, "eval/success_rate"), dict(scalars(run_dir, "eval/episode_return"))
    train = scalars(run_dir, "train/success_rate")
    lines = ["| frames | eval success | eval return | train success (since last eval) |", "|---|---|---|---|"]
    last = 0
    for i, (frame, success) in enumerate(evals):
        if (i + 1) % every and i != len(evals) - 1:
            continue
        window = [v for f, v in train if last < f <= frame]
        mean = sum(window) / len(window) if window else float("nan")
        lines.append(f"| {frame:,} | {success:.2f} | {returns.get(frame, float('nan')):.2f} | {mean:.3f} |")
        last = frame
    return "\n".join(lines)


def plot(run_dir: Path, png: Path, title: str) -> None:
    fig, ax = pyplot().subplots(figsize=(6, 3.5))
    for name, label, style in (("train/success_rate", "train (exploring)", {"lw": 0.6, "alpha": 0.6}),
                               ("eval/success_rate", "eval (deterministic)", {"lw": 1.4, "marker": "o", "ms": 3})):
        rows = scalars(run_dir, name)
        if rows:
            ax.plot(*zip(*rows), label=label, **style)
    ax.set(xlabel="frames", ylabel="success rate", ylim=(-0.02, 1.02), title=title)
    ax.grid(alpha=0.3)
    ax.legend()
    save_figure(fig, png)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--png", type=Path, default=None)
    parser.add_argument("--title", default="success rate")
    parser.add_argument("--every", type=int, default=1, help="one table row per this many evaluations")
    args = parser.parse_args(argv)
    fps = [v for _, v in scalars(args.run_dir, "perf/frames_per_s")]
    print(table(args.run_dir, every=args.every))
    if fps:
        busy = sum(v for _, v in scalars(args.run_dir, "perf/collect_s") + scalars(args.run_dir, "perf/update_s"))
        frames = scalars(args.run_dir, "perf/frames_per_s")[-1][0]
        print(f"\nframes/s per batch: median {sorted(fps)[len(fps) // 2]:.0f}; "
              f"{frames:,} frames in {busy / 3600:.2f} h of collecting and training ({frames / busy:.0f} frames/s)")
    if args.png is not None:
        plot(args.run_dir, args.png, args.title)


if __name__ == "__main__":
    main()
