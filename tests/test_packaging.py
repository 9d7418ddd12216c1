"""The distribution works from a wheel: the configs ship inside the package (the top-level
``conf/`` mapped to ``empower_rl/conf``), ``empower-rl`` and ``python -m empower_rl`` run the
app from any directory, and ``pyproject.toml`` lists every package of the source tree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from empower_rl.config import CONF_DIR

from .conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_pyproject_lists_every_package_and_maps_conf_into_the_package():
    found = sorted(".".join(p.parent.relative_to(ROOT).parts) for top in ("empower_rl", "envs")
                   for p in (ROOT / top).rglob("__init__.py"))
    listed = PYPROJECT["tool"]["setuptools"]["packages"]
    assert sorted(p for p in listed if p != "empower_rl.conf") == found
    assert PYPROJECT["tool"]["setuptools"]["package-dir"] == {"empower_rl.conf": "conf"}
    assert PYPROJECT["project"]["scripts"]["empower-rl"] == "empower_rl.app:cli"
    assert CONF_DIR == ROOT / "conf"  # in the clone (editable or not), the top-level conf/ itself
    assert not (ROOT / "empower_rl" / "conf").exists()  # never a second copy in the source tree


def build_wheel(tmp_path: Path) -> Path:
    """``pip wheel`` of a copy of the source tree (so no build/ is left in the clone), with the
    setuptools of this environment (no download)."""
    src = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("empower_rl", "envs", "conf"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    out = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out),
                    str(src)], check=True, capture_output=True, text=True, timeout=300)
    (wheel,) = out.glob("empower_rl-*.whl")
    return wheel


@pytest.mark.slow
@pytest.mark.cli
def test_a_wheel_installed_in_a_fresh_venv_runs_the_smoke_experiment_outside_the_clone(tmp_path):
    """Build the wheel, install it (alone, --no-deps) in a new venv whose other packages come
    from this environment's site-packages (a .pth: its own .pth files, the editable install's
    among them, are not read), and run ``empower-rl experiment=smoke`` in a directory outside
    the clone: the CSV and the offline W&B run are written, from the installed package."""
    wheel = build_wheel(tmp_path)
    names = zipfile.ZipFile(wheel).namelist()
    shipped = sorted(n.removeprefix("empower_rl/conf/") for n in names if n.startswith("empower_rl/conf/"))
    assert shipped == sorted(str(p.relative_to(CONF_DIR)) for p in CONF_DIR.rglob("*.yaml"))
    assert "empower_rl/__main__.py" in names and "envs/assets/pr2_box.xml" in names
    assert "empower-rl = empower_rl.app:cli" in zipfile.ZipFile(wheel).read(
        next(n for n in names if n.endswith("entry_points.txt"))).decode()

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python, script = venv / "bin" / "python", venv / "bin" / "empower-rl"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, capture_output=True, text=True, timeout=300)
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    (Path(site) / "deps_from_the_test_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"WANDB_MODE": "offline", "WANDB_SILENT": "true"}
    where = subprocess.run([str(python), "-c", "import empower_rl.config as c; print(c.__file__); print(c.CONF_DIR)"],
                           cwd=elsewhere, env=env, check=True, capture_output=True, text=True).stdout.split()
    assert all(Path(p).is_relative_to(venv) for p in where), where  # the wheel's code and configs, not the clone's

    run_dir = elsewhere / "run"
    done = subprocess.run([str(script), "experiment=smoke", "logger=wandb", f"hydra.run.dir={run_dir}"],
                          cwd=elsewhere, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (run_dir / "csv" / "scalars" / "train" / "episode_return.csv").read_text().strip()
    assert list((run_dir / "wandb").glob("offline-run-*")), "no offline W&B run"
    assert (run_dir / "train.log").exists() and (run_dir / "checkpoints" / "last.pt").exists()

    shown = subprocess.run([str(python), "-m", "empower_rl", "--cfg", "job", "env=pr2_box"], cwd=elsewhere, env=env,
                           capture_output=True, text=True, timeout=300)
    assert shown.returncode == 0 and "PR2Box" in shown.stdout, shown.stderr[-2000:]
    refused = subprocess.run([str(script), "env=fetch_bx"], cwd=elsewhere, env=env, capture_output=True, text=True,
                             timeout=300)
    assert refused.returncode == 2 and refused.stderr.startswith("error: env=fetch_bx: no such env; choose one of")
    assert not (elsewhere / "outputs").exists()


def test_a_users_own_config_groups_on_hydra_searchpath_are_options_like_ours(tmp_path):
    """``hydra.searchpath=[file://<dir>]`` adds the dir's options to our groups and its new
    groups to the top level; the one-line checks know them, and still refuse a misspelt one."""
    from empower_rl.config import ConfigError, preflight

    mine = tmp_path / "myconf"
    (mine / "env").mkdir(parents=True)
    (mine / "env" / "my_box.yaml").write_text("defaults:\n  - fetch_box\n  - _self_\nnum_envs: 4\n")
    (mine / "notes").mkdir()
    (mine / "notes" / "a.yaml").write_text("text: mine\n")
    searchpath = f"hydra.searchpath=[file://{mine}]"
    preflight([searchpath, "env=my_box", "+notes=a", f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(ConfigError, match=r"^env=my_bx: no such env; choose one of .*my_box"):
        preflight([searchpath, "env=my_bx"])
    with pytest.raises(ConfigError, match=r"^env=my_box: no such env"):
        preflight(["env=my_box"])  # not without the search path
    assert not (tmp_path / "run").exists()
