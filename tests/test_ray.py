"""A sweep on a real Ray cluster: ``hydra/launcher=ray`` (conf/hydra/launcher/ray.yaml, the
``[ray]`` extra) runs a 2-job smoke sweep on a local Ray instance this test starts with
``ray start --head`` (token authentication on, bound to 127.0.0.1, its own ports and temp
dir) and stops afterwards; both jobs' CSVs and checkpoints are checked."""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from empower_rl import checkpoint

from .conftest import ROOT

NO_RAY = "the [ray] extra is not installed (pip install -e '.[ray]')"


def test_the_ray_launcher_config_runs_jobs_of_two_cores_on_an_existing_cluster():
    """conf/hydra/launcher/ray.yaml composes (with or without the plugin installed): the Ray
    plugin's launcher, connecting to a running cluster, 2 CPUs per job, no object store size
    (which an existing cluster refuses)."""
    from hydra import compose, initialize_config_dir

    from .conftest import CONF

    with initialize_config_dir(str(CONF), version_base="1.3"):
        launcher = compose("config", overrides=["hydra/launcher=ray"], return_hydra_config=True).hydra.launcher
    assert launcher._target_ == "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
    assert launcher.ray.init.address == "auto" and launcher.ray.init.object_store_memory is None
    assert launcher.ray.remote.num_cpus == 2


def ray_command() -> str:
    pytest.importorskip("hydra_plugins.hydra_ray_launcher", reason=NO_RAY)
    found = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")
    if found is None:
        pytest.skip(NO_RAY)
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ray_cluster():
    """``(address, env)`` of a one-node Ray cluster of 2 CPUs, started here and stopped after
    (SIGTERM to ``ray start --block``, which ends the processes it started; then SIGKILL to its
    process group, which holds only them)."""
    ray = ray_command()
    temp = Path(tempfile.mkdtemp(prefix="er-ray-", dir="/tmp"))  # short: Ray's socket paths have a limit
    env = os.environ | {"RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_USAGE_STATS_ENABLED": "0"}
    port = free_port()
    ports = {flag: free_port() for flag in ("--ray-client-server-port", "--dashboard-port", "--dashboard-agent-listen-port",
                                            "--dashboard-agent-grpc-port", "--metrics-export-port",
                                            "--runtime-env-agent-port")}
    head = subprocess.Popen([ray, "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={port}",
                             "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
                             f"--temp-dir={temp}", *(f"{flag}={p}" for flag, p in ports.items())],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    address = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 180
        while subprocess.run([ray, "status", f"--address={address}"], env=env, capture_output=True).returncode != 0:
            if head.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"ray start --head did not come up: {head.stdout.read()[-3000:]}")
            time.sleep(2)
        yield address, env
    finally:
        head.send_signal(signal.SIGTERM)
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            pass
        with contextlib.suppress(ProcessLookupError):
            os.killpg(head.pid, signal.SIGKILL)
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_a_two_job_sweep_runs_on_a_local_ray_cluster(ray_cluster, tmp_path):
    address, env = ray_cluster
    env = env | {"WANDB_MODE": "offline", "WANDB_SILENT": "true"}
    sweep = tmp_path / "sweep"
    done = subprocess.run([sys.executable, str(ROOT / "train.py"), "-m", "experiment=smoke", "seed=0,1", "logger=csv",
                           "hydra/launcher=ray", f"hydra.launcher.ray.init.address={address}",
                           f"hydra.sweep.dir={sweep}"], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=900)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out[-4000:]
    assert "Ray Launcher is launching 2 jobs" in out and "Connected to Ray cluster" in out, out[-3000:]
    for job in ("s0", "s1"):  # named by what differs: the seed
        rows = (sweep / job / "csv" / "scalars" / "train" / "episode_return.csv").read_text().split()
        assert [int(r.split(",")[0]) for r in rows] == [100, 200], rows
        assert checkpoint.load(sweep / job)["frames"] == 200
    assert "Traceback" not in out and "Warning" not in out, out[-4000:]


def test_a_ray_sweep_without_the_plugin_is_refused_in_one_line(monkeypatch, tmp_path):
    import importlib.util

    from empower_rl.config import ConfigError, preflight

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *args: None if name == "hydra_plugins.hydra_ray_launcher" else real(name, *args))
    with pytest.raises(ConfigError, match=r"^hydra/launcher=ray: its Hydra plugin \(hydra_plugins.hydra_ray_launcher\) "
                       r"is not installed here; pip install 'empower-rl\[ray\]'"):
        preflight(["-m", "experiment=smoke", "seed=0,1", "hydra/launcher=ray", f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    assert not (tmp_path / "sweep").exists()
