"""Checks of a composed config, run before anything is written to a run directory.

Every failure is a :class:`ConfigError` whose message is one line naming the key and what
is accepted; the command line (``app.main``) prints it and exits with status 2 (``errors.ConfigError``). A ``_target_``'s settings are
checked by its parameters' hints (:mod:`empower_rl.constraints`), the rest by :data:`RULES`.
"""

from __future__ import annotations

import fnmatch
import functools
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from empower_rl.config_dir import CONF_DIR, config_dirs, config_groups
from empower_rl.constraints import BOOL, NON_NEGATIVE_INT, POSITIVE, POSITIVE_INT, Rule, parameter_rules, rule_in
from empower_rl.errors import ConfigError
from empower_rl.resume import check_resume


LOGGER_MODES = ("offline", "online", "disabled")  # W&B's modes (logger.mode)


# The value rules of the settings outside any ``_target_`` node, by dotted key (fnmatch: ``*``
# spans dots; the first pattern that matches a key decides). A ``_target_``'s settings are
# checked by the hints of its parameters (empower_rl.constraints); tests/test_bad_config.py
# fails on a numeric setting in conf/ that neither declares a rule for.
RULES: tuple[tuple[str, Rule], ...] = (
    ("collector.stagger", BOOL),
    ("collector.exact_resume", BOOL),
    ("collector.*", POSITIVE_INT),
    ("env.num_envs", POSITIVE_INT),
    ("env.max_episode_steps", POSITIVE_INT.or_null()),  # null: the task's own (envs.episode_steps)
    ("env.threads", POSITIVE_INT),
    ("env.kwargs.impratio", POSITIVE),  # MuJoCo's opt.impratio of the Fetch lifting tasks
    ("seed", NON_NEGATIVE_INT),
    ("checkpoint_every_frames", POSITIVE_INT.or_null()),
    ("checkpoint_every_minutes", Rule("a positive number of minutes", POSITIVE.accepts).or_null()),
    ("evaluation.every_frames", POSITIVE_INT.or_null()),
    ("evaluation.episodes", POSITIVE_INT),
    ("evaluation.video", BOOL),
    ("evaluation.sampled", BOOL),
    ("progress", BOOL),
    ("update_threads", POSITIVE_INT.or_null()),  # null: TorchRL's (train.update)
    ("checkpoint_replay", BOOL),
)


#: every setting of a conf/env file, and the code that reads it (validate refuses any other
#: ``env.`` key; tests/test_contracts.py holds every file to this list)
ENV_SETTINGS = {
    "name": "run names, W&B groups and errors (build.run_identity)",
    "task": "the registered gymnasium id that envs.make_env builds",
    "num_envs": "collector.num_envs (conf/collector/default.yaml)",
    "max_episode_steps": "gymnasium's TimeLimit in envs.make_env, and the evaluator's episode length "
                         "(null: the task's own, envs.episode_steps)",
    "kwargs": "the task's constructor keywords (envs.make_env)",
    "policy_keys": "what the algorithm's actor and critic read (build.build_pieces)",
    "info_keys": "the task's info entries read into each step's TensorDict (envs.make_env)",
    "success_key": "the info entry behind train/ and eval/success_rate",
    "transforms": "TorchRL transforms appended after the standard chain in every env (envs.make_env)",
    "backend": "what steps the task: gymnasium (SyncVectorEnv) or batched (empower_rl.batched)",
    "threads": "physics threads per batched env (empower_rl.batched; the gymnasium backend has none)",
}


def validate(cfg: DictConfig) -> None:
    """Check the values no schema can: names, ranges, budgets, divisibility, the device,
    resume paths. Names come first: a misspelt key is the likelier mistake."""
    check_top_level(cfg)
    unknown = [k for k in cfg.env if k not in ENV_SETTINGS]
    if unknown:
        raise ConfigError(f"env.{unknown[0]}: not a setting of an env; an env takes {', '.join(ENV_SETTINGS)}")
    check_env_transforms(cfg)
    check_backend(cfg)
    check_episode_steps(cfg)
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
    from empower_rl.logging import BACKENDS as LOGGER_BACKENDS  # here: torch and torchrl only when checking

    unknown = [b for b in cfg.logger.backends if b not in LOGGER_BACKENDS]
    if unknown:
        raise ConfigError(f"logger.backends: no backend {unknown[0]}; choose from {', '.join(LOGGER_BACKENDS)} "
                          "(CSV is always written)")
    mode = OmegaConf.select(cfg, "logger.mode")
    if mode is not None and mode not in LOGGER_MODES:
        raise ConfigError(f"logger.mode={mode}: choose one of {', '.join(LOGGER_MODES)} (WANDB_MODE wins when set)")
    check_exact_resume(cfg)
    check_draw_ahead(cfg)
    check_device(cfg.device)
    check_resume(cfg)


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


