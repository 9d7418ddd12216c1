"""Render a task under a random or scripted policy to a PNG (one frame) or a GIF (a video).

    MUJOCO_GL=egl python -m envs.render EmpowerRL/FetchBox-v0 --out docs/fetch_box.png
    MUJOCO_GL=egl python -m envs.render EmpowerRL/PR2Box-v0 --policy scripted --video --out pr2.gif

The PNG is the frame after ``--steps`` steps (0: the scene at reset); the video is every
step of one episode of ``--steps`` steps. Offscreen rendering needs ``MUJOCO_GL=egl`` (or
``osmesa``) on a machine without a display.

:func:`play` (one episode of any policy, rendered) and :func:`write_gif` are the one renderer
and GIF writer: training's evaluation videos (``empower_rl.evaluate``) and the tools
(``empower_rl.analysis.video``) use them too.
"""

from __future__ import annotations

import argparse
import itertools
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import envs
from envs.scripted import scripted_policy


def play(env, act: Callable[[Any], np.ndarray], *, seed: int, steps: int | None = None, every_step: bool = True
         ) -> tuple[list[np.ndarray], list[dict], float]:
    """Frames, infos (the reset's, then each step's) and the return of one episode of ``env``
    (made with ``render_mode="rgb_array"``) under ``act(obs) -> action``, from reset seed
    ``seed``: until it ends, or ``steps`` steps at most. ``every_step=False``: only the last
    frame (the scene at reset when ``steps == 0``)."""
    obs, info = env.reset(seed=seed)
    frames, infos, total = [env.render()] if every_step else [], [info], 0.0
    for _ in itertools.count() if steps is None else range(steps):
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += float(reward)
        infos.append(info)
        if every_step:
            frames.append(env.render())
        if terminated or truncated:
            break
    if not every_step:
        frames.append(env.render())
    return frames, infos, total


def write_gif(path: str | Path, frames: Sequence[np.ndarray]) -> None:
    """``frames`` ``[H, W, 3]`` as an animated GIF, 40 ms a frame (25 fps), looping."""
    import imageio.v3 as iio

    iio.imwrite(path, np.stack(frames), duration=40, loop=0)


def rollout_frames(
    task_id: str,
    *,
    policy: str = "scripted",
    steps: int = 0,
    seed: int = 0,
    size: int = 256,
    every_step: bool = False,
) -> tuple[list[np.ndarray], float]:
    """Frames of one episode of ``task_id`` (the last one, or every one) and its return."""
    env = envs.make(task_id, render_mode="rgb_array", width=size, height=size)
    try:
        env.action_space.seed(seed)
        act = scripted_policy(env) if policy == "scripted" else (lambda o: env.action_space.sample())
        frames, _, total = play(env, act, seed=seed, steps=steps, every_step=every_step)
        return frames, total
    finally:
        env.close()


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m envs.render", description=__doc__.split("\n")[0])
    parser.add_argument("task", help=f"one of {', '.join(sorted(envs.TASKS))}")
    parser.add_argument("--out", required=True, help="output file: .png, or .gif with --video")
    parser.add_argument("--policy", choices=["random", "scripted"], default="scripted")
    parser.add_argument("--steps", type=int, default=0, help="steps before the frame / video length")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--size", type=int, default=256, help="frame width and height, pixels")
    parser.add_argument("--video", action="store_true", help="write every step as an animated GIF")
    args = parser.parse_args(argv)
    if args.task not in envs.TASKS:
        parser.error(f"unknown task {args.task!r}; choose one of {', '.join(sorted(envs.TASKS))}")

    frames, total = rollout_frames(
        args.task, policy=args.policy, steps=args.steps, seed=args.seed, size=args.size, every_step=args.video
    )
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    if args.video:
        write_gif(args.out, frames)
    else:
        import imageio.v3 as iio

        iio.imwrite(args.out, frames[-1])
    print(f"{args.task}: {len(frames)} frame(s), return {total:.3f} -> {args.out}")


if __name__ == "__main__":
    main()
