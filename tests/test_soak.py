"""The soak benchmark: RSS of a training run's process tree over time, and its slope."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from empower_rl.analysis.soak import Sample, _proc_tree_rss, slope_mib_per_hour, train_command

from .conftest import ROOT


def test_slope_is_fitted_on_the_second_half_of_the_training_samples():
    # start-up (no frame logged yet) climbs steeply, training adds 1 MiB per 36 s: 100 MiB/hour
    startup = [Sample(t, None, 1, 100.0 + 50 * t) for t in range(5)]
    training = [Sample(5 + t, 100 * t, 4, 1000.0 + t / 36) for t in range(20)]
    training[2] = Sample(7, 200, 4, 5000.0)  # a spike in the first half of training is skipped too
    assert slope_mib_per_hour(startup + training) == pytest.approx(100.0)
    assert slope_mib_per_hour(training[:4]) is None  # too few samples to fit


def test_the_process_tree_is_summed_from_proc():
    """A child's memory counts: the tree of a python that started a python is two processes."""
    child = subprocess.Popen([sys.executable, "-c", "import subprocess, sys; "
                              "subprocess.run([sys.executable, '-c', 'import time; time.sleep(30)'])"])
    try:
        for _ in range(100):  # until the grandchild is up
            rss, count = _proc_tree_rss(child.pid)
            if count == 2:
                break
            time.sleep(0.05)
        assert count == 2 and rss > 2 * 2**20
        assert _proc_tree_rss(os.getpid())[1] >= 3  # this process, the child, the grandchild
    finally:
        for proc in _children(child.pid):
            os.kill(proc, 9)
        child.kill()
        child.wait()


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and int(open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry))
        except OSError:
            continue
    return out


def test_the_run_gets_a_directory_and_a_budget_unless_the_overrides_say(tmp_path):
    cmd = train_command(["seed=1"], tmp_path / "run")
    assert f"hydra.run.dir={tmp_path / 'run'}" in cmd and "collector.total_frames=1000000000" in cmd
    cmd = train_command(["collector.total_frames=500", "hydra.run.dir=x", "progress=true"], tmp_path)
    assert sum(o.startswith(("collector.total_frames", "hydra.run.dir", "progress")) for o in cmd) == 3


@pytest.mark.slow
@pytest.mark.cli
def test_a_short_soak_prints_positive_samples_and_a_slope(tmp_path):
    tiny = ["logger=csv", "reward=icm", "collector.num_envs=2", "collector.num_workers=2",
            "collector.frames_per_batch=100", "algorithm.epochs=1", "algorithm.minibatch_size=50",
            "checkpoint_every_frames=null", "evaluation.every_frames=null"]
    result = subprocess.run([sys.executable, "-m", "empower_rl.analysis.soak", "--minutes", "0.3", "--every", "1",
                             "--root", str(tmp_path), "--", *tiny], cwd=ROOT, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    rows = re.findall(r"^\s+(\d+)\s+(\S+)\s+(\d+)\s+([\d.]+)$", result.stdout, re.M)
    assert len(rows) >= 5 and all(float(rss) > 0 and int(procs) >= 1 for _, _, procs, rss in rows)
    assert any(frames != "-" for _, frames, _, _ in rows), "the run never logged a batch"
    assert re.search(r"^slope: [+-][\d.]+ MiB/hour", result.stdout, re.M), result.stdout
    assert "stopped by the soak" in result.stdout
    assert (tmp_path / "run" / "checkpoints" / "last.pt").is_file()  # stopped like Ctrl-C: it saved
    assert len((tmp_path / "soak.csv").read_text().splitlines()) >= len(rows) + 1  # header + every sample


@pytest.mark.slow
@pytest.mark.survival
def test_sigterm_to_the_soak_stops_its_run_too(tmp_path):
    """A soak started in the background (where SIGINT is ignored) is stopped with SIGTERM: it
    stops its run with a checkpoint instead of leaving it training alone in its directory."""
    tiny = ["logger=csv", "reward=icm", "collector.num_envs=2", "collector.num_workers=2",
            "collector.frames_per_batch=100", "algorithm.epochs=1", "algorithm.minibatch_size=50",
            "checkpoint_every_frames=null", "evaluation.every_frames=null"]
    proc = subprocess.Popen([sys.executable, "-m", "empower_rl.analysis.soak", "--minutes", "10", "--every", "1",
                             "--root", str(tmp_path), "--", *tiny], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    csv = tmp_path / "run" / "csv" / "scalars" / "perf" / "frames_per_s.csv"
    deadline = time.monotonic() + 300
    while not (csv.exists() and csv.read_text().strip()) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
    assert csv.exists(), "the soak's run never logged a batch"
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=180)
    assert "soak: interrupted; stopping the run" in err
    assert "stopped by the soak" in out
    assert (tmp_path / "run" / "checkpoints" / "last.pt").is_file()
    alive = [p for p in Path("/proc").iterdir() if p.name.isdigit() and _cmdline_has(p, str(tmp_path / "run"))]
    assert not alive, "the run outlived its soak"


def _cmdline_has(proc: Path, text: str) -> bool:
    try:
        return text.encode() in (proc / "cmdline").read_bytes()
    except OSError:
        return False
