"""Watch a trained policy: a GIF per episode and one contact sheet PNG.

    MUJOCO_GL=egl python -m empower_rl.analysis.video ~/runs/ab_average/batch-s4 --episodes 3 --out docs/results/lift

loads the run's last checkpoint (its networks and the config it was trained with), runs the
policy by its mode (``ExplorationType.DETERMINISTIC``, as evaluation does) on the gymnasium
class of the run's task with ``render_mode="rgb_array"`` (offscreen: ``MUJOCO_GL=egl``),
``--episodes`` episodes from reset seeds ``--seed``, ``--seed + 1``, ..., and writes
``<out>_ep<i>.gif`` for each and ``<out>_sheet.png`` (``--out`` by default
``<run>/videos/policy_<frames>``, beside the run's evaluation GIFs): one row per episode, ``--columns``
frames evenly spaced in time, each titled with its step, the object's height above rest and
whether the fingers grasp it; the row says the episode's return.

A skill run (``reward=diayn``, ``reward=empowerment_diayn``) plays one skill held fixed for
the whole episode: ``--skill k`` that one, ``--all-skills`` (the default for such a run) each
in turn, from the same reset seeds, so that the rows differ by the skill only; the files are
``<out>_skill<k>_ep<i>.gif`` and the sheet has a row per skill and episode.

The checkpoint must be one this code can load (the same networks); a run trained by an older
frozen worktree is rendered by that worktree's code with this file on the path.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from empower_rl.errors import ConfigError
from empower_rl.evaluate import render_episode, skill_count


class VideoError(Exception):
    """Bad input: one line, nothing written."""


def load_policy(run_dir: Path):
    """``(env config, policy, frames trained)`` from ``run_dir``'s last checkpoint."""
    from empower_rl import checkpoint
    from empower_rl.build import build_pieces

    if checkpoint.existing(run_dir) is None:
        raise VideoError(f"{run_dir}: no checkpoint (checkpoints/last.pt); train first, or name a run directory")
    state = checkpoint.load(run_dir)
    cfg = OmegaConf.create(state["config"])
    env_cfg, _, algorithm = build_pieces(cfg)
    try:  # a checkpoint of an older empower-rl: one line, not torch's key listing
        checkpoint.restore(algorithm, state["algorithm"], part="algorithm", source=str(run_dir))
    except ConfigError as err:
        raise VideoError(f"{err}; analyse it with the code it was trained with (a worktree of that commit)") from None
    algorithm.eval()
    return env_cfg, algorithm.policy, int(state["frames"])


def contact_sheet(rows: Sequence[tuple[list[np.ndarray], list[dict], float]], out: Path, *, columns: int,
                  title: str, labels: Sequence[str] | None = None) -> None:
    """A grid: one row per episode (``labels``: what each row is), ``columns`` frames evenly spaced over it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), columns, figsize=(1.9 * columns, 2.1 * len(rows)), squeeze=False)
    for r, (frames, infos, total) in enumerate(rows):
        picks = np.linspace(0, len(frames) - 1, columns).round().astype(int)
        for c, t in enumerate(picks):
            ax = axes[r, c]
            ax.imshow(frames[t])
            ax.set_xticks([])
            ax.set_yticks([])
            h = float(infos[t].get("object_height", np.nan))
            grasp = " grasp" if bool(infos[t].get("grasp", False)) else ""
            ax.set_title(f"t={t}  h={100 * h:.1f} cm{grasp}", fontsize=7)
        axes[r, 0].set_ylabel(f"{labels[r] if labels else f'episode {r}'}\nreturn {total:.1f}", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m empower_rl.analysis.video", description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="a run directory with checkpoints/last.pt")
    parser.add_argument("--out", type=Path, default=None, help="prefix of the files written (<out>_ep0.gif, "
                        "<out>_sheet.png; default: <run>/videos/policy_<frames>, beside its evaluation GIFs)")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the first episode")
    parser.add_argument("--columns", type=int, default=8, help="frames per episode on the contact sheet")
    parser.add_argument("--size", type=int, default=192, help="frame width and height, pixels")
    parser.add_argument("--no-gif", action="store_true", help="only the contact sheet")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--skill", type=int, default=None, help="a skill run: play this skill (0 to K-1)")
    which.add_argument("--all-skills", action="store_true", help="a skill run: play each skill (its default)")
    args = parser.parse_args(argv)
    try:
        if args.episodes < 1 or args.columns < 1:
            raise VideoError(f"--episodes={args.episodes} --columns={args.columns}: both must be >= 1")
        if not args.run.is_dir():
            raise VideoError(f"{args.run}: no such run directory")
        env_cfg, policy, frames_trained = load_policy(args.run)
        skills = skill_count(env_cfg)
        if skills is None and (args.skill is not None or args.all_skills):
            raise VideoError(f"{args.run}: its reward reads no skill, so --skill/--all-skills do not apply")
        if skills is not None and args.skill is not None and not 0 <= args.skill < skills:
            raise VideoError(f"--skill={args.skill}: {args.run} has {skills} skills, 0-{skills - 1}")
    except VideoError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    import imageio.v3 as iio

    if args.out is None:  # next to the run: its evaluation GIFs are in <run>/videos too
        args.out = args.run / "videos" / f"policy_{frames_trained}"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    played = [None] if skills is None else [args.skill] if args.skill is not None else list(range(skills))
    jobs = [(k, i) for k in played for i in range(args.episodes)]
    rows = [render_episode(env_cfg, policy, seed=args.seed + i, size=args.size, skill=None if k is None else (k, skills))
            for k, i in jobs]
    names = [f"ep{i}" if k is None else f"skill{k}_ep{i}" for k, i in jobs]
    written = []
    if not args.no_gif:
        for name, (frames, _, _) in zip(names, rows, strict=True):
            path = args.out.parent / f"{args.out.name}_{name}.gif"
            iio.imwrite(path, np.stack(frames), duration=40, loop=0)
            written.append(str(path))
    sheet = args.out.parent / f"{args.out.name}_sheet.png"
    title = f"{args.run.name}: {env_cfg['task']}, {frames_trained:,} frames, deterministic policy, reset seeds {args.seed}-{args.seed + args.episodes - 1}"
    labels = [f"episode {i}" if k is None else f"skill {k}, episode {i}" for k, i in jobs]
    contact_sheet(rows, sheet, columns=args.columns, title=title, labels=labels)
    written.append(str(sheet))
    returns = ", ".join(f"{total:.1f}" for _, _, total in rows)
    print(f"{args.run}: {len(rows)} episodes, returns {returns}; wrote {', '.join(written)}")


if __name__ == "__main__":
    main()
