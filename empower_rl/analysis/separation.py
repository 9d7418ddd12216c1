"""Does a trained intrinsic reward tell interaction from no interaction? Measured on a run.

The paper's method rests on two assumptions about its rewards: ICM's error is large when the
robot moves the object (so the adaptive weight switches once the robot interacts), and the
empowerment estimate is higher where the robot's actions control the object (pushing,
grasping, lifting) than where they do not. This loads a run's checkpoint, collects episodes
with its behaviour policy and with the task's scripted grasp-and-lift controller, computes
every intrinsic reward of the run with the trained networks, and prints per group of steps
(``still``: the object did not move; ``moved``: it moved more than 1 mm; ``contact``: a finger
touches it; ``scripted lift``: the controller's steps with both fingers on the object) the
mean raw and normalized value, and the AUC of ``moved`` vs ``still`` (the probability that a
random moved step outscores a random still step: 0.5 means no separation), with the spread
(std) over still steps, and the same for r^i, the mixed reward the algorithm optimizes: a
reward that is noise away from the object steers the policy as much as its mean does.

    python -m empower_rl.analysis.separation ~/runs/diag/d1_default --episodes 60
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from empower_rl.analysis.runs import RunError, load_run
from empower_rl.diagnostics import MOVED, auc


def policy_rollout(env_cfg, policy, *, episodes: int, seed: int) -> TensorDict:
    """``episodes`` episodes of the behaviour (stochastic) policy, ``[episodes, T]``."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from empower_rl.envs import episode_steps, make_env

    env = make_env(env_cfg, num_envs=episodes, seed=seed)
    try:
        with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
            return env.rollout(episode_steps(env_cfg), policy, break_when_any_done=False)
    finally:
        env.close(raise_if_closed=False)


def scripted_rollout(env_cfg, *, episodes: int, seed: int) -> TensorDict | None:
    """``episodes`` episodes of the task's scripted grasp-and-lift controller as transitions
    ``[episodes, T]`` with the keys the rewards read (no ``action_log_prob``: a bound that
    needs log π treats the actions as uniform); None for a task with no controller."""
    import gymnasium as gym

    import envs  # noqa: F401
    from empower_rl.envs import episode_steps
    from envs.scripted import has_scripted_policy, scripted_policy

    steps = episode_steps(env_cfg)
    rows = []
    for episode in range(episodes):
        env = gym.make(env_cfg["task"], **dict(env_cfg.get("kwargs") or {})).unwrapped
        if not has_scripted_policy(env):  # pick-and-place: no grasp-and-lift controller
            env.close()
            return None
        obs, _ = env.reset(seed=seed + episode)
        controller = scripted_policy(env)
        for _ in range(steps):
            action = np.asarray(controller(obs), dtype=np.float32)
            nxt, _, _, _, info = env.step(action)
            rows.append({"observation": obs["observation"], "object_state": obs["object_state"],
                         "action": action, "next_observation": nxt["observation"],
                         "next_object_state": nxt["object_state"],
                         "contact": bool(info.get("contact", False)), "grasp": bool(info.get("grasp", False)),
                         "object_height": float(info.get("object_height", 0.0))})
            obs = nxt
        env.close()

    def stack(key, dtype=torch.float32):
        return torch.as_tensor(np.stack([np.asarray(r[key]) for r in rows])).to(dtype).reshape(episodes, steps, -1)

    return TensorDict({
        "observation": stack("observation"), "object_state": stack("object_state"), "action": stack("action"),
        "next": {"observation": stack("next_observation"), "object_state": stack("next_object_state"),
                 "reward": torch.zeros(episodes, steps, 1),
                 "contact": stack("contact", torch.bool).squeeze(-1), "grasp": stack("grasp", torch.bool).squeeze(-1),
                 "object_height": stack("object_height").squeeze(-1)},
    }, [episodes, steps])


def groups(batch: TensorDict) -> dict[str, torch.Tensor]:
    """Boolean masks ``[*B]`` of the step groups."""
    step = batch.get(("next", "object_state"))[..., :3] - batch.get("object_state")[..., :3]
    moved = step.norm(dim=-1) > MOVED
    out = {"still": ~moved, "moved": moved}
    if "contact" in batch.get("next").keys():
        out["contact"] = batch.get(("next", "contact")).bool()
    return out


