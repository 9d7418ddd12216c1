"""Third-party notices a user of empower-rl cannot act on, dropped where they come from.

gymnasium-robotics prints, at import, the ``farama_notifications`` notice for its installed
version: for 1.2.1-1.4.2 a 300-character line about the Adroit hand tasks' rewards, which
empower-rl never uses, once in the trainer and once in every collector worker (after the
progress bar has started). :func:`drop_unactionable_notices` removes that one message of that
one module from the table before gymnasium-robotics reads it; it runs when ``empower_rl`` is
imported, which the trainer and its workers do before they import the task suite (``envs``).
No warning filter is touched: warnings the user can act on still show.
"""

from __future__ import annotations

#: (module, how its notice starts): the notices dropped
UNACTIONABLE = (("gymnasium_robotics", "AdroitHandRelocateDense-v1, AdroitHandHammerDense-v1, AdroitHandDoorDense-v1 "
                 "environment's reward functions were updated"),)


def drop_unactionable_notices() -> None:
    """Remove the :data:`UNACTIONABLE` notices from ``farama_notifications`` (a no-op when it is
    not installed, or when gymnasium-robotics has already printed them in this process)."""
    try:
        from farama_notifications import notifications
    except ImportError:
        return
    for module, start in UNACTIONABLE:
        notes = notifications.get(module)
        if isinstance(notes, dict):
            for version in [v for v, text in notes.items() if str(text).startswith(start)]:
                del notes[version]
