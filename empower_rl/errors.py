"""The error types that several modules raise, in a module that imports nothing of
empower_rl (so ``config`` and ``checkpoint`` need not import each other)."""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad input: the message names the offending key and the accepted values."""