def check_backend(cfg: DictConfig) -> None:
    """``env.backend`` names a backend that steps the task (``collector.stagger`` one with
    staggered clocks): :func:`empower_rl.envs.check_backend`'s line."""
    from empower_rl.envs import check_backend as refuse

    try:
        refuse(cfg.env, stagger=bool(OmegaConf.select(cfg, "collector.stagger")),
               episode_seeds=bool(OmegaConf.select(cfg, "collector.exact_resume")))
    except ValueError as err:
        raise ConfigError(str(err)) from None


def check_exact_resume(cfg: DictConfig) -> None:
    """``collector.exact_resume`` needs what makes a checkpoint fall between episodes with
    nothing in flight (episode clocks together, whole episodes per batch) and every state a
    resume needs in the checkpoint; the batched backend is :func:`check_backend`'s check."""
    col = cfg.collector
    if not col.get("exact_resume", False):
        return
    # the backend: check_backend's (envs.check_backend)
    if col.get("stagger", False):
        raise ConfigError("collector.exact_resume=true: needs collector.stagger=false (staggered episodes are "
                          "in flight at every checkpoint)")
    if col.num_workers < 2:
        raise ConfigError(f"collector.exact_resume=true: needs collector.num_workers >= 2 (got {col.num_workers}): "
                          "an in-process collector's episode seeds would reseed the trainer itself")
    if str(cfg.device) != "cpu":
        raise ConfigError(f"collector.exact_resume=true: needs device=cpu (device={cfg.device}): checkpoints keep "
                          "the CPU generator only")
    replayed = [k for k, v in settings(cfg.reward, "reward.") if k.endswith(".replay_frames") and v]
    if replayed:
        raise ConfigError(f"collector.exact_resume=true: {replayed[0]} > 0 keeps transitions no checkpoint holds")
    if "buffer_size" in cfg.algorithm and not cfg.get("checkpoint_replay", True):
        raise ConfigError("collector.exact_resume=true: needs checkpoint_replay=true (a resumed replay buffer "
                          "would refill from empty)")
    from empower_rl.envs import episode_steps

    steps, per_env = episode_steps(cfg.env), col.frames_per_batch // col.num_envs
    if per_env % steps:
        raise ConfigError(f"collector.exact_resume=true: needs whole episodes per batch; collector.frames_per_batch="
                          f"{col.frames_per_batch} is {per_env} steps per env, episodes are {steps}")


def check_draw_ahead(cfg: DictConfig) -> None:
    """``algorithm.draw_ahead`` evaluates a batch's samples with the networks of its start:
    only right when they train once per collected batch (``reward_train=batch``)."""
    if OmegaConf.select(cfg, "algorithm.draw_ahead", default=False):
        schedule = OmegaConf.select(cfg, "algorithm.reward_train")
        if schedule != "batch":
            raise ConfigError(f"algorithm.draw_ahead=true: needs algorithm.reward_train=batch (got {schedule}): "
                              "with sample the reward networks change between samples")


def check_episode_steps(cfg: DictConfig) -> None:
    """``env.task`` names a task gymnasium knows (its module imported, for ``module:id``), and
    ``env.max_episode_steps=null`` (the task's own length) one that registers a length: one
    line before anything is written, not a traceback at the first env or the first evaluation."""
    if "task" not in cfg.env:
        return
    import gymnasium as gym

    from empower_rl.envs import episode_steps

    try:  # imports the task's module and reads its registered spec
        episode_steps({"task": cfg.env.task, "max_episode_steps": None})
    except ValueError as err:  # no registered length: only a mistake where none is given
        if cfg.env.get("max_episode_steps") is None:
            raise ConfigError(str(err)) from None
    except (gym.error.Error, ImportError) as err:
        raise ConfigError(f"env.task={cfg.env.task}: {str(err).splitlines()[0]}") from None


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
        if not (isinstance(target, type) and issubclass(target, Transform)) and not _makes_transform(target, Transform):
            raise ConfigError(f"{where}._target_={node._target_}: not a TorchRL Transform "
                              "(a Transform class, or a function annotated to return one)")


