"""Where the Hydra configs are: the package's conf directory, those a ``hydra.searchpath``
adds, and the options of each config group (the names an ``env=...`` override may take)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path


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


def config_dirs(searchpath: Iterable[str] = (), conf_dir: Path = CONF_DIR) -> list[Path]:
    """``conf_dir`` and the directories ``hydra.searchpath`` adds to it (``file://<dir>``, a
    plain path, or ``pkg://<package>``): where a user keeps config groups and options of their
    own (README, "Runs and overrides"). Entries that name no directory here are left out."""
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
