"""Third-party notices a user of empower-rl cannot act on, dropped where they come from.

gymnasium-robotics prints, at import, the ``farama_notifications`` notice for its installed
version: for 1.2.1-1.4.2 a 300-character line about the Adroit hand tasks' rewards, which
empower-rl never uses, once in the trainer and once in every collector worker (after the
progress bar has started). :func:`drop_unactionable_notices` removes that one message of that
one module from the table before gymnasium-robotics reads it; it runs when ``empower_rl`` is
imported, which the trainer and its workers do before they import the task suite (``envs``).
TorchRL logs (logger ``torchrl``, level INFO) the shape of a replay buffer's storage when it
is first filled ("Initialized LazyTensorStorage with torch.Size([1000000]) shape"), in the
first batch of every SAC and DDPG+HER run; :class:`TorchRLInfoFilter` drops those INFO records
only. No warning filter is touched: warnings the user can act on still show.
"""

from __future__ import annotations

import logging

#: (module, how its notice starts): the notices dropped
UNACTIONABLE = (("gymnasium_robotics", "AdroitHandRelocateDense-v1, AdroitHandHammerDense-v1, AdroitHandDoorDense-v1 "
                 "environment's reward functions were updated"),)


#: how the TorchRL INFO records dropped start
TORCHRL_INFO = ("Initialized LazyTensorStorage with", "Initialized LazyMemmapStorage with")


class TorchRLInfoFilter(logging.Filter):
    """Drops TorchRL's INFO records that start with one of :data:`TORCHRL_INFO`."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.levelno == logging.INFO and str(record.msg).startswith(TORCHRL_INFO))


def drop_unactionable_notices() -> None:
    """Remove the :data:`UNACTIONABLE` notices from ``farama_notifications`` (a no-op when it is
    not installed, or when gymnasium-robotics has already printed them in this process), and
    filter TorchRL's storage INFO records (:class:`TorchRLInfoFilter`, once)."""
    torchrl = logging.getLogger("torchrl")  # the logger torchrl._utils configures, not torchrl itself
    if not any(isinstance(f, TorchRLInfoFilter) for f in torchrl.filters):
        torchrl.addFilter(TorchRLInfoFilter())
    try:
        from farama_notifications import notifications
    except ImportError:
        return
    for module, start in UNACTIONABLE:
        notes = notifications.get(module)
        if isinstance(notes, dict):
            for version in [v for v, text in notes.items() if str(text).startswith(start)]:
                del notes[version]
