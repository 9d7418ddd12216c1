"""empower-rl's command line: ``python train.py reward=empowerment_icm env=pr2_box bound=vlb``.

Composes ``conf/`` with Hydra and hands the config to :func:`empower_rl.train.run`. Bad input
(an unknown option, a non-positive budget, ...) is caught before Hydra writes any output: one
line on stderr naming the key and what is accepted, exit status 2. A NaN or inf met while
training (guards.py) stops the run with one line naming the key and the frame, exit status 3,
the last good checkpoint kept.
"""

import os
import sys

import hydra
from omegaconf import DictConfig

from empower_rl.config import ConfigError, preflight


def fail(err: Exception, status: int = 2) -> None:
    print(f"error: {err}", file=sys.stderr)
    sys.exit(status)


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def main(cfg: DictConfig) -> None:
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


if __name__ == "__main__":
    try:
        preflight(sys.argv[1:])
    except ConfigError as err:
        fail(err)
    main()
