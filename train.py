"""empower-rl's command line: ``python train.py reward=empowerment_icm env=pr2_box bound=vlb``.

Composes ``conf/`` with Hydra and hands the config to :func:`empower_rl.train.run`. Bad input
(an unknown option, a non-positive budget, ...) is caught before Hydra writes any output: one
line on stderr naming the key and what is accepted, exit status 2.
"""

import sys

import hydra
from omegaconf import DictConfig

from empower_rl.config import ConfigError, preflight
from empower_rl.rewards import RewardError


def fail(err: Exception) -> None:
    print(f"error: {err}", file=sys.stderr)
    sys.exit(2)


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def main(cfg: DictConfig) -> None:
    from empower_rl.train import Interrupted, WorkerDied, run

    try:
        run(cfg)
    except (ConfigError, RewardError) as err:
        fail(err)
    except WorkerDied as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(1)
    except Interrupted as err:
        print(f"\n{err}", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    try:
        preflight(sys.argv[1:])
    except ConfigError as err:
        fail(err)
    main()
