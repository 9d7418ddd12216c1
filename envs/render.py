"""Render a task under a random or scripted policy to a PNG (one frame) or a GIF (a video).

    MUJOCO_GL=egl python -m envs.render EmpowerRL/FetchBox-v0 --out docs/fetch_box.png
    MUJOCO_GL=egl python -m envs.render EmpowerRL/PR2Box-v0 --policy scripted --video --out pr2.gif

The PNG is the frame after ``--steps`` steps (0: the scene at reset); the video is every
step of one episode of ``--steps`` steps. Offscreen rendering needs ``MUJOCO_GL=egl`` (or
``osmesa``) on a machine without a display.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

import numpy as np

import envs
from envs.scripted import scripted_policy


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
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        act = scripted_policy(env) if policy == "scripted" else (lambda o: env.action_space.sample())
        frames = [env.render()] if every_step or steps == 0 else []
        total = 0.0
        for _ in range(steps):
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total += float(reward)
            if every_step:
                frames.append(env.render())
            if terminated or truncated:
                break
        if not every_step and steps > 0:
            frames.append(env.render())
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

    import imageio.v3 as iio

    frames, total = rollout_frames(
        args.task, policy=args.policy, steps=args.steps, seed=args.seed, size=args.size, every_step=args.video
    )
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    if args.video:
        iio.imwrite(args.out, np.stack(frames), duration=40, loop=0)
    else:
        iio.imwrite(args.out, frames[-1])
    print(f"{args.task}: {len(frames)} frame(s), return {total:.3f} -> {args.out}")


if __name__ == "__main__":
    main()
