"""Checks of a composed config, run before anything is written to a run directory.

Every failure is a :class:`ConfigError` whose message is one line naming the key and what
is accepted; ``train.py`` prints it and exits with status 2.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from empower_rl.constraints import BOOL, NON_NEGATIVE_INT, POSITIVE, POSITIVE_INT, Rule, parameter_rules, rule_in
from empower_rl.errors import ConfigError  # and from here: ``from empower_rl.config import ConfigError``


def _conf_dir() -> Path:
    """Where the Hydra configs are: the copy a wheel ships inside the package
    (``empower_rl/conf``, package data built from the top-level ``conf/``), else the clone's
    top-level ``conf/`` (an editable install, or the source tree on the path). The top-level
    ``conf/`` is the one copy kept in git (pyproject.toml maps it into the wheel)."""
    package = Path(__file__).resolve().parent
    shipped = package / "conf"
    return shipped if (shipped / "config.yaml").is_file() else package.parent / "conf"


#: the Hydra config directory of ``empower-rl`` / ``train.py`` (:func:`_conf_dir`)
CONF_DIR = _conf_dir()


LOGGER_MODES = ("offline", "online", "disabled")  # W&B's modes (logger.mode)


def config_dirs(searchpath: Iterable[str] = (), conf_dir: Path = CONF_DIR) -> list[Path]:
    """``conf_dir`` and the directories ``hydra.searchpath`` adds to it (``file://<dir>``, a
    plain path, or ``pkg://<package>``): where a user keeps config groups and options of their
    own (README, "Your own configs"). Entries that name no directory here are left out."""
    import importlib.util

    dirs = [conf_dir]
    for entry in searchpath:
        scheme, sep, where = str(entry).partition("://")
        if not sep:
            scheme, where = "file", str(entry)
        if scheme == "file":
            path = Path(where).expanduser()
        elif scheme == "pkg":
            try:
                spec = importlib.util.find_spec(where.replace("/", "."))
            except (ImportError, ValueError):
                spec = None
            locations = list(spec.submodule_search_locations or []) if spec is not None else []
            path = Path(locations[0]) if locations else None
        else:
            path = None
        if path is not None and path.is_dir():
            dirs.append(path)
    return dirs


def group_options(group: str, conf_dir: Path = CONF_DIR, *, searchpath: Iterable[str] = ()) -> list[str]:
    """The options of config group ``group``: its YAML files in ``conf_dir`` and in the
    ``searchpath`` directories (:func:`config_dirs`)."""
    return sorted({p.stem for d in config_dirs(searchpath, conf_dir) for p in (d / group).glob("*.yaml")})


def config_groups(conf_dir: Path = CONF_DIR, *, searchpath: Iterable[str] = ()) -> set[str]:
    """The top-level config groups of ``conf_dir`` and of the ``searchpath`` directories."""
    return {p.name for d in config_dirs(searchpath, conf_dir) for p in d.iterdir() if p.is_dir()}


def searchpath_of(overrides: Iterable[str]) -> list[str]:
    """The ``hydra.searchpath=[...]`` entries of a command line ([] without one)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    for override in OverridesParser.create().parse_overrides(list(overrides)):
        if override.get_key_element() == "hydra.searchpath" and isinstance(override.value(), list):
            return [str(v) for v in override.value()]
    return []


def check_group_choices(overrides: Iterable[str], conf_dir: Path = CONF_DIR) -> None:
    """Reject ``group=option`` overrides (sweeps included) whose option has no file, in
    ``conf_dir`` or in a directory that the command line's ``hydra.searchpath`` adds."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = list(overrides)
    searchpath = searchpath_of(overrides)
    groups = config_groups(conf_dir, searchpath=searchpath)
    for override in OverridesParser.create().parse_overrides(overrides):
        group = override.key_or_group.lstrip("+~")
        if group not in groups or override.is_delete():
            continue
        options = group_options(group, conf_dir, searchpath=searchpath)
        values = list(override.sweep_string_iterator()) if override.is_sweep_override() else [override.value()]
        for value in values:
            for option in value if isinstance(value, list) else [value]:
                if str(option) not in options:
                    raise ConfigError(f"{group}={option}: no such {group}; choose one of {', '.join(options)}")


# The value rules of the settings outside any ``_target_`` node, by dotted key (fnmatch: ``*``
# spans dots; the first pattern that matches a key decides). A ``_target_``'s settings are
# checked by the hints of its parameters (empower_rl.constraints); tests/test_bad_config.py
# fails on a numeric setting in conf/ that neither declares a rule for.
RULES: tuple[tuple[str, Rule], ...] = (
    ("collector.stagger", BOOL),
    ("collector.*", POSITIVE_INT),
    ("env.num_envs", POSITIVE_INT),
    ("env.max_episode_steps", POSITIVE_INT.or_null()),  # null: the task's own (envs.episode_steps)
    ("env.threads", POSITIVE_INT),
    ("seed", NON_NEGATIVE_INT),
    ("checkpoint_every_frames", POSITIVE_INT.or_null()),
    ("checkpoint_every_minutes", Rule("a positive number of minutes", POSITIVE.accepts).or_null()),
    ("evaluation.every_frames", POSITIVE_INT.or_null()),
    ("evaluation.episodes", POSITIVE_INT),
    ("evaluation.video", BOOL),
    ("progress", BOOL),
    ("checkpoint_replay", BOOL),
)

#: every setting of a conf/env file, and the code that reads it (validate refuses any other
#: ``env.`` key; tests/test_contracts.py holds every file to this list)
ENV_SETTINGS = {
    "name": "run names, W&B groups and errors (train.run_identity)",
    "task": "the registered gymnasium id that envs.make_env builds",
    "num_envs": "collector.num_envs (conf/collector/default.yaml)",
    "max_episode_steps": "gymnasium's TimeLimit in envs.make_env, and the evaluator's episode length "
                         "(null: the task's own, envs.episode_steps)",
    "kwargs": "the task's constructor keywords (envs.make_env)",
    "policy_keys": "what the algorithm's actor and critic read (train.build_pieces)",
    "info_keys": "the task's info entries read into each step's TensorDict (envs.make_env)",
    "success_key": "the info entry behind train/ and eval/success_rate",
    "transforms": "TorchRL transforms appended after the standard chain in every env (envs.make_env)",
    "backend": "what steps the task: gymnasium (SyncVectorEnv) or batched (empower_rl.batched)",
    "threads": "physics threads per batched env (empower_rl.batched; the gymnasium backend has none)",
}

RESUME_AUTO = "auto"  # resume=auto: this run dir's own checkpoint if it has one (not a path)


def rule_for(key: str) -> Rule | None:
    """The rule of the dotted ``key`` (the first pattern of :data:`RULES` it matches)."""
    return next((rule for pattern, rule in RULES if fnmatch.fnmatchcase(key, pattern)), None)


def settings(cfg: DictConfig, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(dotted key, resolved value)`` of every setting in ``cfg`` but Hydra's own, lists
    as one value. An interpolation of a whole node (``bound: ${bound}``) is skipped: its
    settings are read where they are written."""
    for key in cfg.keys():
        if str(key).startswith("_") or (not prefix and key == "hydra"):
            continue
        path = f"{prefix}{key}"
        try:
            value = cfg[key]
        except OmegaConfBaseException as err:
            raise ConfigError(f"{path}: {str(err).strip().splitlines()[0]}") from err
        if isinstance(value, DictConfig):
            if not OmegaConf.is_interpolation(cfg, key):
                yield from settings(value, f"{path}.")
        elif isinstance(value, ListConfig):
            if not OmegaConf.is_interpolation(cfg, key):
                yield path, OmegaConf.to_container(value, resolve=True)
        else:
            yield path, value


def check_values(cfg: DictConfig) -> None:
    """Every setting that :data:`RULES` has a rule for holds a value the rule accepts."""
    for key, value in settings(cfg):
        rule = rule_for(key)
        if rule is not None and not rule.accepts(value):
            raise ConfigError(rule.refusal(key, value))


def setting_rule(cfg: DictConfig, key: str) -> Rule | None:
    """The rule of the dotted ``key`` of ``cfg``: its parameter's, in the deepest ``_target_``
    node that holds it (:func:`empower_rl.constraints.parameter_rules`), else its
    :data:`RULES` pattern's; None where neither declares one."""
    from hydra.utils import get_object

    inside = [p for p, _ in target_nodes(cfg) if key.startswith(f"{p}.")]
    if not inside:
        return rule_for(key)
    path = max(inside, key=len)
    return rule_in(parameter_rules(get_object(OmegaConf.select(cfg, path)._target_)), key[len(path) + 1:])


def check_top_level(cfg: DictConfig, conf_dir: Path = CONF_DIR) -> None:
    """Refuse a top-level key that nothing reads (``+sed=3``): the accepted ones are those
    of ``conf/config.yaml`` and the config groups."""
    primary = OmegaConf.load(conf_dir / "config.yaml")
    groups = sorted(config_groups(conf_dir, searchpath=_searchpath(cfg)))
    accepted = [k for k in primary if k not in ("defaults", "hydra")] + groups
    unknown = [k for k in cfg if k not in accepted and k != "hydra"]
    if unknown:
        raise ConfigError(f"{unknown[0]}: not a setting; the top-level settings are {', '.join(sorted(accepted))}")


def _searchpath(cfg: DictConfig) -> list[str]:
    """``hydra.searchpath`` of the run: from ``cfg``'s hydra node when composed with it
    (preflight), else from the running Hydra app; [] outside Hydra."""
    from hydra.core.hydra_config import HydraConfig

    found = OmegaConf.select(cfg, "hydra.searchpath", default=None)
    if found is None and HydraConfig.initialized():
        found = HydraConfig.get().searchpath
    return [str(v) for v in found or []]


def check_device(device: Any) -> None:
    """``device`` is one that torch knows and this machine has (a CUDA device only when
    ``torch.cuda.is_available()``): otherwise the run fails after its directory is written."""
    import torch

    accepted = "choose cpu, cuda or cuda:<index>"
    try:
        dev = torch.device(str(device))
    except (RuntimeError, TypeError, ValueError):
        raise ConfigError(f"device={device}: not a torch device; {accepted}") from None
    if dev.type == "cpu":
        return
    if dev.type != "cuda":
        raise ConfigError(f"device={device}: not supported; {accepted}")
    if not torch.cuda.is_available():
        raise ConfigError(f"device={device}: CUDA is not available on this machine (torch {torch.__version__}); "
                          "use device=cpu")
    if dev.index is not None and dev.index >= torch.cuda.device_count():
        raise ConfigError(f"device={device}: this machine has {torch.cuda.device_count()} CUDA device(s), "
                          f"cuda:0 to cuda:{torch.cuda.device_count() - 1}")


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


def validate(cfg: DictConfig) -> None:
    """Check the values no schema can: names, ranges, budgets, divisibility, the device,
    resume paths. Names come first: a misspelt key is the likelier mistake."""
    check_top_level(cfg)
    unknown = [k for k in cfg.env if k not in ENV_SETTINGS]
    if unknown:
        raise ConfigError(f"env.{unknown[0]}: not a setting of an env; an env takes {', '.join(ENV_SETTINGS)}")
    check_env_transforms(cfg)
    check_backend(cfg)
    for path, _ in target_nodes(cfg):
        check_settings(cfg, path)
    check_values(cfg)
    col = cfg.collector
    if col.num_envs % col.num_workers:
        raise ConfigError(
            f"collector.num_envs={col.num_envs}: must be divisible by collector.num_workers={col.num_workers}"
        )
    if col.frames_per_batch % col.num_envs:
        raise ConfigError(
            f"collector.frames_per_batch={col.frames_per_batch}: must be a multiple of "
            f"collector.num_envs={col.num_envs}"
        )
    if col.total_frames < col.frames_per_batch:
        raise ConfigError(
            f"collector.total_frames={col.total_frames}: must be at least "
            f"collector.frames_per_batch={col.frames_per_batch}"
        )
    unknown = [b for b in cfg.logger.backends if b not in LOGGER_BACKENDS]
    if unknown:
        raise ConfigError(f"logger.backends: no backend {unknown[0]}; choose from {', '.join(LOGGER_BACKENDS)} "
                          "(CSV is always written)")
    mode = OmegaConf.select(cfg, "logger.mode")
    if mode is not None and mode not in LOGGER_MODES:
        raise ConfigError(f"logger.mode={mode}: choose one of {', '.join(LOGGER_MODES)} (WANDB_MODE wins when set)")
    check_device(cfg.device)
    check_resume(cfg)


LOGGER_BACKENDS = ("wandb", "tensorboard")  # what RunLogger writes besides CSV


def check_backend(cfg: DictConfig) -> None:
    """``env.backend`` names a backend that steps the task (``collector.stagger`` one with
    staggered clocks): :func:`empower_rl.envs.check_backend`'s line."""
    from empower_rl.envs import check_backend as refuse

    try:
        refuse(cfg.env, stagger=bool(OmegaConf.select(cfg, "collector.stagger")))
    except ValueError as err:
        raise ConfigError(str(err)) from None


def check_env_transforms(cfg: DictConfig) -> None:
    """Each entry of ``env.transforms`` is a ``_target_`` node naming a TorchRL ``Transform``
    (one line naming the entry otherwise); its keywords are checked with every other
    ``_target_`` node (:func:`target_nodes`)."""
    from hydra.utils import get_object
    from torchrl.envs import Transform

    for i, node in enumerate(cfg.env.get("transforms") or []):
        where = f"env.transforms[{i}]"
        if not isinstance(node, DictConfig) or "_target_" not in node:
            raise ConfigError(f"{where}: not a transform; give a _target_ node, e.g. "
                              "{_target_: torchrl.envs.transforms.RenameTransform, in_keys: [...], out_keys: [...]}")
        try:
            target = get_object(node._target_)
        except Exception:
            raise ConfigError(f"{where}._target_={node._target_}: no such transform (a TorchRL Transform class, "
                              "e.g. torchrl.envs.transforms.RenameTransform)") from None
        if not (isinstance(target, type) and issubclass(target, Transform)):
            raise ConfigError(f"{where}._target_={node._target_}: not a TorchRL Transform")


def target_nodes(cfg: DictConfig | ListConfig, prefix: str = "") -> Iterator[tuple[str, DictConfig]]:
    """``(dotted path, node)`` of every node with a ``_target_`` (algorithm, reward, each
    reward component, bound), interpolated copies of a node left out."""
    keys = range(len(cfg)) if isinstance(cfg, ListConfig) else cfg.keys()  # lists too: env.transforms
    for key in keys:
        if (not prefix and key == "hydra") or OmegaConf.is_interpolation(cfg, key):
            continue
        node = cfg._get_node(key)
        if isinstance(node, DictConfig) and not node._is_none():
            if "_target_" in node:
                yield f"{prefix}{key}", node
            yield from target_nodes(node, f"{prefix}{key}.")
        elif isinstance(node, ListConfig) and not node._is_none():
            yield from target_nodes(node, f"{prefix}{key}.")


def check_settings(cfg: DictConfig, path: str) -> None:
    """Every key of the node at ``path`` must be a keyword its ``_target_`` accepts, holding a
    value that the keyword's hint accepts (:func:`empower_rl.constraints.parameter_rules`:
    ``Annotated`` rules, ``Literal`` choices, ``bool``). The command line cannot add a key
    (Hydra's struct mode refuses it), but an experiment file can: e.g. ``experiment=smoke``
    sets PPO's ``epochs``, which ``algorithm=sac`` does not have."""
    import inspect

    from hydra.utils import get_object

    node = OmegaConf.select(cfg, path)
    if not isinstance(node, DictConfig) or "_target_" not in node:
        return
    target = get_object(node._target_)
    params = inspect.signature(target).parameters
    accepted = [k for k, p in params.items() if p.kind is not inspect.Parameter.VAR_POSITIONAL]
    keys = [k for k in node if not str(k).startswith("_")]
    unknown = [k for k in keys if k not in accepted]
    if unknown and not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        experiment = _choice(cfg, "experiment")
        what = f"{path}={_choice(cfg, path)}" if "." not in path else f"{target.__name__} ({path})"
        raise ConfigError(
            f"{path}.{unknown[0]}: not a setting of {what}, which accepts "
            + ", ".join(k for k in keys if k in accepted)
            + (f" (experiment={experiment} is selected)" if experiment else "")
        )
    rules = parameter_rules(target)
    inner = [p for p, _ in target_nodes(node)]  # nodes of their own _target_, checked by it
    for key, value in settings(node, f"{path}."):
        key = key[len(path) + 1:]
        if any(key == p or key.startswith(f"{p}.") for p in inner):
            continue
        rule = rule_in(rules, key)
        if rule is not None and not rule.accepts(value):
            raise ConfigError(rule.refusal(f"{path}.{key}", value))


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
    the job will resolve them (the job number, or the names :func:`sweep_subdir` gives); None
    when that needs what only the launched job knows (e.g. ``${hydra.job.id}``)."""
    job = job.copy()
    with open_dict(job.hydra.job):
        job.hydra.job.num = num
    try:
        return Path(str(OmegaConf.select(job, "hydra.sweep.dir", throw_on_missing=True))) / str(
            OmegaConf.select(job, "hydra.sweep.subdir", throw_on_missing=True))
    except OmegaConfBaseException:
        return None


#: the subdir Hydra names a sweep's jobs by when nothing else is set: 0/, 1/, ...
NUMBERED = "${hydra.job.num}"


def sweep_subdir(argv: Sequence[str], conf_dir: Path = CONF_DIR) -> list[str]:
    """``["hydra.sweep.subdir=..."]``: a multirun's job directories named by what tells the
    jobs apart, as ``analysis.staged`` names them: the values of the keys the sweep varies
    (the experiment's ``hydra.sweeper.params``, then the command line's sweeps), the seed last
    as ``s<seed>`` (``experiment=fig3a_box seed=0``: ``none-s0``, ``icm-s0``, ...;
    ``experiment=smoke seed=0,1``: ``s0``, ``s1``). ``[]`` (Hydra's ``0/``, ``1/``, ...) for a
    single run, when the command line or the experiment sets ``hydra.sweep.subdir``, under
    another sweeper, for a key these names cannot spell (``group@package``, a nested group),
    and when ``hydra.sweep.dir`` already holds numbered jobs (a sweep started before the names
    came in continues in them)."""
    from hydra import initialize_config_dir
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra._internal.utils import get_args_parser
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from hydra.types import RunMode

    try:
        args = get_args_parser().parse_args(list(argv))
    except SystemExit:
        return []
    if not args.multirun or args.cfg or args.info or args.help or args.hydra_help or args.shell_completion \
            or args.config_name or args.config_path or args.config_dir or args.experimental_rerun:
        return []
    overrides = list(args.overrides)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except HydraException:
        return []
    if any(o.key_or_group == "hydra.sweep.subdir" for o in parsed):
        return []
    try:
        with initialize_config_dir(str(conf_dir), version_base="1.3"):
            master = GlobalHydra.instance().config_loader().load_configuration(
                "config", overrides, run_mode=RunMode.MULTIRUN)
    except (HydraException, OmegaConfBaseException):
        return []  # preflight names what does not compose
    sweeper = f"{BasicSweeper.__module__}.{BasicSweeper.__name__}"
    if master.hydra.sweeper._target_ != sweeper or \
            OmegaConf.to_container(master.hydra.sweep, resolve=False)["subdir"] != NUMBERED:
        return []
    keys = list(master.hydra.sweeper.params or {})
    keys += [o.key_or_group for o in parsed if o.is_sweep_override() and o.key_or_group not in keys]
    keys = [k for k in keys if k != "seed" and not k.startswith("hydra.")]
    choices = master.hydra.runtime.choices
    if any(o.package for o in parsed if o.key_or_group in keys) or any("/" in k or "@" in k for k in keys):
        return []
    if _numbered_jobs_in(master):
        return []
    parts = [f"${{hydra.runtime.choices.{k}}}" if k in choices else f"${{{k}}}" for k in keys]
    return ["hydra.sweep.subdir=" + "-".join([*parts, "s${seed}"])]


def _numbered_jobs_in(master: DictConfig) -> bool:
    """Whether ``hydra.sweep.dir`` holds jobs of a sweep named ``0/``, ``1/``, ..."""
    try:
        root = Path(str(OmegaConf.select(master, "hydra.sweep.dir", throw_on_missing=True)))
    except OmegaConfBaseException:
        return False
    return root.is_dir() and any(p.name.isdigit() and ((p / ".hydra").is_dir() or (p / "checkpoints").exists())
                                 for p in root.iterdir())


#: the extra that installs each launcher plugin named in conf/hydra/launcher/
LAUNCHER_EXTRAS = {"hydra_plugins.hydra_ray_launcher": "ray", "hydra_plugins.hydra_submitit_launcher": "slurm"}


def check_launcher(job: DictConfig) -> None:
    """The sweep's launcher plugin is installed (else Hydra fails with a traceback after
    writing the sweep directory): one line naming the extra that installs it."""
    import importlib.util

    target = str(OmegaConf.select(job, "hydra.launcher._target_", default="") or "")
    for package, extra in LAUNCHER_EXTRAS.items():
        if target.startswith(package + ".") and importlib.util.find_spec(package) is None:
            choice = _choice(job, "hydra/launcher") or target
            raise ConfigError(f"hydra/launcher={choice}: its Hydra plugin ({package}) is not installed here; "
                              f"pip install 'empower-rl[{extra}]' (in a clone: pip install -e '.[{extra}]')")


def sweep_jobs(overrides: Sequence[str], conf_dir: Path = CONF_DIR) -> list[DictConfig]:
    """The config of each job that ``python train.py -m <overrides>`` launches, in launch
    order, composed as Hydra's basic sweeper composes them: an experiment's
    ``hydra.sweeper.params`` crossed with the command line's sweeps (a command-line key
    replaces the param of the same key). [] under another sweeper (e.g. Optuna)."""
    from hydra import initialize_config_dir
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from hydra.types import RunMode

    with initialize_config_dir(str(conf_dir), version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        master = loader.load_configuration("config", list(overrides), run_mode=RunMode.MULTIRUN)
        if master.hydra.sweeper._target_ != f"{BasicSweeper.__module__}.{BasicSweeper.__name__}":
            return []
        jobs, failed = [], None
        for num, job in enumerate(_split_sweep(loader, master)):
            try:
                jobs.append(loader.load_sweep_config(master, job))
            except HydraException as err:
                failed = num, job, err
                break
    if failed is None:
        return jobs
    num, job, err = failed  # named with the job's own config (composed afresh), not the master's
    raise ConfigError(f"{hydra_error(err, job, conf_dir)} (sweep job {num}: "
                      f"{' '.join(o for o in job if not o.startswith('hydra.'))})") from err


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


def hydra_error(err: Exception, overrides: Sequence[str], conf_dir: Path = CONF_DIR) -> ConfigError:
    """Hydra's composition error as one line that names the key: an override that does not
    parse is quoted, and a key that is not in the config (``algorithm.lrr=1``, which
    Hydra's struct mode refuses) is named with the settings its parent accepts."""
    import re

    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    first = str(err).strip().splitlines()[0]
    parser = OverridesParser.create()
    for override in overrides:
        try:
            parser.parse_overrides([override])
        except HydraException as bad:
            why = [line for line in str(bad).strip().splitlines()
                   if not line.startswith(("Error parsing override", "See "))]
            return ConfigError(f"{override}: not an override Hydra parses ({why[0] if why else first}); "
                               "write key=value, e.g. seed=1")
    match = re.match(r"Could not override '([^']+)'", first)
    if not match:
        return ConfigError(first)
    key = match.group(1)
    parent, _, name = key.rpartition(".")
    # the config without the refused key (and without sweeps, which compose() cannot take)
    rest = [o for o in overrides if not o.lstrip("~+").startswith(f"{key}=")
            and not parser.parse_overrides([o])[0].is_sweep_override()]
    try:
        with initialize_config_dir(str(conf_dir), version_base="1.3"):
            cfg = compose("config", overrides=rest)
    except HydraException:
        return ConfigError(f"{key}: no such setting ({first})")
    node = OmegaConf.select(cfg, parent) if parent else cfg
    if isinstance(node, DictConfig) and name in node:  # not the config Hydra refused it in
        return ConfigError(f"{key}: no such setting ({first})")
    while parent and not isinstance(node, DictConfig):  # the nearest node that exists
        parent = parent.rpartition(".")[0]
        node = OmegaConf.select(cfg, parent) if parent else cfg
    keys = ", ".join(k for k in node if not str(k).startswith("_"))
    return ConfigError(f"{key}: no such setting; {parent or 'the top level'} accepts {keys}")


def preflight(argv: Sequence[str], conf_dir: Path = CONF_DIR) -> None:
    """Validate the command line before Hydra creates or touches any output directory."""
    from hydra._internal.utils import get_args_parser  # Hydra's own command-line parser
    from hydra.errors import HydraException

    try:
        args = get_args_parser().parse_args(list(argv))
    except SystemExit:
        return  # a malformed Hydra flag: Hydra reports it itself
    overrides = list(args.overrides)
    try:
        _preflight(args, overrides, conf_dir)
    except HydraException as err:
        raise hydra_error(err, overrides, conf_dir) from err


def _preflight(args, overrides: list[str], conf_dir: Path) -> None:
    from hydra import compose, initialize_config_dir

    from empower_rl import checkpoint

    check_group_choices(overrides, conf_dir)
    if args.cfg or args.info or args.help or args.hydra_help or args.shell_completion:
        return  # prints, runs nothing
    if args.config_name or args.config_path or args.config_dir or args.experimental_rerun:
        return  # another primary config than conf/config.yaml: Hydra composes it
    if args.multirun:
        # Hydra writes the sweep directory before any job starts: check every job first
        seen: dict[Path, int] = {}
        for num, job in enumerate(sweep_jobs(overrides, conf_dir)):
            if num == 0:
                check_launcher(job)
            validate(job)
            job_dir = sweep_job_dir(job, num)
            if job_dir is not None and seen.setdefault(job_dir, num) != num:
                raise ConfigError(f"hydra.sweep.subdir={OmegaConf.to_container(job.hydra.sweep)['subdir']}: jobs "
                                  f"{seen[job_dir]} and {num} would both write to {job_dir}; name the jobs' "
                                  "directories by a key that tells them apart (or by ${hydra.job.num})")
            if job_dir is not None:
                checkpoint.check_free(job_dir)
            check_sweep_dir(job, num)
            if job.resume == RESUME_AUTO and job_dir is not None:
                check_resume(job, job_dir)
        return
    with initialize_config_dir(str(conf_dir), version_base="1.3"):
        cfg = compose("config", overrides=overrides, return_hydra_config=True)
    validate(cfg)
    try:
        run_dir = OmegaConf.select(cfg, "hydra.run.dir")
    except Exception:  # interpolations only Hydra's runtime can resolve: a fresh dir
        return
    if run_dir:
        checkpoint.check_free(run_dir)  # not while another process trains there
        check_run_dir(run_dir, cfg.resume)
        if cfg.resume == RESUME_AUTO:  # the run already in run_dir (an explicit path was checked above)
            check_resume(cfg, run_dir)
