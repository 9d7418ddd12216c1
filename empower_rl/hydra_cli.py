"""The command line's Hydra glue, the one user of Hydra's internals: the preflight of a
command line (each job of a sweep composed as Hydra's basic sweeper composes it, then
checked by :func:`empower_rl.validation.validate`), a sweep's job directories named by what
tells the jobs apart, and Hydra's composition errors as one line naming the key."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from empower_rl.config_dir import CONF_DIR, config_groups, group_options
from empower_rl.errors import ConfigError
from empower_rl.resume import RESUME_AUTO, check_resume, check_run_dir, check_sweep_dir, sweep_job_dir
from empower_rl.validation import _choice, validate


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
