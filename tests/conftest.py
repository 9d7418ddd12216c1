"""The test tiers, and shared fixtures: configs composed the way ``train.py`` composes them,
one tiny finished run per session, and in-process command-line calls."""

from __future__ import annotations

import hashlib
import os
import random
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("WANDB_SILENT", "true")
# one intra-op thread: on 2 shared cores, two spinning threads slowed small nets tenfold
THREADS = 1
torch.set_num_threads(THREADS)

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"


def reset_global_state() -> None:
    """``random``, ``numpy`` and ``torch`` seeded with 0, and one torch thread."""
    random.seed(0)
    np.random.seed(0)
    torch.manual_seed(0)
    torch.set_num_threads(THREADS)


@pytest.fixture(autouse=True)
def isolated_rng():
    """Every test starts from the same global state, whatever ran before it: ``random``,
    ``numpy`` and ``torch`` seeded with 0 and one torch thread. A test's outcome then
    depends on its own code only, in any order (``--reverse``, ``-p randomly``), alone
    or in the full suite (issue 10: a learning test scored differently in the suite)."""
    reset_global_state()
    yield


#: The marked tiers, left out of ``python -m pytest`` (the default tier: every test without one
#: of these marks) and run by ``.ci/run`` with ``-m "slow or cli or survival or grid"``
#: (README, Tests). A check leaves the default tier only for one of these.
TIERS = {
    "slow": "end to end in this process: tiny training runs and learning tests, over a few seconds each",
    "cli": "starts python train.py or python -m empower_rl.analysis.* as a real process (exit status, stderr)",
    "survival": "runs that are signalled, killed (-9), requeued or re-run, and dead collector workers",
    "grid": "the rest of a grid (every task, seed, thread count): the default tier keeps one case per robot",
}
MARKED_TIERS = " or ".join(TIERS)  # the -m expression of .ci/run's pass over the marked tiers
#: the tasks of the default tier, one per robot; the other tasks of a grid are marked ``grid``
PER_ROBOT = ("EmpowerRL/FetchBox-v0", "EmpowerRL/PR2Box-v0")


def grid(values, default=PER_ROBOT) -> list:
    """``values`` as parameters, each not in ``default`` marked ``grid`` (same test ids)."""
    return [v if v in default else pytest.param(v, marks=pytest.mark.grid) for v in values]


def pytest_addoption(parser):
    parser.addoption("--reverse", action="store_true",
                     help="run the collected tests in reverse order (an isolation check)")


def pytest_configure(config):
    for name, what in TIERS.items():
        config.addinivalue_line("markers", f"{name}: tier: {what} (not run by default; -m {name})")


_tier_seconds: dict[str, list[float]] = {}  # tier -> the durations of its tests (setup + call + teardown)


def _tiers_of(item) -> list[str]:
    return [name for name in TIERS if item.get_closest_marker(name)] or ["default"]


def pytest_runtest_logreport(report):
    tiers = getattr(report, "tiers", None)
    if tiers is None:
        return
    for tier in tiers:
        times = _tier_seconds.setdefault(tier, [])
        if report.when == "setup":
            times.append(0.0)
        if times:
            times[-1] += report.duration


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    outcome.get_result().tiers = _tiers_of(item)  # read back in pytest_runtest_logreport


def pytest_terminal_summary(terminalreporter):
    """One line per tier that ran: its tests and their summed time (a test with two tier marks
    counts in both), so a CI log gives each tier's cost without a run per tier."""
    if _tier_seconds:
        parts = [f"{tier} {len(t)} tests {sum(t) / 60:.1f} min" for tier, t in sorted(_tier_seconds.items())]
        terminalreporter.write_line("tiers: " + "; ".join(parts))


def pytest_report_header(config):
    if not config.option.markexpr:
        return f"default tier: the tests without a tier mark ({', '.join(TIERS)}: -m \"{MARKED_TIERS}\")"
    return None


def _named(config) -> list[str]:
    """The node ids named on the command line (``path::test``), relative to the rootdir."""
    named = []
    for arg in config.args:
        path, sep, rest = arg.partition("::")
        full = (config.invocation_params.dir / path).resolve()
        if sep and full.is_relative_to(config.rootpath):
            named.append(f"{full.relative_to(config.rootpath).as_posix()}::{rest}")
    return named


def pytest_collection_modifyitems(config, items):
    """Without ``-m``, the marked tiers are deselected, except a test named by its node id."""
    if not config.option.markexpr:
        named = _named(config)
        keep, drop = [], []
        for item in items:
            tiered = any(item.get_closest_marker(name) for name in TIERS)
            explicit = any(item.nodeid == n or item.nodeid.startswith((f"{n}[", f"{n}::")) for n in named)
            (drop if tiered and not explicit else keep).append(item)
        if drop:
            config.hook.pytest_deselected(items=drop)
            items[:] = keep
    if config.getoption("--reverse"):
        items.reverse()


@pytest.fixture
def make_cfg():
    """``make_cfg(*overrides)`` -> the composed config, as ``python train.py`` would see it."""

    def _make(*overrides: str):
        with initialize_config_dir(str(CONF), version_base="1.3"):
            return compose("config", overrides=list(overrides))

    return _make


# every pipeline piece once, in a few seconds, with any algorithm and experiment: debug=tiny
# (conf/debug/tiny.yaml: 2 workers x 1 env, 2 batches of 50 frames, checkpoints at 100 and 200,
# an evaluation at 200), logged to CSV only
TINY = ("debug=tiny", "logger=csv", "progress=false")


def _digest(run_dir: Path) -> dict[str, str]:
    return {p.relative_to(run_dir).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(run_dir.rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def tiny_run_and_metrics(tmp_path_factory) -> tuple[Path, dict]:
    """One finished ``debug=tiny`` run of the defaults (ppo, empowerment_icm, fetch_box, seed 0)
    and the metrics ``run`` returned, trained once per session for the tests that only read a
    finished run. A test that changes a run works on a copy (``copy_run``); the files are
    compared at the end of the session."""
    from empower_rl.train import run

    run_dir = tmp_path_factory.mktemp("tiny_run")
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("config", overrides=list(TINY))
    reset_global_state()  # set up before any test's own reset: the same state in any order
    metrics = run(cfg, run_dir=run_dir)
    before = _digest(run_dir)
    yield run_dir, metrics
    assert _digest(run_dir) == before, f"a test changed the shared tiny run {run_dir}: copy it (copy_run)"


@pytest.fixture
def tiny_run(tiny_run_and_metrics) -> Path:
    """The session's tiny run directory (``tiny_run_and_metrics``): read it, never write it."""
    return tiny_run_and_metrics[0]


def copy_run(run_dir: Path, to: Path) -> Path:
    """A copy of ``run_dir`` at ``to``, for a test that damages, resumes or extends it."""
    shutil.copytree(run_dir, to)
    return to


def refused(entry, argv: list[str], capsys) -> str:
    """Call a command-line entry in this process on bad input, ``entry(argv)``: it must exit
    with status 2, one line on stderr (returned) starting ``error: ``, nothing on stdout."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        entry(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert exit_.value.code == 2, (exit_.value.code, err[-2000:])
    assert len(lines) == 1 and lines[0].startswith("error: "), err[-2000:]
    assert out == "", out[-2000:]
    return lines[0]
