"""The command line ends a run one way: each error that ends it (``errors.EndsRun``) carries
its exit status and its line, and ``app.main`` has one ``except`` for all of them. The real
processes that exit with these statuses are in test_cli.py, test_survival.py and test_guards.py."""

from __future__ import annotations

import signal

import pytest
from omegaconf import OmegaConf

import empower_rl.train as train_module
from empower_rl.app import main
from empower_rl.errors import ConfigError, EndsRun, Interrupted, Stopped, WorkerDied
from empower_rl.guards import EXIT_STATUS, NonFiniteError
from empower_rl.rewards import RewardError

#: (the error, its exit status, its line on stderr: None when the run already said it)
ENDINGS = [
    (ConfigError("env=fetch_bx: no such env; choose one of fetch_box"), 2,
     "error: env=fetch_bx: no such env; choose one of fetch_box"),
    (NonFiniteError("non-finite value in observation at frame 160"), EXIT_STATUS,
     "error: non-finite value in observation at frame 160"),
    (RewardError("non-finite value in icm at frame 100"), EXIT_STATUS, "error: non-finite value in icm at frame 100"),
    (WorkerDied("collector worker 0 died (exit code -9) at frame 100"), 1,
     "error: collector worker 0 died (exit code -9) at frame 100"),
    (Interrupted("interrupted at frame 100; checkpoint saved"), 130, "\ninterrupted at frame 100; checkpoint saved"),
    (Stopped(signal.SIGTERM), 128 + signal.SIGTERM, None),
    (Stopped(signal.SIGUSR2), 128 + signal.SIGUSR2, None),
]


def raising(err: BaseException):
    def run(cfg):
        raise err

    return run


@pytest.mark.parametrize("err,status,line", ENDINGS, ids=[f"{type(e).__name__}-{s}" for e, s, _ in ENDINGS])
def test_each_error_that_ends_a_run_exits_with_its_status_and_one_line(monkeypatch, capsys, err, status, line):
    monkeypatch.setattr(train_module, "run", raising(err))
    with pytest.raises(SystemExit) as exit_:
        main.__wrapped__(OmegaConf.create({"evaluation": {}}))  # the Hydra task, without Hydra
    assert exit_.value.code == status
    assert capsys.readouterr().err == ("" if line is None else f"{line}\n")


def test_every_error_that_ends_a_run_is_in_the_table_and_others_are_not_caught(monkeypatch):
    def subclasses(cls):
        return {cls, *(s for sub in cls.__subclasses__() for s in subclasses(sub))}

    assert subclasses(EndsRun) - {EndsRun} <= {type(e) for e, _, _ in ENDINGS}
    assert isinstance(ConfigError("x"), ValueError) and isinstance(Interrupted("x"), KeyboardInterrupt)
    monkeypatch.setattr(train_module, "run", raising(RuntimeError("a bug")))
    with pytest.raises(RuntimeError, match="a bug"):  # a traceback, not a one-line ending
        main.__wrapped__(OmegaConf.create({"evaluation": {}}))
