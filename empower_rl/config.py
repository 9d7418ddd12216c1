"""Checks of a composed config, run before anything is written to a run directory.

Every failure is a :class:`ConfigError` whose message is one line naming the key and what
is accepted; ``train.py`` prints it and exits with status 2.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"


LOGGER_MODES = ("offline", "online", "disabled")  # W&B's modes (logger.mode)


class ConfigError(ValueError):
    """Bad input: the message names the offending key and the accepted values."""


def group_options(group: str, conf_dir: Path = CONF_DIR) -> list[str]:
    return sorted(p.stem for p in (conf_dir / group).glob("*.yaml"))


def check_group_choices(overrides: Iterable[str], conf_dir: Path = CONF_DIR) -> None:
    """Reject ``group=option`` overrides (sweeps included) whose option has no file."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    groups = {p.name for p in conf_dir.iterdir() if p.is_dir()}
    for override in OverridesParser.create().parse_overrides(list(overrides)):
        group = override.key_or_group.lstrip("+~")
        if group not in groups or override.is_delete():
            continue
        values = list(override.sweep_string_iterator()) if override.is_sweep_override() else [override.value()]
        for value in values:
            for option in value if isinstance(value, list) else [value]:
                if str(option) not in group_options(group, conf_dir):
                    raise ConfigError(
                        f"{group}={option}: no such {group}; choose one of "
                        f"{', '.join(group_options(group, conf_dir))}"
                    )


def _positive_int(cfg: DictConfig, key: str) -> int:
    value = cfg.collector[key]
    if not isinstance(value, int) or isinstance(value, bool) or value <= 0:
        raise ConfigError(f"collector.{key}={value}: must be a positive integer")
    return value


def validate(cfg: DictConfig) -> None:
    """Check the values no schema can: budgets, divisibility, resume paths."""
    from empower_rl import checkpoint

    total = _positive_int(cfg, "total_frames")
    num_envs = _positive_int(cfg, "num_envs")
    workers = _positive_int(cfg, "num_workers")
    per_batch = _positive_int(cfg, "frames_per_batch")
    if num_envs % workers:
        raise ConfigError(
            f"collector.num_envs={num_envs}: must be divisible by collector.num_workers={workers}"
        )
    if per_batch % num_envs:
        raise ConfigError(
            f"collector.frames_per_batch={per_batch}: must be a multiple of collector.num_envs={num_envs}"
        )
    if total < per_batch:
        raise ConfigError(
            f"collector.total_frames={total}: must be at least collector.frames_per_batch={per_batch}"
        )
    if cfg.checkpoint_every_frames is not None and cfg.checkpoint_every_frames <= 0:
        raise ConfigError(
            f"checkpoint_every_frames={cfg.checkpoint_every_frames}: must be a positive integer or null"
        )
    minutes = cfg.get("checkpoint_every_minutes")
    if minutes is not None and (isinstance(minutes, bool) or not isinstance(minutes, (int, float)) or minutes <= 0):
        raise ConfigError(f"checkpoint_every_minutes={minutes}: must be a positive number of minutes or null")
    mode = OmegaConf.select(cfg, "logger.mode")
    if mode is not None and mode not in LOGGER_MODES:
        raise ConfigError(f"logger.mode={mode}: choose one of {', '.join(LOGGER_MODES)} (WANDB_MODE wins when set)")
    for key in ("evaluation.every_frames", "evaluation.episodes"):
        value = OmegaConf.select(cfg, key)
        if value is not None and (not isinstance(value, int) or value <= 0):
            raise ConfigError(f"{key}={value}: must be a positive integer" + (" or null" if "every" in key else ""))
    if cfg.resume not in (None, "auto"):
        checkpoint.resolve(cfg.resume)
    check_settings(cfg, "algorithm")


def check_settings(cfg: DictConfig, group: str) -> None:
    """Every key of ``cfg[group]`` must be a keyword its ``_target_`` accepts. The command
    line cannot add one (Hydra's struct mode refuses it), but an experiment file can: e.g.
    ``experiment=smoke`` sets PPO's ``epochs``, which ``algorithm=sac`` does not have."""
    import inspect

    from hydra.utils import get_object

    node = cfg.get(group)
    if node is None or "_target_" not in node:
        return
    params = inspect.signature(get_object(node._target_)).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    accepted = [k for k, p in params.items() if p.kind is not inspect.Parameter.VAR_POSITIONAL]
    unknown = [k for k in node if not str(k).startswith("_") and k not in accepted]
    if unknown:
        experiment = _choice(cfg, "experiment")
        raise ConfigError(
            f"{group}.{unknown[0]}: not a setting of {group}={_choice(cfg, group)}, which accepts "
            + ", ".join(k for k in node if not str(k).startswith("_") and k in accepted)
            + (f" (experiment={experiment} is selected)" if experiment else "")
        )


