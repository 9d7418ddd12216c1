"""What a trained policy does with its mean action, and with sampled ones, from the same start states.

    python -m empower_rl.analysis.behaviour ~/runs/confirm_box/cal_batch_critic-s0 --episodes 20

Loads the run's newest checkpoint and plays ``--episodes`` episodes with the deterministic
policy (what ``eval/success_rate`` scores) and then the same start states with sampled actions
(what the collectors do; ``eval/sampled/...``), through the run's own :class:`Evaluator`. Per
mode it prints: success at the episode's end and the extrinsic return (as the evaluation logs
them), the episodes that earned any lift reward, the fraction of steps with finger contact and
with a grasp (both fingers), the object's highest point per episode (median, and the episodes
that raised it 5 cm; on the Fetch lifting tasks also the gripper-to-object distance at the end and
the raised episodes that end outside the reward's 0.01 m of the centre), and per action dimension
the mean action, the mean over contact steps and
the policy's mean scale (on Fetch, dimensions 0-2 move the gripper in x, y, z and 3 closes the
fingers when negative). Issue 26: at 500k frames the Empowerment+ICM arms' mean policy grasps the
box and holds it on the table (z downward, fingers closed); their lifts come from the samples. At
1M (seed 0) two arms' mean policies lift the box to 0.5 m and end every raised episode off its
centre: the box slips in the grasp (docs/results/screen_box.md).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import torch
from tensordict import TensorDictBase

RAISED = 0.05  # m: an episode that lifted the object this far above its rest height
#: what the Fetch lifting tasks' reward reads besides the height: the gripper-to-object distance
GRIP = "grip_distance"


def readouts(rollout: TensorDictBase, success_key: str | None, *, grasp_distance: float | None = None) -> dict[str, str]:
    """The rows of one mode, ``{readout: value}``, over each env's first episode of ``rollout``
    [E, T]; a readout whose key the task does not log is left out. With ``grasp_distance`` (the
    Fetch lifting reward's condition) and ``grip_distance`` in the rollout: the distance at the
    episode's end, and the raised episodes that end farther than that from the object's centre
    (lifted, but unpaid)."""
    from empower_rl.evaluate import first_episode, rollout_metrics

    valid, last = first_episode(rollout)
    nxt = rollout.get("next")
    keys = set(nxt.keys())
    episodes = rollout.shape[0]
    m = rollout_metrics(rollout, success_key)
    rows = {}
    if "eval/success_rate" in m:
        rows["success at the episode's end"] = f"{m['eval/success_rate']:.3g}"
    rows["extrinsic return"] = f"{m['eval/episode_return']:.3g}"
    lifted = ((nxt.get("reward").squeeze(-1) > 0) & valid).any(-1)
    rows["episodes with lift reward"] = f"{int(lifted.sum())} of {episodes}"

    def steps(key: str) -> torch.Tensor:
        return nxt.get(key).reshape(valid.shape).bool() & valid

    for key in ("contact", "grasp"):
        if key in keys:
            rows[f"{key} (fraction of steps)"] = f"{float(steps(key).sum() / valid.sum()):.3g}"
    if "object_height" in keys:
        top = nxt.get("object_height").reshape(valid.shape).masked_fill(~valid, float("-inf")).amax(-1)
        rows["object's highest point, median (m)"] = f"{float(top.median()):.3g}"
        rows[f"episodes raising it {RAISED * 100:.0f} cm"] = f"{int((top >= RAISED).sum())} of {episodes}"
        if grasp_distance is not None and GRIP in keys:
            end = nxt.get(GRIP).reshape(valid.shape)[torch.arange(episodes), last]
            rows["gripper-to-object distance at the end, median (m)"] = f"{float(end.median()):.3g}"
            off = (top >= RAISED) & (end >= grasp_distance)
            rows[f"of those, ending {grasp_distance * 100:g} cm or more off its centre"] = f"{int(off.sum())}"
    action = rollout.get("action")  # [E, T, A]
    contact = steps("contact") if "contact" in keys else None
    for k in range(action.shape[-1]):
        a = action[..., k]
        rows[f"action[{k}] mean"] = f"{float(a[valid].mean()):+.3f}"
        if contact is not None:
            rows[f"action[{k}] mean on contact steps"] = f"{float(a[contact].mean()):+.3f}" if contact.any() else "–"
        if "scale" in rollout.keys():
            rows[f"policy scale[{k}] mean"] = f"{float(rollout.get('scale')[..., k][valid].mean()):.3f}"
    return rows


def with_grip_distance(env_cfg: dict) -> tuple[dict, float | None]:
    """``env_cfg`` with ``grip_distance`` among its info keys, and the task's reward distance,
    for a Fetch lifting task (whose info carries it); else ``env_cfg`` as it is and None."""
    import inspect

    from envs import TASKS
    from envs.fetch_lift import FetchLiftEnv

    task = TASKS.get(env_cfg.get("task"))
    if task is None or not issubclass(task.env_class(), FetchLiftEnv):
        return env_cfg, None
    default = inspect.signature(FetchLiftEnv.__init__).parameters["grasp_distance"].default
    grasp = float((env_cfg.get("kwargs") or {}).get("grasp_distance", default))
    keys = list(dict.fromkeys([*(env_cfg.get("info_keys") or ()), GRIP]))
    return {**env_cfg, "info_keys": keys}, grasp


def report(run_dir: Path, *, episodes: int, seed: int) -> str:
    """The Markdown table of both modes for the run in ``run_dir``."""
    from torchrl.envs.utils import ExplorationType

    from empower_rl.analysis.runs import load_run
    from empower_rl.evaluate import Evaluator

    run = load_run(run_dir, reward=False)
    env_cfg, grasp = with_grip_distance(run.env)
    evaluator = Evaluator(env_cfg, episodes=episodes, seed=seed)
    try:
        deterministic = readouts(evaluator.rollout(run.policy), run.env.get("success_key"), grasp_distance=grasp)
        sampled = readouts(evaluator.rollout(run.policy, exploration=ExplorationType.RANDOM),
                           run.env.get("success_key"), grasp_distance=grasp)
    finally:
        evaluator.close()
    lines = [f"{run_dir} at {run.frames:,} frames ({run.env.get('name', run.env.get('task'))}), "
             f"{episodes} episodes from the same start states (seed {seed})", "",
             "| readout | deterministic | sampled |", "|---|---|---|"]
    lines += [f"| {name} | {value} | {sampled.get(name, '–')} |" for name, value in deterministic.items()]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a run directory with a checkpoint")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per mode (20)")
    parser.add_argument("--seed", type=int, default=0, help="the start states' seed (0)")
    args = parser.parse_args(argv)
    from empower_rl.analysis.runs import RunError

    try:
        if args.episodes < 1:
            raise RunError(f"--episodes {args.episodes}: at least 1")
        print(report(args.run, episodes=args.episodes, seed=args.seed))
    except RunError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
