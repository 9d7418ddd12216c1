"""Reading run directories: the one place that knows their layout (README, Usage).

A run directory holds ``csv/scalars/<metric>.csv`` (one ``step,value`` row per log, written
by :class:`empower_rl.logging.RunLogger`) and, when Hydra made it, ``.hydra/config.yaml``
(the composed config) and ``.hydra/hydra.yaml`` (Hydra's runtime choices and overrides).
:func:`load_run` is the tools' one loader of a trained run: its pieces rebuilt from the config
in its checkpoint, with the checkpoint's weights.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf


def scalars(run_dir: Path, name: str) -> list[tuple[int, float]]:
    """``(frame, value)`` rows of one logged scalar (``[]`` when it was never logged).

    A row that does not parse is skipped: a run still training may be writing its last one.
    """
    path = Path(run_dir) / "csv" / "scalars" / f"{name}.csv"
    if not path.exists():
        return []
    rows = []
    for row in path.read_text().split():
        try:
            step, value = row.split(",")
            rows.append((int(step), float(value)))
        except ValueError:
            continue
    return rows


def metric_names(run_dir: Path) -> list[str]:
    """Every scalar the run logged, as ``train/episode_return``, ``reward/extrinsic``, ..."""
    root = Path(run_dir) / "csv" / "scalars"
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*.csv"))


def find_runs(path: Path) -> list[Path]:
    """Run directories at or below ``path`` (a run, a sweep, or a folder of sweeps): a sweep's
    jobs in launch order (``hydra.job.num``: the experiment's order, none, icm, ..., whatever
    their directories are named), other runs after them in natural order (``2`` before ``10``)."""
    path = Path(path)
    found = {p.parent.parent for p in path.rglob("scalars") if p.is_dir() and p.parent.name == "csv"}
    if (path / "csv" / "scalars").is_dir():
        found.add(path)

    def natural(p: Path) -> list:
        return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(p))]

    def order(p: Path) -> tuple:
        num = job_num(p)
        return natural(p.parent), num is None, num or 0, natural(p)

    return sorted(found, key=order)


def job_num(run_dir: Path) -> int | None:
    """The run's job number in its Hydra multirun (None for a single run, or without .hydra)."""
    hydra_yaml = Path(run_dir) / ".hydra" / "hydra.yaml"
    if not hydra_yaml.is_file():
        return None
    hydra = OmegaConf.load(hydra_yaml).get("hydra", {})
    if OmegaConf.select(hydra, "mode", default=None) != "MULTIRUN":
        return None
    num = OmegaConf.select(hydra, "job.num", default=None, throw_on_missing=False)
    return num if isinstance(num, int) else None


@dataclass
class Run:
    """One run directory with what Hydra recorded about it (empty when it has no ``.hydra``)."""

    path: Path
    config: DictConfig = field(default_factory=lambda: OmegaConf.create())
    choices: dict[str, str] = field(default_factory=dict)  # config group -> option; hydra/* and nested entries left out
    overrides: list[str] = field(default_factory=list)  # the job's command-line overrides

    @classmethod
    def load(cls, path: Path) -> Run:
        hydra_dir = Path(path) / ".hydra"
        run = cls(Path(path))
        if (hydra_dir / "config.yaml").exists():
            run.config = OmegaConf.load(hydra_dir / "config.yaml")
        if (hydra_dir / "hydra.yaml").exists():
            hydra = OmegaConf.load(hydra_dir / "hydra.yaml").hydra
            # a nested entry (debug/algorithm@_global_: None_ppo, conf/config.yaml) follows from
            # the top-level choices: no method of its own
            run.choices = {k: str(v) for k, v in hydra.runtime.choices.items()
                           if v is not None and "/" not in k}
            run.overrides = [str(o) for o in hydra.overrides.task]
        return run

    def select(self, key: str) -> Any:
        """A Hydra choice (``reward``), else a config value (``collector.num_envs``), else a
        command-line override's value (``seed``); None when the run has none of them."""
        if key in self.choices:
            return self.choices[key]
        value = OmegaConf.select(self.config, key, default=None, throw_on_resolution_failure=False)
        if value is not None:
            return value
        return dict(o.lstrip("+~").split("=", 1) for o in self.overrides if "=" in o).get(key)

    @property
    def figure(self) -> str | None:
        """The figure a run belongs to: its W&B group (``logger.group``), else its experiment."""
        return self.select("logger.group") or self.choices.get("experiment")


class RunError(Exception):
    """Bad input to a tool: no such run, no checkpoint, one this code cannot load, or
    arguments the run does not take. One line, nothing written."""


@dataclass
class TrainedRun:
    """A run as its last checkpoint left it: its config, the env config, reward pipeline and
    algorithm that config builds (``build.build_pieces``) with the saved weights, and the
    frames they trained on."""

    path: Path
    config: DictConfig
    env: dict[str, Any]
    reward: Any  # empower_rl.rewards.RewardModule
    algorithm: Any  # empower_rl.algorithms.base.Algorithm
    frames: int

    @property
    def policy(self):
        """What the collectors ran and evaluation runs (``algorithm.policy``)."""
        return self.algorithm.policy


def load_run(run_dir: Path, *, reward: bool = True) -> TrainedRun:
    """The run in ``run_dir`` at its newest intact checkpoint, the algorithm in eval mode;
    ``reward=False`` leaves the reward pipeline's weights fresh (a tool that only plays the
    policy). No such directory, no checkpoint, or one saved by code whose networks differ:
    :class:`RunError`, in one line."""
    from empower_rl import checkpoint
    from empower_rl.errors import ConfigError
    from empower_rl.build import build_pieces

    if not Path(run_dir).is_dir():
        raise RunError(f"{run_dir}: no such run directory")
    if checkpoint.existing(run_dir) is None:
        raise RunError(f"{run_dir}: no checkpoint (checkpoints/last.pt); train first, or name a run directory")
    try:  # no intact checkpoint: checkpoint.load's one line
        state = checkpoint.load(run_dir)
    except ConfigError as err:
        raise RunError(str(err)) from None
    cfg = OmegaConf.create(state["config"])
    try:  # a checkpoint of an older empower-rl: one line, not torch's key listing
        env_cfg, rewards, algorithm = build_pieces(cfg)
        checkpoint.restore(algorithm, state["algorithm"], part="algorithm", source=str(run_dir))
        if reward:
            checkpoint.restore(rewards, state["reward"], part="reward", source=str(run_dir))
    except ConfigError as err:
        raise RunError(f"{err}; analyse it with the code it was trained with (a worktree of that commit)") from None
    algorithm.eval()
    return TrainedRun(Path(run_dir), cfg, env_cfg, rewards, algorithm, int(state["frames"]))
