"""What each intrinsic reward costs: collection frames/s with and without it, in one run.

Collects ``--batches`` batches with the default collector and PPO policy (timed), then for
each reward times what the trainer adds per batch (``apply``: compute and mix, and
``update``: one training step of its networks) on those same batches. Frames/s with a
reward = frames / (collect time + reward time); the ratio to without is its overhead.

    python -m empower_rl.analysis.reward_bench --env fetch_box --batches 4
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from empower_rl.build import bound_used, build
from empower_rl.config import CONF_DIR
from empower_rl.envs import make_collector, probe_specs

REWARDS = [("icm", None), ("disagreement", None), ("rnd", None), ("empowerment", "vlb"),
           ("empowerment", "kld"), ("empowerment", "jsd"), ("empowerment_icm", None)]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="fetch_box")
    parser.add_argument("--batches", type=int, default=4)
    parser.add_argument("--threads", type=int, default=1, help="torch threads of this process")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={args.env}"])
        configs = {(r, b): compose("config", overrides=[f"env={args.env}", f"reward={r}"]
                                   + ([f"bound={b}"] if b else [])) for r, b in REWARDS}
    env_cfg = OmegaConf.to_container(cfg.env, resolve=True)
    specs = probe_specs(env_cfg)
    algorithm = build(cfg.algorithm, observation_spec=specs.observation_spec,
                      action_spec=specs.action_spec, policy_keys=env_cfg["policy_keys"])
    col = cfg.collector
    collector = make_collector(env_cfg, algorithm.policy, num_envs=col.num_envs, num_workers=col.num_workers,
                               frames_per_batch=col.frames_per_batch,
                               total_frames=col.frames_per_batch * (args.batches + 1), seed=0)
    batches, collect_s = [], []
    tic = time.perf_counter()
    for batch in collector:
        collect_s.append(time.perf_counter() - tic)
        batches.append(batch)
        tic = time.perf_counter()
    collector.shutdown()
    batches, collect_s = batches[1:], collect_s[1:]  # the first includes worker start-up
    t_collect = statistics.median(collect_s)
    frames = batches[0].numel()
    print(f"{cfg.env.task}: {len(batches)} batches of {frames} frames "
          f"({col.num_workers} workers x {col.num_envs // col.num_workers} envs)")
    print(f"{'reward':<22}{'reward s/batch':>15}{'frames/s with':>15}{'without':>10}{'ratio':>8}")
    for (name, bound), rcfg in configs.items():
        reward = build(rcfg.reward, observation_spec=specs.observation_spec, action_spec=specs.action_spec)
        reward.update(reward.apply(batches[0].clone()))  # warm-up: lazy init, optimizer state
        times = []
        for batch in batches:
            t0 = time.perf_counter()
            reward.update(reward.apply(batch.clone()))
            times.append(time.perf_counter() - t0)
        t_reward = statistics.median(times)
        label = name + (f" ({rcfg.bound._target_.rsplit('.', 1)[-1].removesuffix('Bound').lower()})"
                        if bound_used(rcfg) else "")
        print(f"{label:<22}{t_reward:>15.3f}{frames / (t_collect + t_reward):>15.0f}"
              f"{frames / t_collect:>10.0f}{t_collect / (t_collect + t_reward):>8.2f}", flush=True)
    specs.close(raise_if_closed=False)


if __name__ == "__main__":
    main()
