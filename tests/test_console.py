"""What a run prints: one line naming the run and where it writes, then the progress bar;
third-party notices the user cannot act on are dropped at their source (empower_rl/notices.py),
and a warning the user can act on still shows."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from empower_rl.notices import UNACTIONABLE, drop_unactionable_notices

from .conftest import ROOT

NAME = "ppo-empowerment_icm-jsd-fetch_box-s0"  # the default run's name (run_identity)


def test_only_the_unactionable_notice_is_dropped(monkeypatch):
    import farama_notifications

    module, start = UNACTIONABLE[0]
    table = {module: {"1.4.2": start + " ...", "9.9.9": "an upgrade you should make"}, "other": {"1.0": "kept"}}
    monkeypatch.setattr(farama_notifications, "notifications", table)
    drop_unactionable_notices()
    assert table == {module: {"9.9.9": "an upgrade you should make"}, "other": {"1.0": "kept"}}


def test_torchrls_storage_info_is_dropped_and_its_warnings_kept():
    import logging

    from torchrl._utils import logger as torchrl_logger

    seen: list[str] = []
    handler = logging.Handler(logging.INFO)
    handler.emit = lambda record: seen.append(record.getMessage())
    torchrl_logger.addHandler(handler)  # TorchRL's logger does not propagate to the root's
    try:
        torchrl_logger.info("Initialized LazyTensorStorage with torch.Size([1000000]) shape")
        torchrl_logger.info("another note")
        torchrl_logger.warning("Initialized LazyTensorStorage with a problem")
    finally:
        torchrl_logger.removeHandler(handler)
    assert seen == ["another note", "Initialized LazyTensorStorage with a problem"]


def test_importing_the_library_and_the_task_suite_prints_nothing():
    done = subprocess.run([sys.executable, "-c", "import empower_rl, envs, gymnasium_robotics"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stderr == "" and done.stdout == "", done.stderr


@pytest.mark.slow
@pytest.mark.cli
def test_a_run_prints_its_name_and_directory_then_the_bar_and_an_actionable_warning_only(tmp_path):
    """A tiny run with W&B offline (W&B's own variables unset, as a new user has them) and a
    budget that is not whole batches: stderr is the run's line, TorchRL's warning about the
    budget (the user can act on it), and the bar, drawn once the workers started."""
    run_dir = tmp_path / "run"
    env = {k: v for k, v in os.environ.items() if not k.startswith("WANDB_")} | {"WANDB_MODE": "offline"}
    done = subprocess.run([sys.executable, str(ROOT / "train.py"), "debug=tiny", "logger=wandb",
                           "collector.total_frames=250", f"hydra.run.dir={run_dir}"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = [line for line in done.stderr.replace("\r", "\n").splitlines() if line.strip()]
    assert lines[0] == f"{NAME}: writing to run (CSV, W&B offline)", lines[:3]
    warning = [line for line in lines[1:] if not line.startswith(f"{NAME}: ")]
    assert len(warning) == 2 and "total_frames (250) is not exactly divisible by frames_per_batch (100)" in warning[0]
    assert warning[1].strip() == "warnings.warn(", warning
    bar = [line for line in lines[1:] if line.startswith(f"{NAME}: ")]
    assert bar and all("frame" in line for line in bar), bar  # each a rendering of the bar
    assert lines.index(bar[0]) > lines.index(warning[-1])  # the collector's start-up comes before the bar
    assert bar[-1].startswith(f"{NAME}: 100%") and "300/300" in bar[-1]  # whole batches: 3 x 100
    assert done.stdout == ""
