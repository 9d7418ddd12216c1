"""What each skill of a trained skill run does: a table, a JSON file and a picture.

    python -m empower_rl.analysis.skills ~/runs/skills/diayn-s0 --episodes 10 --out docs/results/fig6_diayn

loads the run's last checkpoint (a ``reward=diayn`` or ``reward=empowerment_diayn`` run), runs
each of its K skills deterministically for ``--episodes`` episodes (the skill held fixed, reset
seeds from ``--seed``; :class:`empower_rl.evaluate.Evaluator`, as training's evaluation does)
and writes

- ``<out>.md``: one row per skill: the object's displacement over the episode (x, y, z and its
  length, cm), its highest point above rest (cm), the fractions of steps with a finger on it
  (contact) and with both (grasp), the end effector's displacement (cm) and the extrinsic
  return; below it, how different the skills are (:func:`empower_rl.evaluate.spread`);
- ``<out>.json``: the same numbers, unrounded;
- ``<out>.png``: the end effector's path seen from above (x-y) and from the side (x-z), one
  colour per skill, each episode a line from its start (dot) to its end (cross), and the
  object's displacement as an arrow from its start: skills that differ fan out.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from empower_rl.analysis.plot import pyplot, save_figure
from empower_rl.analysis.runs import RunError, load_run
from empower_rl.evaluate import Evaluator, first_episode, skill_count, skill_metrics
from empower_rl.rewards.diayn import SKILL

#: table columns: (header, key, scale)
COLUMNS = [("object dx", "object_dx", 100), ("dy", "object_dy", 100), ("dz", "object_dz", 100),
           ("moved", "object_moved", 100), ("max height", "object_height_max", 100), ("contact", "contact", 1),
           ("grasp", "grasp", 1), ("effector dx", "effector_dx", 100), ("dy", "effector_dy", 100),
           ("dz", "effector_dz", 100), ("moved", "effector_moved", 100), ("return", "return", 1)]


def markdown(table: list[dict], metrics: dict[str, float], *, title: str) -> str:
    """The per-skill table (distances in cm, fractions as they are) and the spread lines."""
    head = "| skill | " + " | ".join(h for h, _, _ in COLUMNS) + " |"
    lines = [f"{title}", "", "object and effector displacements, max height: cm; contact, grasp: fraction of steps", "",
             head, "|" + "---|" * (len(COLUMNS) + 1)]
    for row in table:
        cells = [f"{row[k] * s:.1f}" if s != 1 else f"{row[k]:.2f}" for _, k, s in COLUMNS]
        lines.append(f"| {row['skill']} | " + " | ".join(cells) + " |")
    lines += ["", "how different the skills are (mean distance between the skills' mean displacements; "
              "within: an episode's to its own skill's mean):", ""]
    for part in ("object", "effector"):
        between, within = metrics[f"eval/skills/{part}_spread"], metrics[f"eval/skills/{part}_spread_within"]
        lines.append(f"- {part}: {100 * between:.1f} cm between skills, {100 * within:.1f} cm within")
    return "\n".join(lines) + "\n"


def picture(rollout, skills: int, out: Path, *, title: str) -> None:
    """Effector paths (top and side views) and object displacement arrows, coloured by skill."""
    plt = pyplot()
    skill = rollout.get(SKILL)[:, 0].float().argmax(-1).numpy()
    _, last = first_episode(rollout)  # each env's first episode only, as the table
    grip = np.concatenate([rollout.get("grip_pos")[:, :1].numpy(), rollout.get(("next", "grip_pos")).numpy()], 1)
    obj = np.concatenate([rollout.get("object_state")[:, :1, :3].numpy(),
                          rollout.get(("next", "object_state"))[..., :3].numpy()], 1)
    ends = last.numpy() + 1  # index of the episode's last state in grip/obj
    colours = plt.get_cmap("tab10")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    for ax, (a, b), name in zip(axes, [(0, 1), (0, 2)], ["from above (x, y)", "from the side (x, z)"], strict=True):
        for e in range(len(skill)):
            c = colours(skill[e] % 10)
            n = ends[e]
            ax.plot(grip[e, : n + 1, a], grip[e, : n + 1, b], color=c, lw=0.8, alpha=0.7,
                    label=f"skill {skill[e]}" if e < skills else None)
            ax.plot(grip[e, 0, a], grip[e, 0, b], "o", color=c, ms=3)
            ax.plot(grip[e, n, a], grip[e, n, b], "x", color=c, ms=5)
            if np.linalg.norm(obj[e, n] - obj[e, 0]) > 0.005:  # the object moved at least 5 mm
                ax.annotate("", xy=(obj[e, n, a], obj[e, n, b]), xytext=(obj[e, 0, a], obj[e, 0, b]),
                            arrowprops=dict(arrowstyle="->", color=c, lw=1.6))
        ax.plot(obj[:, 0, a], obj[:, 0, b], "s", color="0.4", ms=3, label="object at reset")
        ax.set_xlabel("xyz"[a] + " (m)")
        ax.set_ylabel("xyz"[b] + " (m)")
        ax.set_title(f"end effector paths {name}; arrows: the object's moves", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=7, loc="best")
    save_figure(fig, out, title=title, fontsize=9)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m empower_rl.analysis.skills", description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="a skill run's directory (checkpoints/last.pt)")
    parser.add_argument("--out", type=Path, required=True, help="prefix of the files written (<out>.md, .json, .png)")
    parser.add_argument("--episodes", type=int, default=10, help="episodes per skill")
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the evaluation envs")
    args = parser.parse_args(argv)
    try:
        if args.episodes < 1:
            raise RunError(f"--episodes={args.episodes}: must be >= 1")
        run = load_run(args.run, reward=False)
        env_cfg, policy, frames = run.env, run.policy, run.frames
        skills = skill_count(env_cfg)
        if skills is None:
            raise RunError(f"{args.run}: its reward reads no skill; skills are for reward=diayn or reward=empowerment_diayn runs")
    except RunError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    evaluator = Evaluator(env_cfg, episodes=args.episodes, seed=args.seed)
    try:
        rollout = evaluator.rollout(policy)
    finally:
        evaluator.close()
    metrics, table = skill_metrics(rollout, skills)
    title = (f"{args.run.name}: {env_cfg['task']}, {frames:,} frames, {skills} skills x {args.episodes} episodes, "
             f"deterministic policy")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    text = markdown(table, metrics, title=title)
    paths = [args.out.with_name(args.out.name + ext) for ext in (".md", ".json", ".png")]
    paths[0].write_text(text)
    paths[1].write_text(json.dumps({"run": str(args.run), "frames": frames, "episodes": args.episodes,
                                    "seed": args.seed, "table": table, "metrics": metrics}, indent=1))
    picture(rollout, skills, paths[2], title=title)
    print(text + "wrote " + ", ".join(map(str, paths)))


if __name__ == "__main__":
    main()
