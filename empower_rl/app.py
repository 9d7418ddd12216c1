"""empower-rl's command line: ``empower-rl reward=empowerment_icm env=pr2_box bound=vlb``.

The one Hydra app behind ``empower-rl`` (the console entry point), ``python -m empower_rl``
and ``python train.py`` in a clone. It composes :data:`empower_rl.config.CONF_DIR` (the clone's
top-level ``conf/``, or the copy a wheel ships inside the package) and hands the config to
:func:`empower_rl.train.run`. Bad input (an unknown option, a non-positive budget, ...) is
caught before Hydra writes any output: one line on stderr naming the key and what is accepted,
exit status 2. A NaN or inf met while training (guards.py) stops the run with one line naming
the key and the frame, exit status 3, the last good checkpoint kept.
"""

from __future__ import annotations

import os
import sys

import hydra
from omegaconf import DictConfig

from empower_rl.config import CONF_DIR, ConfigError, preflight, sweep_subdir


def fail(err: Exception, status: int = 2) -> None:
    print(f"error: {err}", file=sys.stderr)
    sys.exit(status)


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def main(cfg: DictConfig) -> None:
    """The Hydra task: one run (or one job of a sweep) of ``cfg``."""
    if cfg.evaluation.get("video") and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering
    from empower_rl.guards import EXIT_STATUS, NonFiniteError
    from empower_rl.train import Interrupted, WorkerDied, run

    try:
        run(cfg)
    except ConfigError as err:
        fail(err)
    except NonFiniteError as err:  # a reward's too (RewardError); run shut the collector down
        fail(err, EXIT_STATUS)
    except WorkerDied as err:
        fail(err, 1)
    except Interrupted as err:
        print(f"\n{err}", file=sys.stderr)
        sys.exit(130)


def refuse_bad_input(argv: list[str]) -> list[str]:
    """Check the command line ``argv`` before Hydra writes anything: the overrides that name a
    sweep's job directories by what differs between the jobs
    (:func:`empower_rl.config.sweep_subdir`), to add to it, or exit with status 2 and one line
    on stderr for bad input (:func:`empower_rl.config.preflight`). The tests call it in-process."""
    try:
        extra = sweep_subdir(argv)
        preflight([*argv, *extra])
    except ConfigError as err:
        fail(err)
    return extra


def cli() -> None:
    """The console entry point: check the command line (:func:`refuse_bad_input`), then run Hydra."""
    sys.argv.extend(refuse_bad_input(sys.argv[1:]))
    main()
