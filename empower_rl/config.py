"""The config's checks and the command line's, under the one name their users import.

Each job has its own module: :mod:`empower_rl.config_dir` (where the configs are),
:mod:`empower_rl.validation` (the checks of a composed config), :mod:`empower_rl.resume`
(which checkpoint a run continues, which run directory it refuses) and
:mod:`empower_rl.hydra_cli` (the preflight of a command line, sweeps, Hydra's errors: the
one user of Hydra's internals). ``from empower_rl.config import validate, preflight, ...``
keeps working for all of them.
"""

from __future__ import annotations

from empower_rl.config_dir import CONF_DIR, config_dirs, config_groups, group_options
from empower_rl.constraints import Rule
from empower_rl.errors import ConfigError
from empower_rl.hydra_cli import (
    LAUNCHER_EXTRAS,
    NUMBERED,
    check_group_choices,
    check_launcher,
    hydra_error,
    preflight,
    searchpath_of,
    sweep_jobs,
    sweep_overrides,
    sweep_subdir,
)
from empower_rl.resume import RESUME_AUTO, check_resume, check_run_dir, check_sweep_dir, run_kind, sweep_job_dir
from empower_rl.validation import (
    ENV_SETTINGS,
    LOGGER_MODES,
    RULES,
    _choice,
    check_backend,
    check_device,
    check_env_transforms,
    check_settings,
    check_top_level,
    check_values,
    config_choice,
    hydra_choices,
    rule_for,
    setting_rule,
    settings,
    target_nodes,
    validate,
)

__all__ = [
    "CONF_DIR", "ENV_SETTINGS", "LAUNCHER_EXTRAS", "LOGGER_MODES", "NUMBERED", "RESUME_AUTO",
    "RULES", "ConfigError", "Rule", "_choice", "check_backend", "check_device", "check_env_transforms",
    "check_group_choices", "check_launcher", "check_resume", "check_run_dir", "check_settings", "check_sweep_dir",
    "check_top_level", "check_values", "config_choice", "config_dirs", "config_groups", "group_options", "hydra_choices",
    "hydra_error", "preflight", "rule_for", "run_kind", "searchpath_of", "setting_rule", "settings", "sweep_job_dir",
    "sweep_jobs", "sweep_overrides", "sweep_subdir", "target_nodes", "validate",
]
