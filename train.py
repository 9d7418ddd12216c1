"""empower-rl's command line in a clone: ``python train.py reward=empowerment_icm env=pr2_box bound=vlb``.

The same app as ``empower-rl`` and ``python -m empower_rl`` (:mod:`empower_rl.app`): it
composes ``conf/`` with Hydra, checks the command line first (one line on stderr and exit
status 2 for bad input, before anything is written) and hands the config to
:func:`empower_rl.train.run`.
"""

from empower_rl.app import cli

if __name__ == "__main__":
    cli()
