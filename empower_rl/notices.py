"""Third-party notices a user of empower-rl cannot act on, dropped where they come from.

Each is one message of one module, named here; :func:`drop_unactionable_notices` runs when
``empower_rl`` is imported, which the trainer, its collector workers and a launcher's job
processes do before they import the task suite (``envs``). Everything else shows as it was:
no warning category or logger is silenced, so warnings the user can act on still show.

- gymnasium-robotics prints, at import, the ``farama_notifications`` notice for its installed
  version: for 1.2.1-1.4.2 a 300-character line about the Adroit hand tasks' rewards (never
  used here), once in the trainer and once in every worker, after the progress bar started.
  The notice is removed from the table before gymnasium-robotics reads it.
- TorchRL logs at INFO the shape of a replay buffer's storage when it is first filled
  ("Initialized LazyTensorStorage with torch.Size([1000000]) shape"): the first batch of every
  SAC and DDPG+HER run. PyOpenGL logs at INFO that its optional accelerator is missing, in a
  job process where Hydra's logging is set up before the envs are imported (a Ray job).
- Hydra warns, at each composition of ``hydra/launcher=ray``, that our
  ``conf/hydra/launcher/ray.yaml`` is validated against the Ray plugin's schema of the same
  name (a deprecated matching; the file is complete without it).
"""

from __future__ import annotations

import logging
import warnings

#: (module, how its farama_notifications notice starts): the notices dropped
UNACTIONABLE = (("gymnasium_robotics", "AdroitHandRelocateDense-v1, AdroitHandHammerDense-v1, AdroitHandDoorDense-v1 "
                 "environment's reward functions were updated"),)

#: (logger, how its INFO record starts): the INFO records dropped
INFO_RECORDS = (
    ("torchrl", "Initialized LazyTensorStorage with"),
    ("torchrl", "Initialized LazyMemmapStorage with"),
    ("OpenGL.acceleratesupport", "No OpenGL_accelerate module loaded"),
)

#: (category, regular expression the message matches from its start): the warnings ignored
WARNINGS = ((UserWarning, r"\s*'hydra/launcher/ray' is validated against ConfigStore schema with the same name"),)


class InfoFilter(logging.Filter):
    """Drops a logger's INFO records that start with one of ``starts``."""

    def __init__(self, starts: tuple[str, ...]) -> None:
        super().__init__()
        self.starts = starts

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.levelno == logging.INFO and str(record.msg).startswith(self.starts))


def drop_unactionable_notices() -> None:
    """Drop the :data:`UNACTIONABLE` notices, :data:`INFO_RECORDS` and :data:`WARNINGS` (once
    per process; a no-op for a notice already printed, or a package not installed)."""
    for name in dict.fromkeys(name for name, _ in INFO_RECORDS):
        logger = logging.getLogger(name)  # the logger object the package configures later
        if not any(isinstance(f, InfoFilter) for f in logger.filters):
            logger.addFilter(InfoFilter(tuple(start for n, start in INFO_RECORDS if n == name)))
    for category, message in WARNINGS:
        warnings.filterwarnings("ignore", message=message, category=category)
    try:
        from farama_notifications import notifications
    except ImportError:
        return
    for module, start in UNACTIONABLE:
        notes = notifications.get(module)
        if isinstance(notes, dict):
            for version in [v for v, text in notes.items() if str(text).startswith(start)]:
                del notes[version]
