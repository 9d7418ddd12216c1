"""Evaluation with the deterministic policy: extrinsic return and success, and, for a skill
reward's run, what each skill does.

The policy acts by its mode (``ExplorationType.DETERMINISTIC``: the TanhNormal's mean for
PPO/SAC, no exploration noise for DDPG) for one episode in each of ``episodes`` envs stepped
in this process; the reported return is the task's own reward, never an intrinsic bonus.

A run whose envs carry the skill primer (``reward=diayn``, ``reward=empowerment_diayn``) is
evaluated skill by skill instead: ``episodes`` episodes of each of the K skills, the skill
held fixed (``skill_primer(fixed=...)``), and per skill the object's and the end effector's
displacement over the episode, the object's highest point, the contact and grasp fractions
and the return (:func:`skill_metrics`); two numbers say how different the skills are:
the mean distance between the skills' mean displacements, of the object and of the end
effector, in metres, next to the same spread within a skill (episode to its skill's mean).
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from empower_rl.envs import episode_steps, make_env
from empower_rl.keys import EPISODE_REWARD, OBJECT_STATE, SKILL
from empower_rl.rewards.diayn import PRIMER

#: the info entries a per-skill evaluation reads (every task of the suite has them)
SKILL_INFO = ("grip_pos", "object_height", "contact", "grasp")
#: what :func:`skill_metrics` reports per skill, in the table's order
SKILL_COLUMNS = ("object_dx", "object_dy", "object_dz", "object_moved", "object_height_max", "contact", "grasp",
                 "effector_dx", "effector_dy", "effector_dz", "effector_moved", "return")


def skill_count(env_cfg: Mapping[str, Any]) -> int | None:
    """The number of skills of the skill primer in ``env_cfg.transforms``, or None without one."""
    for node in env_cfg.get("transforms") or ():
        if isinstance(node, Mapping) and node.get("_target_") == PRIMER:
            return int(node.get("skills", 5))
    return None


def fixed_skill_config(env_cfg: Mapping[str, Any], skills: list[int]) -> dict:
    """``env_cfg`` with its skill primer holding env i at skill ``skills[i % len(skills)]`` and
    the info entries of :data:`SKILL_INFO` added to ``info_keys``."""
    env_cfg = dict(env_cfg)
    env_cfg["transforms"] = [{**node, "fixed": list(skills)} if isinstance(node, Mapping) and node.get("_target_") == PRIMER
                             else node for node in env_cfg.get("transforms") or ()]
    env_cfg["info_keys"] = list(dict.fromkeys([*(env_cfg.get("info_keys") or ()), *SKILL_INFO]))
    return env_cfg


def first_episode(rollout: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
    """``(valid [E, T], last [E])``: the steps of each env's first episode and its last step."""
    done = rollout.get(("next", "done")).squeeze(-1)  # [E, T]
    ended = done.float().cumsum(-1)
    valid = (ended - done.float()).eq(0)  # up to and including the first done
    last = valid.long().sum(-1) - 1
    return valid, last


def at_end(rollout: TensorDictBase, key, last: torch.Tensor) -> torch.Tensor:
    """``("next", key)`` at each env's step ``last`` [E]: [E, ...]."""
    return rollout.get(("next", key))[torch.arange(rollout.shape[0]), last]


def rollout_metrics(rollout: TensorDictBase, success_key: str | None) -> dict[str, float]:
    """Mean extrinsic return (and success) of each env's first episode of ``rollout`` [E, T]."""
    _, last = first_episode(rollout)
    metrics = {"eval/episode_return": float(at_end(rollout, EPISODE_REWARD, last).mean())}
    if success_key:
        metrics["eval/success_rate"] = float(at_end(rollout, success_key, last).float().mean())
    return metrics


