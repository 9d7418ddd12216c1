"""The error types that end a run, in a module that imports nothing of empower_rl (so
``config`` and ``checkpoint`` need not import each other). Each is an :class:`EndsRun` and
carries the exit status that the command line (empower_rl.app) ends with."""

from __future__ import annotations


class EndsRun(BaseException):
    """What each error that ends a run is besides its own type (a mixin, never raised alone):
    the command line prints :meth:`line` on stderr and exits with :attr:`exit_code`."""

    exit_code: int = 1

    def line(self) -> str | None:
        """The one line for stderr; None when the run already said where it stopped."""
        return f"error: {self}"


class ConfigError(ValueError, EndsRun):
    """Bad input: the message names the offending key and the accepted values."""

    exit_code = 2


class WorkerDied(RuntimeError, EndsRun):
    """A collector worker process died (killed, or an env raised in ``step``)."""

    exit_code = 1


class Interrupted(KeyboardInterrupt, EndsRun):
    """Ctrl-C during training, after the checkpoint of the frames done so far was saved."""

    exit_code = 130

    def line(self) -> str:
        return f"\n{self}"  # below the terminal's ^C


class Stopped(SystemExit, EndsRun):
    """The run stopped at a safe point on a stop signal, its checkpoint written; the exit
    status is 128 + the signal, as if the signal had ended it. The run says where it stopped
    before a launcher's own handler runs (which may exit), so there is no line to add."""

    def __init__(self, signum: int) -> None:
        super().__init__(128 + signum)
        self.exit_code = 128 + signum

    def line(self) -> None:
        return None
