"""Watch a trained policy: a GIF per episode and one contact sheet PNG.

    MUJOCO_GL=egl python -m empower_rl.analysis.video ~/runs/ab_average/batch-s4 --episodes 3 --out docs/results/lift

loads the run's last checkpoint (its networks and the config it was trained with), runs the
policy by its mode (``ExplorationType.DETERMINISTIC``, as evaluation does) on the gymnasium
class of the run's task with ``render_mode="rgb_array"`` (offscreen: ``MUJOCO_GL=egl``),
``--episodes`` episodes from reset seeds ``--seed``, ``--seed + 1``, ..., and writes
``<out>_ep<i>.gif`` for each and ``<out>_sheet.png``: one row per episode, ``--columns``
frames evenly spaced in time, each titled with its step, the object's height above rest and
whether the fingers grasp it; the row says the episode's return.

The checkpoint must be one this code can load (the same networks); a run trained by an older
frozen worktree is rendered by that worktree's code with this file on the path.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict


class VideoError(Exception):
    """Bad input: one line, nothing written."""


def load_policy(run_dir: Path):
    """``(env config, policy, frames trained)`` from ``run_dir``'s last checkpoint."""
    from empower_rl import checkpoint
    from empower_rl.train import build_pieces

    if checkpoint.existing(run_dir) is None:
        raise VideoError(f"{run_dir}: no checkpoint (checkpoints/last.pt); train first, or name a run directory")
    state = checkpoint.load(run_dir)
    cfg = OmegaConf.create(state["config"])
    env_cfg, _, algorithm = build_pieces(cfg)
    algorithm.load_state_dict(state["algorithm"])
    algorithm.eval()
    return env_cfg, algorithm.policy, int(state["frames"])


def episode(env_cfg: dict, policy, *, seed: int, size: int) -> tuple[list[np.ndarray], list[dict], float]:
    """Frames, per-step info and the extrinsic return of one deterministic episode."""
    import gymnasium as gym
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    import envs  # noqa: F401  (registers the suite)

    env = gym.make(env_cfg["task"], render_mode="rgb_array", width=size, height=size,
                   max_episode_steps=env_cfg.get("max_episode_steps"), **dict(env_cfg.get("kwargs") or {}))
    keys = list(env_cfg["policy_keys"])
    try:
        obs, info = env.reset(seed=seed)
        frames, infos, total, done = [env.render()], [info], 0.0, False
        while not done:
            td = TensorDict({k: torch.as_tensor(np.asarray(obs[k]), dtype=torch.float32)[None] for k in keys}, [1])
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                action = policy(td)["action"][0].numpy()
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            done = terminated or truncated
            frames.append(env.render())
            infos.append(info)
        return frames, infos, total
    finally:
        env.close()


def contact_sheet(rows: Sequence[tuple[list[np.ndarray], list[dict], float]], out: Path, *, columns: int,
                  title: str) -> None:
    """A grid: one row per episode, ``columns`` frames evenly spaced over it."""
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
        axes[r, 0].set_ylabel(f"episode {r}\nreturn {total:.1f}", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m empower_rl.analysis.video", description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="a run directory with checkpoints/last.pt")
    parser.add_argument("--out", type=Path, required=True, help="prefix of the files written (<out>_ep0.gif, <out>_sheet.png)")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the first episode")
    parser.add_argument("--columns", type=int, default=8, help="frames per episode on the contact sheet")
    parser.add_argument("--size", type=int, default=192, help="frame width and height, pixels")
    parser.add_argument("--no-gif", action="store_true", help="only the contact sheet")
    args = parser.parse_args(argv)
    try:
        if args.episodes < 1 or args.columns < 1:
            raise VideoError(f"--episodes={args.episodes} --columns={args.columns}: both must be >= 1")
        if not args.run.is_dir():
            raise VideoError(f"{args.run}: no such run directory")
        env_cfg, policy, frames_trained = load_policy(args.run)
    except VideoError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    import imageio.v3 as iio

    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = [episode(env_cfg, policy, seed=args.seed + i, size=args.size) for i in range(args.episodes)]
    written = []
    if not args.no_gif:
        for i, (frames, _, _) in enumerate(rows):
            path = args.out.parent / f"{args.out.name}_ep{i}.gif"
            iio.imwrite(path, np.stack(frames), duration=40, loop=0)
            written.append(str(path))
    sheet = args.out.parent / f"{args.out.name}_sheet.png"
    title = f"{args.run.name}: {env_cfg['task']}, {frames_trained:,} frames, deterministic policy, reset seeds {args.seed}-{args.seed + args.episodes - 1}"
    contact_sheet(rows, sheet, columns=args.columns, title=title)
    written.append(str(sheet))
    returns = ", ".join(f"{total:.1f}" for _, _, total in rows)
    print(f"{args.run}: {args.episodes} episodes, returns {returns}; wrote {', '.join(written)}")


if __name__ == "__main__":
    main()
