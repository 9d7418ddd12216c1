"""End-to-end training throughput: empower-rl's PPO next to stable-baselines3's PPO.

Both train PPO with the paper's networks ((128, 64, 32) Tanh MLPs for policy and value),
the same rollout size, epochs and minibatch, on the same task and cores, alternating
rounds in one process tree so machine noise hits both alike. Reported: steady-state
frames/s (first rollout excluded: worker start-up, lazy init) and their ratio. Also measures
collector layouts with the PPO policy in the loop, which is how the default was picked.

    python -m empower_rl.analysis.throughput --frames 15000 --rounds 2

Needs the ``bench`` extra (``pip install -e ".[bench]"``).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from empower_rl.config import CONF_DIR

TASK = "EmpowerRL/FetchPickAndPlace-v0"
# SB3 has no intrinsic reward: both sides train PPO on the task reward alone
BASE = ["env=fetch_pick_place", "reward=none", "evaluation.every_frames=null"]


def ours(frames: int, overrides: list[str]) -> float:
    """Steady-state frames/s of ``empower_rl.train.run`` (default collector unless overridden)."""
    from empower_rl.train import run

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[*BASE, "logger=csv", "progress=false", "checkpoint_every_frames=null",
                                           f"collector.total_frames={frames}", *overrides])
    with tempfile.TemporaryDirectory() as run_dir:
        run(cfg, run_dir=run_dir)
        rows = (Path(run_dir) / "csv/scalars/perf/frames_per_s.csv").read_text().split()
    rates = [float(r.split(",")[1]) for r in rows][1:]  # drop the first batch (start-up)
    per_batch = cfg.collector.frames_per_batch
    return len(rates) * per_batch / sum(per_batch / r for r in rates)


def sb3(frames: int, *, n_envs: int, n_steps: int, batch_size: int, epochs: int, make=None) -> float:
    """Steady-state frames/s of stable-baselines3 PPO with the same networks and sizes
    (``make``: builds one env; default pick-and-place with the policy's keys)."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    import envs  # noqa: F401

    class Clock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.starts: list[float] = []

        def _on_rollout_start(self) -> None:
            self.starts.append(time.perf_counter())

        def _on_step(self) -> bool:
            return True

    def make_default():
        return gym.wrappers.FilterObservation(gym.make(TASK), ["observation", "desired_goal"])

    venv = make_vec_env(make or make_default, n_envs=n_envs)
    model = PPO(
        "MultiInputPolicy", venv, n_steps=n_steps, batch_size=batch_size, n_epochs=epochs,
        learning_rate=2e-4, gamma=0.99, gae_lambda=0.95, device="cpu", verbose=0,
        policy_kwargs={"net_arch": {"pi": [128, 64, 32], "vf": [128, 64, 32]}, "activation_fn": torch.nn.Tanh},
    )
    clock = Clock()
    model.learn(frames, callback=clock)
    end = time.perf_counter()
    venv.close()
    rollout = n_envs * n_steps
    return rollout * (len(clock.starts) - 1) / (end - clock.starts[1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=15000, help="frames per measurement")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds of each")
    parser.add_argument("--sb3-envs", type=int, default=8)
    parser.add_argument("--layouts", action="store_true", help="also compare collector layouts")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads of the training process, for both (1: no oversubscription "
                             "on 2 cores; SB3 fell to ~70 frames/s with 2 threads on a loaded machine)")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=BASE)
    per_batch, algo = cfg.collector.frames_per_batch, cfg.algorithm
    results: dict[str, list[float]] = {"ours": [], "sb3": []}
    for r in range(args.rounds):
        results["ours"].append(ours(args.frames, []))
        results["sb3"].append(sb3(args.frames, n_envs=args.sb3_envs, n_steps=per_batch // args.sb3_envs,
                                  batch_size=algo.minibatch_size, epochs=algo.epochs))
        print(f"round {r}: ours {results['ours'][-1]:.0f} frames/s, sb3 {results['sb3'][-1]:.0f} frames/s",
              flush=True)
    mo, ms = statistics.median(results["ours"]), statistics.median(results["sb3"])
    print(f"PPO training, {cfg.env.task}, {per_batch} frames/rollout, {algo.epochs} epochs, "
          f"minibatch {algo.minibatch_size}")
    print(f"  empower-rl ({cfg.collector.num_workers} workers x {cfg.collector.num_envs // cfg.collector.num_workers}"
          f" envs): {mo:.0f} frames/s")
    print(f"  stable-baselines3 ({args.sb3_envs} envs, DummyVecEnv): {ms:.0f} frames/s")
    print(f"  ratio empower-rl / SB3: {mo / ms:.2f}")
    if args.layouts:
        layouts = {
            "2 workers x 30 envs (default)": [],
            "2 workers x 4 envs": ["collector.num_envs=8", "collector.frames_per_batch=400"],
            "1 process x 60 envs": ["collector.num_workers=1"],
            "1 process x 8 envs": ["collector.num_workers=1", "collector.num_envs=8",
                                   "collector.frames_per_batch=400"],
        }
        for name, overrides in layouts.items():
            print(f"  layout {name}: {ours(args.frames, overrides):.0f} frames/s", flush=True)


if __name__ == "__main__":
    main()
