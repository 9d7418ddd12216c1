"""Resume policy: which checkpoint a run continues, and when a run directory that already
holds one is refused (``resume=auto``, the default; a path; ``null``), beside
:mod:`empower_rl.checkpoint`, which writes and reads the checkpoints."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from empower_rl.errors import ConfigError


RESUME_AUTO = "auto"  # resume=auto: this run dir's own checkpoint if it has one (not a path)


def run_kind(config: dict) -> dict[str, Any]:
    """What a checkpoint's weights belong to (a resolved config, as ``run`` stores it): the
    env, the algorithm and the reward (its components, their classes, the bound they use).
    A resume that changes one of them would load weights into other networks."""
    kind: dict[str, Any] = {
        "env.name": config.get("env", {}).get("name"),
        "env.task": config.get("env", {}).get("task"),
        "algorithm": config.get("algorithm", {}).get("_target_"),
    }
    components = config.get("reward", {}).get("components") or {}
    kind["reward"] = ", ".join(components) or "none"
    for name, component in components.items():
        kind[f"reward.components.{name}"] = component.get("_target_")
        if isinstance(component.get("bound"), dict):
            kind["bound"] = component["bound"].get("_target_")
    return kind


def check_resume(cfg: DictConfig, run_dir: str | Path | None = None) -> None:
    """``resume=`` names a checkpoint, of a run of the same env, algorithm and reward.
    ``resume=auto`` is checked against ``run_dir``'s own checkpoint when one is there (a
    sweep re-run with other params would otherwise continue job ``n`` from another
    method's weights); without ``run_dir`` it is not a path and nothing is checked."""
    from empower_rl import checkpoint

    resume = cfg.resume
    if resume == RESUME_AUTO:
        resume = run_dir if run_dir is not None and checkpoint.existing(run_dir) is not None else None
    if resume is None:
        return
    state = checkpoint.load(resume)  # a ConfigError naming resume= when there is none
    saved = state.get("config") if isinstance(state, dict) else None
    if not isinstance(saved, dict):
        return  # written before checkpoints kept their config: nothing to compare
    here = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("env", "algorithm", "reward")}
    there, here = run_kind(saved), run_kind(here)
    differ = [f"{k} {there.get(k)} (now {here.get(k)})" for k in {**there, **here} if there.get(k) != here.get(k)]
    if differ:
        where = f" in {resume}" if cfg.resume == RESUME_AUTO else ""
        raise ConfigError(f"resume={cfg.resume}: the checkpoint{where} is of a run with another "
                          + "; ".join(differ) + "; resume with the settings it was trained with, or start "
                          "a fresh run (another hydra.run.dir)")


def check_run_dir(run_dir: str | Path, resume: str | None) -> None:
    """With ``resume=null``, refuse to start a fresh run in a directory that already holds
    one (``resume=auto``, the default, continues it instead)."""
    from empower_rl import checkpoint

    last = checkpoint.existing(run_dir)
    if last is not None and resume is None:
        raise ConfigError(
            f"hydra.run.dir={run_dir}: already holds a run ({last}) and resume=null; pass resume=auto "
            f"(or resume={run_dir}) to continue it, or choose another hydra.run.dir"
        )


def check_sweep_dir(job: DictConfig, num: int) -> None:
    """With ``resume=null``, refuse a sweep whose job ``num`` would start over a run already
    in its directory (with ``resume=auto``, the default, a re-run of the same sweep into the
    same ``hydra.sweep.dir`` continues unfinished jobs and skips finished ones)."""
    from empower_rl import checkpoint

    job_dir = sweep_job_dir(job, num)
    if job.get("resume") is not None or job_dir is None:
        return
    last = checkpoint.existing(job_dir)
    if last is not None:
        raise ConfigError(
            f"hydra.sweep.dir={job.hydra.sweep.dir}: job {num} already holds a run ({last}); "
            "pass resume=auto to continue the sweep's jobs, or choose another hydra.sweep.dir"
        )


def sweep_job_dir(job: DictConfig, num: int) -> Path | None:
    """Where job ``num`` of a sweep writes: ``hydra.sweep.dir`` / ``hydra.sweep.subdir`` as
    the job will resolve them (the job number, or the names :func:`empower_rl.hydra_cli.sweep_subdir` gives); None
    when that needs what only the launched job knows (e.g. ``${hydra.job.id}``)."""
    job = job.copy()
    with open_dict(job.hydra.job):
        job.hydra.job.num = num
    try:
        return Path(str(OmegaConf.select(job, "hydra.sweep.dir", throw_on_missing=True))) / str(
            OmegaConf.select(job, "hydra.sweep.subdir", throw_on_missing=True))
    except OmegaConfBaseException:
        return None
