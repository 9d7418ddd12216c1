"""empower-rl's command line: ``empower-rl reward=empowerment_icm env=pr2_box bound=vlb``.

The one Hydra app behind ``empower-rl`` (the console entry point), ``python -m empower_rl``
and ``python train.py`` in a clone. It composes :data:`empower_rl.config.CONF_DIR` (the clone's
top-level ``conf/``, or the copy a wheel ships inside the package) and hands the config to
:func:`empower_rl.train.run`. Bad input (an unknown option, a non-positive budget, ...) is
caught before Hydra writes any output. Every error that ends a run
(:class:`empower_rl.errors.EndsRun`) ends the command the same way, with one line on stderr
and the error's exit status (:func:`end`): bad input 2; a NaN or inf met while training
(guards.py) 3, the last good checkpoint kept; a dead collector worker 1; Ctrl-C 130; a stop
signal 128 + the signal, after its checkpoint.
"""

from __future__ import annotations

import os
import sys
from typing import NoReturn

import hydra
from omegaconf import DictConfig

from empower_rl.config import CONF_DIR, preflight, sweep_subdir
from empower_rl.errors import ConfigError, EndsRun


def end(err: EndsRun) -> NoReturn:
    """Print ``err``'s line on stderr (:meth:`~empower_rl.errors.EndsRun.line`) and exit
    with its status (:attr:`~empower_rl.errors.EndsRun.exit_code`)."""
    line = err.line()
    if line is not None:
        print(line, file=sys.stderr)
    sys.exit(err.exit_code)


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    """The Hydra task: one run (or one job of a sweep) of ``cfg``."""
    if cfg.evaluation.get("video") and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    from empower_rl.train import run

    try:
        run(cfg)
    except EndsRun as err:  # run has shut the collector down and saved what it could
        end(err)


def refuse_bad_input(argv: list[str]) -> list[str]:
    """Check the command line ``argv`` before Hydra writes anything: the overrides that name a
    sweep's job directories by what differs between the jobs
    (:func:`empower_rl.config.sweep_subdir`), to add to it, or exit with status 2 and one line
    on stderr for bad input (:func:`empower_rl.config.preflight`). The tests call it in-process."""
    try:
        extra = sweep_subdir(argv)
        preflight([*argv, *extra])
    except ConfigError as err:
        end(err)
    return extra


def cli() -> None:
    """The console entry point: check the command line (:func:`refuse_bad_input`), then run Hydra."""
    sys.argv.extend(refuse_bad_input(sys.argv[1:]))
    main()