def per_episode(rollout: TensorDictBase) -> dict[str, torch.Tensor]:
    """Each env's first episode of ``rollout`` [E, T] as the numbers of :data:`SKILL_COLUMNS`, [E] each."""
    valid, last = first_episode(rollout)
    nxt = rollout.get("next")
    obj = at_end(rollout, OBJECT_STATE, last)[:, :3] - rollout.get(OBJECT_STATE)[:, 0, :3]
    eff = at_end(rollout, "grip_pos", last) - rollout.get("grip_pos")[:, 0]
    steps = valid.float().sum(-1)

    def fraction(key: str) -> torch.Tensor:
        return (nxt.get(key).float() * valid).sum(-1) / steps

    height = nxt.get("object_height").masked_fill(~valid, float("-inf")).amax(-1)
    out = {"object_dx": obj[:, 0], "object_dy": obj[:, 1], "object_dz": obj[:, 2], "object_moved": obj.norm(dim=-1),
           "object_height_max": height, "contact": fraction("contact"), "grasp": fraction("grasp"),
           "effector_dx": eff[:, 0], "effector_dy": eff[:, 1], "effector_dz": eff[:, 2],
           "effector_moved": eff.norm(dim=-1), "return": at_end(rollout, EPISODE_REWARD, last).squeeze(-1)}
    return {k: out[k].float() for k in SKILL_COLUMNS}


def spread(displacement: torch.Tensor, skill: torch.Tensor, skills: int) -> tuple[float, float]:
    """``(between, within)`` of displacements [E, 3] grouped by ``skill`` [E]: the mean distance
    between the skills' mean displacements, and the mean distance of an episode's displacement
    to its own skill's mean (m). Skills that do the same thing: between ~ 0; different ones:
    between well above within."""
    means = torch.stack([displacement[skill == k].mean(0) for k in range(skills)])
    pairs = list(itertools.combinations(range(skills), 2))
    between = torch.stack([(means[a] - means[b]).norm() for a, b in pairs]).mean()
    within = (displacement - means[skill]).norm(dim=-1).mean()
    return float(between), float(within)


def skill_metrics(rollout: TensorDictBase, skills: int) -> tuple[dict[str, float], list[dict[str, float]]]:
    """``(metrics, table)`` of a fixed-skill ``rollout`` [E, T] (env i ran skill i % K):
    ``eval/skill<k>/<column>`` and ``eval/skills/{object,effector}_spread{,_within}`` as flat
    metrics, and the same per skill as one row each (``skill``, then :data:`SKILL_COLUMNS`)."""
    numbers = per_episode(rollout)
    skill = rollout.get(SKILL)[:, 0].float().argmax(-1)
    table, metrics = [], {}
    for k in range(skills):
        row = {"skill": k, "episodes": int((skill == k).sum()),
               **{c: float(numbers[c][skill == k].mean()) for c in SKILL_COLUMNS}}
        table.append(row)
        metrics.update({f"eval/skill{k}/{c}": row[c] for c in SKILL_COLUMNS})
    for part in ("object", "effector"):
        d = torch.stack([numbers[f"{part}_d{a}"] for a in "xyz"], -1)
        metrics[f"eval/skills/{part}_spread"], metrics[f"eval/skills/{part}_spread_within"] = spread(d, skill, skills)
    return metrics, table


def render_episode(env_cfg: Mapping[str, Any], policy, *, seed: int, size: int, skill: tuple[int, int] | None = None
            ) -> tuple[list[np.ndarray], list[dict], float]:
    """Frames, per-step info and the extrinsic return of one deterministic episode, rendered
    offscreen (``MUJOCO_GL=egl``) from the task's gymnasium class by the suite's renderer
    (:func:`envs.render.play`); ``skill`` ``(k, K)``: the policy reads skill k of K (one-hot)
    at every step."""
    import gymnasium as gym

    from envs.render import play  # registers the suite

    env = gym.make(env_cfg["task"], render_mode="rgb_array", width=size, height=size,
                   max_episode_steps=env_cfg.get("max_episode_steps"), **dict(env_cfg.get("kwargs") or {}))
    keys = [k for k in env_cfg["policy_keys"] if skill is None or k != SKILL]
    fixed = {} if skill is None else {SKILL: torch.nn.functional.one_hot(torch.tensor([skill[0]]), skill[1]).bool()}

    def act(obs) -> np.ndarray:
        td = TensorDict({k: torch.as_tensor(np.asarray(obs[k]), dtype=torch.float32)[None] for k in keys} | fixed, [1])
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            return policy(td)["action"][0].cpu().numpy()

    try:
        return play(env, act, seed=seed)
    finally:
        env.close()


