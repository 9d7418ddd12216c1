"""Benchmarks of the task suite: step throughput against raw physics, and solvability.

    python -m envs.bench                      # throughput of every task
    python -m envs.bench --rates --episodes 50   # + scripted success / random reward rates

Throughput: single-process ``env.step`` rate under random actions (the ``gymnasium.make``
env, wrappers included), next to the model's raw physics rate (``mj_step`` per second on
the states the rollout visits, divided by the task's substeps per control step: the rate
the env would reach if stepping cost only physics), and their ratio (1.0: no overhead
beyond physics).

Rates: the fraction of episodes with positive extrinsic return under the scripted
grasp-and-lift controller (:mod:`envs.scripted`) and under uniform random actions.
A benchmark prints; it never asserts a time.
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Sequence

import mujoco
import numpy as np

import envs
from envs.scripted import scripted_policy


def throughput(task_id: str, *, steps: int = 2000, block: int = 100, seed: int = 0) -> dict[str, float]:
    """Env step rate and raw physics rate of ``task_id``, measured in alternating blocks.

    Each block times ``block`` env steps under random actions, then ``block * substeps``
    bare ``mj_step`` calls on a copy of the state the rollout reached (same contacts,
    same controls); medians over blocks, so load from other processes hits both alike.
    """
    env = envs.make(task_id)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    base = env.unwrapped
    substeps = base.n_substeps
    env_rates, mj_rates = [], []
    for _ in range(max(1, steps // block)):
        actions = [env.action_space.sample() for _ in range(block)]
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()  # rare (once per episode); counted, as a collector pays it too
        env_rates.append(block / (time.perf_counter() - start))
        data = copy.copy(base.data)
        start = time.perf_counter()
        mujoco.mj_step(base.model, data, nstep=block * substeps)
        mj_rates.append(block * substeps / (time.perf_counter() - start))
    env.close()
    env_rate, mj_rate = float(np.median(env_rates)), float(np.median(mj_rates))
    return {"env": env_rate, "mj_step": mj_rate, "substeps": substeps, "ratio": env_rate * substeps / mj_rate}


def reward_rate(task_id: str, policy: str, *, episodes: int, seed: int = 0) -> float:
    """Fraction of ``episodes`` with positive return under ``policy`` (scripted/random)."""
    env = envs.make(task_id)
    env.action_space.seed(seed)
    rewarded = 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        act = scripted_policy(env) if policy == "scripted" else (lambda o: env.action_space.sample())
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total += float(reward)
            done = terminated or truncated
        rewarded += total > 0.0
    env.close()
    return rewarded / episodes


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m envs.bench", description=__doc__.split("\n")[0])
    parser.add_argument("tasks", nargs="*", default=sorted(envs.TASKS), help="task ids (default: all)")
    parser.add_argument("--steps", type=int, default=2000, help="env steps timed per task")
    parser.add_argument("--rates", action="store_true", help="also scripted / random reward rates")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per rate")
    args = parser.parse_args(argv)

    print(f"{'task':34s} {'env steps/s':>11s} {'mj_step/s':>10s} {'substeps':>8s} "
          f"{'physics steps/s':>15s} {'ratio':>6s}")
    for task in args.tasks:
        r = throughput(task, steps=args.steps)
        bound = r["mj_step"] / r["substeps"]
        print(f"{task:34s} {r['env']:11.0f} {r['mj_step']:10.0f} {r['substeps']:8d} {bound:15.0f} {r['ratio']:6.2f}")
    if args.rates:
        print(f"\n{'task':34s} {'scripted success':>16s} {'random rewarded':>16s}  ({args.episodes} episodes)")
        for task in args.tasks:
            if "PickAndPlace" in task:
                continue  # no scripted lift controller: its reward is a goal, not a lift
            scripted = reward_rate(task, "scripted", episodes=args.episodes)
            random = reward_rate(task, "random", episodes=args.episodes)
            print(f"{task:34s} {scripted:16.2f} {random:16.2f}")


if __name__ == "__main__":
    main()