def report(reward, policy_batch: TensorDict, scripted_batch: TensorDict | None) -> str:
    """The markdown table of the module docstring."""
    with torch.no_grad():
        policy_batch = reward(policy_batch)
        masks = groups(policy_batch)
        names = [n for n in policy_batch.get(("next", "intrinsic")).keys()]
        columns = [("still", policy_batch, masks["still"]), ("moved", policy_batch, masks["moved"])]
        if "contact" in masks:
            columns.append(("contact", policy_batch, masks["contact"]))
        if scripted_batch is not None:
            scripted_batch = reward(scripted_batch)
            grasp = scripted_batch.get(("next", "grasp")).bool()
            columns.append(("scripted lift", scripted_batch, grasp))
    counts = " | ".join(f"{name} (n={int(mask.sum())})" for name, _, mask in columns)
    lines = [f"| reward | {counts} | AUC moved vs still | std, still |", "|---" * (len(columns) + 3) + "|"]
    # each component, then r^i as the algorithm sees it (normalized, weighted, summed)
    keys = [(name, ("next", "intrinsic", name)) for name in names] + [("r_i (mixed)", ("next", "intrinsic_reward"))]
    for name, key in keys:
        cells = []
        for _, batch, mask in columns:
            value = batch.get(key).float().reshape(mask.shape)
            cells.append(f"{float(value[mask].mean()):.4g}" if mask.any() else "-")
        value = policy_batch.get(key).float().reshape(masks["still"].shape)
        separation = auc(value[masks["moved"]], value[masks["still"]])
        spread = float(value[masks["still"]].std()) if masks["still"].sum() > 1 else float("nan")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {separation:.3f} | {spread:.3g} |")
    return "\n".join(lines)


def per_step(reward, policy_batch: TensorDict) -> str:
    """By time step of the episode (all envs reset together): the env-mean ICM weight and raw
    ICM, how many envs stayed still, and the spread of r^i over them (the adaptive mix only)."""
    with torch.no_grad():
        batch = reward(policy_batch)
    intrinsic = batch.get(("next", "intrinsic"))
    if "w_icm" not in intrinsic.keys():
        return "(no adaptive weight in this run's reward)"
    shape = batch.batch_size
    w, icm = intrinsic.get("w_icm").reshape(shape), intrinsic.get("icm").reshape(shape)
    r_i = batch.get(("next", "intrinsic_reward")).reshape(shape)
    still = groups(batch)["still"].reshape(shape)
    lines = ["| step | w_icm (env mean) | icm (env mean) | still envs | r_i std over still envs |", "|---|---|---|---|---|"]
    for t in range(shape[-1]):
        s = still[:, t]
        spread = f"{float(r_i[s, t].std()):.3g}" if s.sum() > 1 else "-"
        lines.append(f"| {t} | {float(w[:, t].mean()):.3g} | {float(icm[:, t].mean()):.3g} | {int(s.sum())} | {spread} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--episodes", type=int, default=60, help="behaviour-policy episodes")
    parser.add_argument("--scripted", type=int, default=10, help="scripted grasp-and-lift episodes (0: none)")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--per-step", action="store_true", help="also the adaptive weight by time step")
    args = parser.parse_args(argv)
    torch.manual_seed(args.seed)
    try:
        run = load_run(args.run_dir)
    except RunError as err:  # no checkpoint, or one of an older empower-rl (checkpoint.check_fits)
        print(f"error: {err}", file=sys.stderr)
        return 2
    env_cfg, reward, frames = run.env, run.reward, run.frames
    policy_batch = policy_rollout(env_cfg, run.policy, episodes=args.episodes, seed=args.seed)
    scripted_batch = scripted_rollout(env_cfg, episodes=args.scripted, seed=args.seed) if args.scripted else None
    print(f"{args.run_dir} at {frames} frames ({env_cfg['name']}): "
          f"{args.episodes} policy episodes, {args.scripted if scripted_batch is not None else 0} scripted")
    print(report(reward, policy_batch, scripted_batch))
    if args.per_step:
        print(per_step(reward, policy_batch))
    return 0


if __name__ == "__main__":
    sys.exit(main())