class Evaluator:
    """Runs ``episodes`` deterministic episodes on its own envs (built once, reseeded per call);
    a skill run: ``episodes`` of each skill (:func:`skill_metrics` metrics too).

    ``sampled``: also the same episodes (the same start states) with actions sampled from the
    policy, as the collectors act, logged as ``eval/sampled/...``. Issue 26: at 500k frames the
    screen's PPO policies lift with their noise (lift reward in training, success 0.05-0.12 at
    episode ends) while their deterministic mean scores 0; this says which a run has learned.
    The samples draw from a generator of their own (``torch.random.fork_rng``, seeded from
    ``seed`` and the call), so training's random stream is the same with or without them."""

    def __init__(self, env_cfg: Mapping[str, Any], *, episodes: int, seed: int, sampled: bool = False) -> None:
        self.env_cfg, self.episodes, self.seed, self.sampled = dict(env_cfg), episodes, seed, bool(sampled)
        self.skills = skill_count(self.env_cfg)
        if self.skills is not None:
            self.env_cfg = fixed_skill_config(self.env_cfg, list(range(self.skills)))
        self._env: EnvBase | None = None
        self.calls = 0
        self.table: list[dict[str, float]] | None = None  # the last call's per-skill rows

    def rollout(self, policy, *, exploration: ExplorationType = ExplorationType.DETERMINISTIC) -> TensorDictBase:
        """One deterministic episode per env: [envs, max_episode_steps]; ``exploration=RANDOM``:
        actions sampled, from the same start states as this call's deterministic episodes
        (call it right after them)."""
        if self._env is None:
            self._env = make_env(self.env_cfg, num_envs=self.episodes * (self.skills or 1))
        sampled = exploration != ExplorationType.DETERMINISTIC
        seed = self.seed + 10_000 * (self.calls - 1 if sampled else self.calls)  # fresh but reproducible episodes
        self._env.set_seed(seed)
        self.calls += 0 if sampled else 1
        steps = episode_steps(self.env_cfg)
        # sampled actions draw inside a fork of torch's generator: the caller's is left as it was
        own_generator = torch.random.fork_rng(devices=[]) if sampled else contextlib.nullcontext()
        with set_exploration_type(exploration), torch.no_grad(), own_generator:
            if sampled:
                torch.manual_seed(seed)
            return self._env.rollout(steps, policy, break_when_any_done=False)

    def __call__(self, policy) -> dict[str, float]:
        rollout = self.rollout(policy)
        metrics = rollout_metrics(rollout, self.env_cfg.get("success_key"))
        if self.skills is not None:
            more, self.table = skill_metrics(rollout, self.skills)
            metrics.update(more)
        if self.sampled:
            drawn = rollout_metrics(self.rollout(policy, exploration=ExplorationType.RANDOM),
                                    self.env_cfg.get("success_key"))
            metrics.update({k.replace("eval/", "eval/sampled/", 1): v for k, v in drawn.items()})
        return metrics

    def videos(self, policy, out_dir: Path, *, frames: int, size: int = 160) -> dict[str, Path]:
        """One rendered episode of the policy (of each skill, a skill run) as GIFs
        ``<out_dir>/eval_<frames>[_skill<k>].gif``: ``{metric name: path}``; rendered by the
        task's gymnasium class from the last call's seed: an episode like the scored ones (the
        same start distribution), not one of them (TorchRL resets once more after seeding)."""
        from envs.render import write_gif

        out_dir.mkdir(parents=True, exist_ok=True)
        played = [None] if self.skills is None else list(range(self.skills))
        files = {}
        for k in played:
            shots, _, _ = render_episode(self.env_cfg, policy, seed=self.seed + 10_000 * (self.calls - 1), size=size,
                                         skill=None if k is None else (k, self.skills))
            path = out_dir / (f"eval_{frames}" + ("" if k is None else f"_skill{k}") + ".gif")
            write_gif(path, shots)
            files["eval/video" + ("" if k is None else f"/skill{k}")] = path
        return files

    def close(self) -> None:
        if self._env is not None:
            self._env.close(raise_if_closed=False)