def hydra_choices() -> dict[str, str]:
    """Hydra's runtime choices per config group ({} outside a Hydra app, e.g. in tests)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return {}
    return {k: str(v) for k, v in HydraConfig.get().runtime.choices.items() if v is not None}


def _choice(cfg: DictConfig, group: str) -> str | None:
    """Hydra's choice for ``group``: from ``cfg``'s hydra node when composed with it
    (preflight), else from the running Hydra app; None when unset or outside Hydra."""
    choice = OmegaConf.select(cfg, f"hydra.runtime.choices.{group}", default=None)
    return choice if choice is not None else hydra_choices().get(group)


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
    same ``hydra.sweep.dir`` continues unfinished jobs and skips finished ones); only the
    default subdir is known."""
    from empower_rl import checkpoint

    if job.get("resume") is not None:
        return
    if OmegaConf.to_container(job.hydra.sweep, resolve=False)["subdir"] != "${hydra.job.num}":
        return
    last = checkpoint.existing(Path(job.hydra.sweep.dir) / str(num))
    if last is not None:
        raise ConfigError(
            f"hydra.sweep.dir={job.hydra.sweep.dir}: job {num} already holds a run ({last}); "
            "pass resume=auto to continue the sweep's jobs, or choose another hydra.sweep.dir"
        )


def sweep_jobs(overrides: Sequence[str], conf_dir: Path = CONF_DIR) -> list[DictConfig]:
    """The config of each job that ``python train.py -m <overrides>`` launches, in launch
    order, composed as Hydra's basic sweeper composes them: an experiment's
    ``hydra.sweeper.params`` crossed with the command line's sweeps (a command-line key
    replaces the param of the same key). [] under another sweeper (e.g. Optuna)."""
    from hydra import initialize_config_dir
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    with initialize_config_dir(str(conf_dir), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        master = loader.load_configuration("config", list(overrides), run_mode=RunMode.MULTIRUN)
        if master.hydra.sweeper._target_ != f"{BasicSweeper.__module__}.{BasicSweeper.__name__}":
            return []
        return [loader.load_sweep_config(master, job) for job in _split_sweep(loader, master)]


def sweep_overrides(overrides: Sequence[str], conf_dir: Path = CONF_DIR) -> list[list[str]]:
    """The overrides of each job that ``python train.py -m <overrides>`` launches, in launch
    order (the lists :func:`sweep_jobs` composes), as Hydra's basic sweeper splits them."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    with initialize_config_dir(str(conf_dir), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        master = loader.load_configuration("config", list(overrides), run_mode=RunMode.MULTIRUN)
        return _split_sweep(loader, master)


def _split_sweep(loader, master: DictConfig) -> list[list[str]]:
    """The experiment's ``hydra.sweeper.params`` crossed with the command line's sweeps (a
    command-line key replaces the param of the same key): one override list per job."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    params = [f"{k}={v}" for k, v in (master.hydra.sweeper.params or {}).items()]
    parsed = OverridesParser.create(config_loader=loader).parse_overrides(params + list(master.hydra.overrides.task))
    return [list(job) for job in BasicSweeper.split_arguments(parsed, None)[0]]


def preflight(argv: Sequence[str], conf_dir: Path = CONF_DIR) -> None:
    """Validate the command line before Hydra creates or touches any output directory."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf import OmegaConf

    from hydra._internal.utils import get_args_parser  # Hydra's own command-line parser

    try:
        args = get_args_parser().parse_args(list(argv))
    except SystemExit:
        return  # a malformed Hydra flag: Hydra reports it itself
    overrides = list(args.overrides)
    check_group_choices(overrides, conf_dir)
    if args.cfg or args.info or args.help or args.hydra_help or args.shell_completion:
        return  # prints, runs nothing
    if args.config_name or args.config_path or args.config_dir or args.experimental_rerun:
        return  # another primary config than conf/config.yaml: Hydra composes it
    if args.multirun:
        # Hydra writes the sweep directory before any job starts: check every job first
        try:
            jobs = sweep_jobs(overrides, conf_dir)
        except HydraException as err:
            raise ConfigError(str(err).strip().splitlines()[0]) from err
        for num, job in enumerate(jobs):
            validate(job)
            check_sweep_dir(job, num)
        return
    try:
        with initialize_config_dir(str(conf_dir), version_base="1.3"):
            cfg = compose("config", overrides=overrides, return_hydra_config=True)
    except HydraException as err:
        raise ConfigError(str(err).strip().splitlines()[0]) from err
    validate(cfg)
    try:
        run_dir = OmegaConf.select(cfg, "hydra.run.dir")
    except Exception:  # interpolations only Hydra's runtime can resolve: a fresh dir
        return
    if run_dir:
        check_run_dir(run_dir, cfg.resume)