def _makes_transform(target: Any, transform: type) -> bool:
    """Whether ``target`` is a function whose return annotation is a ``transform`` subclass
    (a factory such as :func:`empower_rl.rewards.diayn.skill_primer`)."""
    import typing

    if isinstance(target, type) or not callable(target):
        return False
    try:
        made = typing.get_type_hints(target).get("return")
    except Exception:  # unresolvable hints: not a declared factory
        return False
    return isinstance(made, type) and issubclass(made, transform)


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
    (preflight), else from the running Hydra app, else read from ``cfg`` itself
    (:func:`config_choice`: a config that ``compose()`` made without Hydra's node); None when
    unset or when the config does not tell."""
    choice = OmegaConf.select(cfg, f"hydra.runtime.choices.{group}", default=None)
    if choice is None:
        choice = hydra_choices().get(group)
    return choice if choice is not None else config_choice(cfg, group)


def config_choice(cfg: DictConfig, group: str, conf_dir: Path = CONF_DIR) -> str | None:
    """The option of ``group`` whose file ``cfg.<group>`` was composed from, read from the
    config alone: the one option with the same ``name`` (an env) or, for a node without one,
    the same ``_target_``s (an algorithm; a reward with its components; a bound). None for a
    group that ``cfg`` holds no node of (an experiment), and when no option or several fit."""
    node = cfg.get(group) if "/" not in group else None
    want = _identity(node) if isinstance(node, DictConfig) else None
    if want is None:
        return None
    dirs = tuple(config_dirs(_searchpath(cfg), conf_dir))
    files = tuple((p, p.stat().st_mtime_ns) for d in dirs for p in sorted((d / group).glob("*.yaml")))
    fits = [option for option, identity in _identities(dirs, group, files).items() if identity == want]
    if len(fits) > 1:  # options of the same _target_s (empowerment_icm, empowerment_icm_paper): the
        # one whose settings agree with the node's in the most places, if one agrees in more than the rest
        agree = {option: _agreement(_option(dirs, group, option), node) for option in fits}
        best = max(agree.values())
        fits = [option for option, n in agree.items() if n == best]
    return fits[0] if len(fits) == 1 else None


def _agreement(option: DictConfig, node: DictConfig) -> int:
    """How many of ``option``'s leaf settings ``node`` has with the same value (unresolved)."""
    def leaves(tree, prefix=()):
        if isinstance(tree, dict):
            for k, v in tree.items():
                yield from leaves(v, (*prefix, k))
        else:
            yield prefix, tree

    have = dict(leaves(OmegaConf.to_container(node, resolve=False)))
    return sum(have.get(k, object()) == v for k, v in leaves(OmegaConf.to_container(option, resolve=False)))


@functools.lru_cache(maxsize=64)
def _identities(dirs: tuple[Path, ...], group: str, files: tuple) -> dict[str, tuple | None]:
    """:func:`_identity` of each option of ``group`` (cached while its ``files`` stay as they were)."""
    return {p.stem: _identity(_option(dirs, group, p.stem)) for p, _ in files}


def _identity(node: DictConfig) -> tuple | None:
    """What tells an option of a group apart from the others (:func:`config_choice`)."""
    if "name" in node and not OmegaConf.is_interpolation(node, "name"):
        return ("name", node.name)
    targets = {str(n._target_) for _, n in target_nodes(node)} | ({str(node._target_)} if "_target_" in node else set())
    return ("targets", frozenset(targets)) if targets else None


def _option(dirs: tuple[Path, ...], group: str, option: str, seen: tuple[str, ...] = ()) -> DictConfig:
    """The file of ``group``'s ``option`` as composed with the options of its own group that
    its defaults list names (``_self_`` last unless placed, as Hydra orders them); what the
    list says about other groups is left out."""
    path = next((p for d in dirs if (p := d / group / f"{option}.yaml").is_file()), None)
    if path is None or option in seen:
        return OmegaConf.create()
    node = OmegaConf.load(path)
    defaults = list(node.pop("defaults", None) or [])
    parts = [node if entry == "_self_" else _option(dirs, group, entry, (*seen, option))
             for entry in (defaults if "_self_" in defaults else [*defaults, "_self_"])
             if isinstance(entry, str) and "/" not in entry and "@" not in entry]
    return OmegaConf.merge(*parts)
